#pragma once
// Fit of h(t) = h0 + h1 * exp(-a t), a >= 0 in 1/s (natural log), DESIGN.md §4.
// Ceres and Eigen stay private to this module.
#include <array>
#include <span>
#include <string>
#include <vector>

namespace selfcharge::fit {

struct ExpDecayOptions {
  // Bootstrap, robust losses etc. are added by the fit-engine issue.
  bool use_weights = true;  // weight by 1/h_stderr^2 when h_stderr is given
  bool IsValid(std::string* error) const;
};

struct ExpDecayResult {
  bool converged = false;
  double a_per_s = 0, a_stderr = 0;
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
};

// Throws InputError on bad input (size mismatch, N < 4, NaN/Inf, constant data).
// Non-convergence is a result (converged = false), not an exception.
ExpDecayResult fit_exp_decay(std::span<const double> t, std::span<const double> h,
                             std::span<const double> h_stderr = {},
                             const ExpDecayOptions& options = {});

std::string ceres_version();
std::string eigen_version();

}  // namespace selfcharge::fit
