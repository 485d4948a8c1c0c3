#pragma once
// Fit of h(t) = h0 + h1 * exp(-a t), a >= 0 in 1/s (natural log), docs/design.md §4.
// Ceres and Eigen stay private to this module.
//
// Method (varpro.hpp): variable projection eliminates h0, h1; a log-spaced
// grid over a brackets the global minimum of the projected residual, Brent
// refines it, Ceres LM polishes (a, h0, h1) with the bound a >= 0 and gives
// the Jacobian. Time is measured from t_ref = min(t) inside the fit so large
// offsets (t starting at 1e4 s) neither underflow e^{-a t} nor make h1 huge;
// h1 is reported at t = 0 as the contract asks, and also at t_ref.
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "selfcharge/fit/varpro.hpp"

namespace selfcharge::fit {

// Residual block bootstrap (moving blocks, circular; Künsch, Ann. Stat. 17,
// 1217 (1989); Politis & Romano 1992): refit on fitted + resampled residual
// blocks and take the spread of a. Keeps its coverage with autocorrelated
// residuals, where the covariance (which assumes independent noise) does not.
struct BootstrapOptions {
  bool enabled = false;
  // Number of bootstrap refits. 400 gives the 2.5/97.5% percentiles to about
  // ±0.01 in probability.
  int replicates = 400;
  // Block length in points; 0 = automatic from the lag-1 autocorrelation ρ of
  // the residuals (bias-corrected by (1 + 4ρ)/N): l = 1.5 (3N/2)^{1/3}
  // (2ρ/(1−ρ²))^{2/3}, i.e. 1.5 × Carlstein's AR(1) optimum for the variance
  // (Ann. Stat. 14, 1171 (1986)), at least 1 and at most N/3.
  int block_length = 0;
  std::uint64_t seed = 1;  // results are a deterministic function of the seed
  bool IsValid(std::string* error) const;
};

// How the covariance of a weighted fit is scaled. kResidual: by s² =
// χ²/dof, as for unweighted data (scipy's absolute_sigma=False): the errors
// only set relative weights. kAtLeastErrors: by max(1, χ²/dof), the Particle
// Data Group's scale factor (PDG, Review of Particle Physics, Introduction
// §5.2): the given errors are taken as a floor, inflated when the residuals
// show more scatter, never shrunk when a realisation happens to lie closer
// to the curve (which made a 95% interval miss a = 0.5 on a synthetic video
// with χ²/dof = 0.31, docs/imaging.md). Unweighted fits always use s².
enum class CovarianceScale { kResidual, kAtLeastErrors };
const char* to_string(CovarianceScale s);

struct ExpDecayOptions {
  bool use_weights = true;  // weight by 1/h_stderr^2 when h_stderr is given
  CovarianceScale covariance_scale = CovarianceScale::kResidual;
  // Robust loss on the (weighted) residuals; scale in units of h (or of
  // standard errors when weighted). See varpro.hpp.
  LossOptions loss;
  // Polish path: ceres::TinySolver (default), Ceres LM (the reference, and
  // the fallback of TinySolver for robust losses) or Gauss–Newton in Eigen.
  Polish polish = Polish::kTinySolver;
  // Optional user start (a, h0, h1); only a matters to the global search,
  // which always runs as well.
  std::optional<std::array<double, 3>> initial;
  // Profile-likelihood interval for a (cheap: the projected objective is the profile).
  bool profile_ci = true;
  BootstrapOptions bootstrap;
  bool IsValid(std::string* error) const;
};

struct ExpDecayResult {
  bool converged = false;
  double a_per_s = 0, a_stderr = 0;
  // 95% interval for a reported in the contract's "a_ci95": the Wald interval
  // a ± t_{0.975,dof}·a_stderr, or the bootstrap percentile interval when the
  // bootstrap is on (a_ci95_method says which).
  std::array<double, 2> a_ci95{0, 0};
  double h0 = 0, h1 = 0, h0_stderr = 0, h1_stderr = 0;
  double rss = 0, r2 = 0;
  int dof = 0;
  double durbin_watson = 0;
  std::vector<std::string> warnings;
  std::vector<double> residuals;  // h - model, in input order
  // Model value and its 1-sigma band (delta method) at time t.
  double model(double t) const;
  double model_stderr(double t) const;
  std::array<double, 9> covariance{};  // (a, h0, h1) row-major, scaled by s^2
  std::string BriefReport() const;

  // ---- beyond the first contract keys ----
  std::string a_ci95_method = "wald_t";       // "wald_t" | "block_bootstrap"
  std::array<double, 2> a_ci95_wald{0, 0};     // a ± t·stderr
  // Profile-likelihood 95% interval: {a : RSS_p(a) ≤ RSS_min (1 + t²_{0.975,ν}/ν)}
  // (Bates & Watts 1988, §6.1; F(1,ν) = t²). lo = 0 / hi = inf when unbounded.
  std::array<double, 2> a_ci95_profile{0, 0};
  double s = 0;         // residual standard deviation sqrt(2 cost / dof)
  double aicc = 0;      // N ln(RSS/N) + 2k + 2k(k+1)/(N−k−1), k = 4 (a, h0, h1, σ²)
  double lag1_autocorrelation = 0;
  int n = 0;
  double t_ref = 0;        // time origin used inside the fit (min t)
  double h1_at_t_ref = 0;  // h1 e^{-a t_ref}: the amplitude at the first sample
  std::array<double, 9> covariance_ref{};  // (a, h0, h1_at_t_ref), scaled by s^2
  std::string loss = "squared";
  double loss_scale = 0;
  std::string polish = "ceres";
  int iterations = 0;
  bool weighted = false;
  std::string covariance_scale = "residual";  // "residual" | "at_least_errors"
  double covariance_factor = 0;  // the factor applied to (JᵀJ)⁻¹: s² or max(1, s²)
  // Bootstrap (when enabled): standard deviation of the refitted a, the
  // interval a ± t_{0.975, N/l − 1}·a_stderr_bootstrap (reported as a_ci95),
  // and the plain 2.5/97.5% percentile interval of the refits.
  bool bootstrap = false;
  int bootstrap_replicates = 0, bootstrap_block_length = 0;
  double a_stderr_bootstrap = 0;
  std::array<double, 2> a_ci95_bootstrap{0, 0};
  std::array<double, 2> a_ci95_bootstrap_percentile{0, 0};
};

// Throws InputError on bad input (size mismatch, N < 4, NaN/Inf, constant data).
// Non-convergence is a result (converged = false), not an exception.
ExpDecayResult fit_exp_decay(std::span<const double> t, std::span<const double> h,
                             std::span<const double> h_stderr = {},
                             const ExpDecayOptions& options = {});

std::string ceres_version();
std::string eigen_version();

}  // namespace selfcharge::fit
