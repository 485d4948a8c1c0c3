// h(t) = h0 + h1 e^{-a t}: input checks, the VarPro/Ceres fit (varpro.cpp) and
// the statistics of the fit object (docs/contract.md), docs/design.md §4.
#include "selfcharge/fit/exp_decay.hpp"

#include <ceres/version.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "selfcharge/core/error.hpp"
#include "selfcharge/core/random.hpp"
#include "selfcharge/fit/stats.hpp"

namespace selfcharge::fit {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string fmt_g(double v, int prec = 4) {
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}

// SplitMix64 (core/random.hpp): a stream that is the same on every
// platform, unlike std distributions.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() { return splitmix64_next(state); }
  // Uniform in [0, n) from the top 53 bits (bias < n / 2^53, negligible).
  std::size_t below(std::size_t n) {
    const double u = static_cast<double>(next() >> 11) * 0x1.0p-53;
    return std::min(n - 1, static_cast<std::size_t>(u * static_cast<double>(n)));
  }
};

// Percentile by linear interpolation between order statistics (Hyndman–Fan type 7).
double percentile(std::vector<double> v, double p) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double h = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}
}  // namespace

const char* to_string(CovarianceScale s) {
  return s == CovarianceScale::kResidual ? "residual" : "at_least_errors";
}

bool BootstrapOptions::IsValid(std::string* error) const {
  if (enabled && replicates < 20) {
    if (error) *error = "bootstrap replicates must be >= 20";
    return false;
  }
  if (block_length < 0) {
    if (error) *error = "bootstrap block length must be >= 0 (0 = automatic)";
    return false;
  }
  return true;
}

bool ExpDecayOptions::IsValid(std::string* error) const {
  if (!loss.IsValid(error)) return false;
  if (initial) {
    for (double v : *initial)
      if (!std::isfinite(v)) {
        if (error) *error = "initial (a, h0, h1) must be finite";
        return false;
      }
  }
  return bootstrap.IsValid(error);
}

double ExpDecayResult::model(double t) const {
  return h0 + h1_at_t_ref * std::exp(-a_per_s * (t - t_ref));
}

double ExpDecayResult::model_stderr(double t) const {
  // Delta method with the covariance of (a, h0, h1_ref): var = gᵀ C g.
  const double e = std::exp(-a_per_s * (t - t_ref));
  const std::array<double, 3> g{-h1_at_t_ref * (t - t_ref) * e, 1.0, e};
  double v = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) v += g[i] * covariance_ref[i * 3 + j] * g[j];
  return v >= 0 ? std::sqrt(v) : kNaN;
}

std::string ExpDecayResult::BriefReport() const {
  std::ostringstream os;
  os.precision(6);
  os << "h(t) = h0 + h1 exp(-a t): " << (converged ? "converged" : "NOT converged") << ", N = " << n
     << ", dof = " << dof << "\n";
  os << "  a  = " << a_per_s << " +/- " << a_stderr << " 1/s, 95% CI [" << a_ci95[0] << ", "
     << a_ci95[1] << "] (" << a_ci95_method << "), profile [" << a_ci95_profile[0] << ", "
     << a_ci95_profile[1] << "]\n";
  os << "  h0 = " << h0 << " +/- " << h0_stderr << ", h1 = " << h1 << " +/- " << h1_stderr << "\n";
  os << "  rss = " << rss << ", s = " << s << ", r2 = " << r2 << ", AICc = " << aicc
     << ", Durbin-Watson = " << durbin_watson;
  for (const auto& w : warnings) os << "\n  warning: " << w;
  return os.str();
}

namespace {

// The data in time order, shifted to t_ref = min t, with weights 1/h_stderr.
struct Prepared {
  std::size_t n = 0;
  std::vector<std::size_t> order;  // input index of the i-th point in time order
  std::vector<double> x, y, w;     // x = t - t_ref; w empty when unweighted
  double t_min = 0, span = 0, dt_min = kInf, dt_first = kInf;
  bool weighted = false;
};

// Stage 1: input checks (InputError), time order, shift and weights.
Prepared prepare(std::span<const double> t, std::span<const double> h,
                 std::span<const double> h_stderr, const ExpDecayOptions& options) {
  std::string err;
  if (!options.IsValid(&err)) throw InputError("ExpDecayOptions: " + err);
  const std::size_t n = t.size();
  if (h.size() != n)
    throw InputError("t and h differ in length (" + std::to_string(n) + " vs " +
                     std::to_string(h.size()) + ")");
  if (!h_stderr.empty() && h_stderr.size() != n)
    throw InputError("h_stderr has " + std::to_string(h_stderr.size()) + " values, t has " +
                     std::to_string(n));
  if (n < 4)
    throw InputError("need at least 4 points to fit h0 + h1 exp(-a t) (got " + std::to_string(n) +
                     ")");
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(t[i]))
      throw InputError("t[" + std::to_string(i) + "] is not finite (" + fmt_g(t[i]) +
                       "): remove or fix that row");
    if (!std::isfinite(h[i]))
      throw InputError("h[" + std::to_string(i) + "] is not finite (" + fmt_g(h[i]) +
                       "): remove or fix that row");
    if (!h_stderr.empty() && !(std::isfinite(h_stderr[i]) && h_stderr[i] > 0))
      throw InputError("h_stderr[" + std::to_string(i) + "] must be finite and > 0 (got " +
                       fmt_g(h_stderr[i]) + ")");
  }
  // Time order (Durbin–Watson, block bootstrap and the sampling checks need it).
  Prepared d;
  d.n = n;
  std::vector<std::size_t>& order = d.order;
  order.resize(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  if (!std::is_sorted(t.begin(), t.end()))
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return t[a] < t[b]; });
  const double t_min = t[order.front()];
  d.t_min = t_min;
  d.span = t[order.back()] - t_min;
  const double span = d.span;
  if (!(span > 0)) throw InputError("all t are equal (" + fmt_g(t_min) + "): no time axis to fit");
  {
    const auto [mn, mx] = std::minmax_element(h.begin(), h.end());
    const double scale = std::max(std::fabs(*mn), std::fabs(*mx));
    if (*mx - *mn <= 4 * std::numeric_limits<double>::epsilon() * scale)
      throw InputError("h is constant (" + fmt_g(*mn, 8) +
                       "): an exponential decay cannot be fitted to constant data");
  }

  d.weighted = options.use_weights && !h_stderr.empty();
  d.x.resize(n);
  d.y.resize(n);
  d.w.resize(d.weighted ? n : 0);
  for (std::size_t i = 0; i < n; ++i) {
    d.x[i] = t[order[i]] - t_min;
    d.y[i] = h[order[i]];
    if (d.weighted) d.w[i] = 1.0 / h_stderr[order[i]];
  }
  for (std::size_t i = 1; i < n; ++i) {
    const double dx = d.x[i] - d.x[i - 1];
    if (dx > 0) {
      d.dt_min = std::min(d.dt_min, dx);
      if (!std::isfinite(d.dt_first)) d.dt_first = dx;
    }
  }
  return d;

}

// Stage 2: the search range over a and the separable-fit options.
SeparableFitOptions search_options(const Prepared& d, const ExpDecayOptions& options) {
  // Grid over a: from a·T = 1e-3 (a straight line to within 1e-3 of the
  // decay's amplitude) to a·dt = 50 (e^{−50}: the decay is complete within
  // the shortest sample interval); beyond both ends f(a) is flat.
  SeparableFitOptions so;
  so.theta_grid_min = 1e-3 / d.span;
  so.theta_grid_max = 50.0 / d.dt_min;
  so.theta_lower_bound = 0.0;
  so.loss = options.loss;
  so.polish = options.polish;
  // The TinySolver polish converges quadratically from anywhere in the basin,
  // so Brent only has to land in it: 1e-6 saves ~12 of ~60 objective
  // evaluations and changes a by < 1e-10 relative (bench/fit). The Ceres
  // reference path keeps the tighter default.
  if (options.polish == Polish::kTinySolver) so.brent_tolerance = 1e-6;
  if (options.initial && (*options.initial)[0] > 0) so.theta_start = (*options.initial)[0];
  return so;
}

// Stage 3: parameters, covariance (mapped from t_ref to t = 0), residuals.
void fill_parameters(const Prepared& d, const ExpDecayOptions& options,
                     const SeparableFitResult& fr, ExpDecayResult& r) {
  const std::size_t n = d.n;
  const std::vector<std::size_t>& order = d.order;
  const bool weighted = d.weighted;
  const double t_min = d.t_min;
  r.n = static_cast<int>(n);
  r.weighted = weighted;
  r.loss = to_string(options.loss.kind);
  r.loss_scale = options.loss.kind == Loss::kSquared ? 0.0 : options.loss.scale;
  r.polish = to_string(fr.polish_used);  // what ran: TinySolver falls back to Ceres for robust losses
  r.iterations = fr.iterations;
  r.converged = fr.converged;
  r.dof = fr.dof;
  r.t_ref = t_min;
  r.a_per_s = fr.theta;
  r.h0 = fr.linear[0];
  r.h1_at_t_ref = fr.linear[1];
  r.h1 = r.h1_at_t_ref * std::exp(r.a_per_s * t_min);
  // fr.covariance is (JᵀJ)⁻¹ s²; the PDG rule replaces s² by max(1, s²).
  r.covariance_factor = fr.s2;
  r.covariance_scale = options.covariance_scale == CovarianceScale::kAtLeastErrors && weighted
                           ? "at_least_errors"
                           : "residual";
  double rescale = 1.0;
  if (r.covariance_scale == "at_least_errors" && fr.s2 > 0 && fr.s2 < 1) {
    rescale = 1.0 / fr.s2;
    r.covariance_factor = 1.0;
  }
  for (std::size_t k = 0; k < 9; ++k) r.covariance_ref[k] = fr.covariance[k] * rescale;
  // Covariance of (a, h0, h1 = h1_ref e^{a t_ref}) by the Jacobian G of that map.
  {
    const double e = std::exp(r.a_per_s * t_min);
    const double G[3][3] = {{1, 0, 0}, {0, 1, 0}, {t_min * r.h1, 0, e}};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double v = 0;
        for (int k = 0; k < 3; ++k)
          for (int l = 0; l < 3; ++l) v += G[i][k] * r.covariance_ref[k * 3 + l] * G[j][l];
        r.covariance[i * 3 + j] = v;
      }
  }
  r.a_stderr = std::sqrt(r.covariance[0]);
  r.h0_stderr = std::sqrt(r.covariance[4]);
  r.h1_stderr = std::sqrt(r.covariance[8]);
  r.rss = fr.rss;
  r.s = std::sqrt(fr.s2);
  r.residuals.resize(n);
  for (std::size_t i = 0; i < n; ++i) r.residuals[order[i]] = fr.residuals[i];
}

// Stage 4: r², Durbin–Watson, lag-1 autocorrelation and AICc from the
// weighted residuals in time order (returned for the bootstrap).
std::vector<double> fit_statistics(const Prepared& d, const SeparableFitResult& fr,
                                   ExpDecayResult& r) {
  const std::size_t n = d.n;
  const std::vector<double>& y = d.y;
  const std::vector<double>& w = d.w;
  const bool weighted = d.weighted;
  // Weighted residuals in time order for r², DW and autocorrelation.
  std::vector<double> ew(n);
  double sw = 0, swy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double wi = weighted ? w[i] : 1.0;
    ew[i] = wi * fr.residuals[i];
    sw += wi * wi;
    swy += wi * wi * y[i];
  }
  const double ybar = swy / sw;
  double tss = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double wi = weighted ? w[i] : 1.0;
    tss += wi * wi * (y[i] - ybar) * (y[i] - ybar);
  }
  r.r2 = 1.0 - r.rss / tss;
  r.durbin_watson = durbin_watson(ew);
  r.lag1_autocorrelation = lag1_autocorrelation(ew);
  {
    const double N = static_cast<double>(n), k = 4.0;
    r.aicc = N - k - 1 > 0 ? N * std::log(r.rss / N) + 2 * k + 2 * k * (k + 1) / (N - k - 1) : kNaN;
  }
  return ew;
}

// Stage 5: profile-likelihood interval (Bates & Watts 1988, §6.1).
void profile_interval(const Prepared& d, const ExpDecayOptions& options,
                      const SeparableFitOptions& so, double tq, ExpDecayResult& r) {
  const ExpDecayBasis basis;
  const std::vector<double>& x = d.x;
  const std::vector<double>& y = d.y;
  const std::vector<double>& w = d.w;
  // Profile-likelihood interval: the projected objective is the profile of
  // the RSS over (h0, h1) at fixed a, so the interval is its sub-level set.
  ProjectedObjective f(basis, x, y, w, options.loss);
  const double f_min = f(r.a_per_s);
  const double f_cut = f_min * (1.0 + tq * tq / r.dof);
  // Root of f(a) = f_cut between a point inside the set and one outside,
  // in log a, by the Illinois variant of regula falsi (Dowell & Jarratt,
  // BIT 11, 168 (1971)): superlinear, and it never leaves the bracket.
  // f is known at both ends already (g = f − f_cut there). 1e-10 in log a
  // is far below any digit an interval is quoted to.
  auto bisect = [&](double inside, double g0, double outside, double g1) {
    double u0 = std::log(inside), u1 = std::log(outside);
    int side = 0;
    for (int it = 0; it < 100 && std::fabs(u1 - u0) > 1e-10; ++it) {
      const double um = (std::isfinite(g1) && g1 != g0) ? u1 - g1 * (u1 - u0) / (g1 - g0)
                                                         : 0.5 * (u0 + u1);
      const double gm = f(std::exp(um)) - f_cut;
      if ((gm <= 0) == (g0 <= 0)) {
        u0 = um;
        g0 = gm;
        if (side == -1) g1 *= 0.5;
        side = -1;
      } else {
        u1 = um;
        g1 = gm;
        if (side == 1) g0 *= 0.5;
        side = 1;
      }
    }
    return std::exp(0.5 * (u0 + u1));
  };
  const double a_hat = std::max(r.a_per_s, so.theta_grid_min);
  const double g_hat = (a_hat == r.a_per_s ? f_min : f(a_hat)) - f_cut;
  // The Wald ends a ± t·stderr are where the profile ends lie when f is
  // close to quadratic: tried first, they give the root finder a tight
  // bracket (a few evaluations instead of ~10 over a wide one). The result
  // does not depend on them: only the bracket does.
  const double wald_lo = r.a_per_s - tq * r.a_stderr, wald_hi = r.a_per_s + tq * r.a_stderr;
  const bool wald_ok = std::isfinite(r.a_stderr) && r.a_stderr > 0;
  // Lower end: a → 0+ is the straight-line limit; evaluate just above it.
  const double a_floor = 1e-6 * so.theta_grid_min;
  double lo = 0.0;
  double inside = a_hat, g_inside = g_hat;
  bool bracketed = false;
  if (wald_ok && wald_lo > a_floor && wald_lo < a_hat) {
    const double g = f(wald_lo) - f_cut;
    if (g > 0) {
      lo = bisect(a_hat, g_hat, wald_lo, g);
      bracketed = true;
    } else {
      inside = wald_lo;
      g_inside = g;
    }
  }
  if (!bracketed) {
    const double g_floor = f(a_floor) - f_cut;
    lo = g_floor <= 0 ? 0.0 : bisect(inside, g_inside, a_floor, g_floor);
  }
  double hi = kInf;
  inside = a_hat;
  g_inside = g_hat;
  double a = a_hat * 2;
  if (wald_ok && wald_hi > a_hat) {
    const double g = f(wald_hi) - f_cut;
    if (g > 0) {
      hi = bisect(a_hat, g_hat, wald_hi, g);
      a = kInf;  // done
    } else {
      inside = wald_hi;
      g_inside = g;
      a = wald_hi * 2;
    }
  }
  for (; a <= so.theta_grid_max * 1e3; a *= 2) {
    const double g = f(a) - f_cut;
    if (g > 0) {
      hi = bisect(inside, g_inside, a, g);
      break;
    }
    inside = a;
    g_inside = g;
  }
  r.a_ci95_profile = {lo, hi};
}

// Stage 6: residual block bootstrap (exp_decay.hpp, BootstrapOptions).
void block_bootstrap(const Prepared& d, const ExpDecayOptions& options, const SeparableFitOptions& so,
                     const SeparableFitResult& fr, const std::vector<double>& ew, ExpDecayResult& r) {
  const ExpDecayBasis basis;
  const std::size_t n = d.n;
  const std::vector<double>& x = d.x;
  const std::vector<double>& y = d.y;
  const std::vector<double>& w = d.w;
  const bool weighted = d.weighted;
  const auto& bo = options.bootstrap;
  int l = bo.block_length;
  if (l == 0) {
    // Lag-1 autocorrelation of residuals is biased low by about
    // (1 + 4ρ)/N (Kendall, Biometrika 41, 403 (1954), AR(1) with an
    // estimated mean); undo that before choosing the block length.
    const double N = static_cast<double>(n);
    const double rho0 = r.lag1_autocorrelation;
    const double rho = std::clamp(rho0 + (1 + 4 * rho0) / N, 0.0, 0.95);
    // Carlstein's AR(1) length, which minimises the MSE of the variance
    // estimate, times 1.5: at N = 30–100 the MSE optimum is too short for
    // interval coverage (its downward bias dominates). The factor is a
    // calibration, from Monte Carlo with AR(1) ρ = 0.5 noise (docs/fit.md).
    l = rho > 0 ? static_cast<int>(std::lround(1.5 * std::cbrt(1.5 * N) *
                                               std::pow(2 * rho / (1 - rho * rho), 2.0 / 3.0)))
                : 1;
  }
  l = std::clamp(l, 1, std::max(1, static_cast<int>(n) / 3));
  // Residuals rescaled by sqrt(N/dof) so their variance is that of the noise
  // (Davison & Hinkley, Bootstrap Methods, 1997, §6.2.3), and centred.
  double mean = 0;
  for (double e : ew) mean += e;
  mean /= static_cast<double>(n);
  const double infl = std::sqrt(static_cast<double>(n) / r.dof);
  std::vector<double> e0(n), fitted(n), yb(n);
  for (std::size_t i = 0; i < n; ++i) {
    e0[i] = (ew[i] - mean) * infl;
    fitted[i] = y[i] - fr.residuals[i];
  }
  SeparableFitOptions bso = so;
  bso.polish = Polish::kGaussNewton;
  bso.compute_covariance = false;
  // Bootstrap samples are perturbations of the data: search a ±1.5 decades
  // around the estimate (the grid's edge flags still catch a run-away).
  if (r.a_per_s > so.theta_grid_min) {
    bso.theta_grid_min = std::max(so.theta_grid_min, r.a_per_s / 30.0);
    bso.theta_grid_max = std::min(so.theta_grid_max, r.a_per_s * 30.0);
    if (!(bso.theta_grid_max > bso.theta_grid_min)) bso = so;
  }
  bso.brent_tolerance = 1e-6;
  SplitMix64 rng{bo.seed};
  std::vector<double> as;
  as.reserve(static_cast<std::size_t>(bo.replicates));
  for (int b = 0; b < bo.replicates; ++b) {
    for (std::size_t i = 0; i < n;) {
      const std::size_t s0 = rng.below(n);
      for (int j = 0; j < l && i < n; ++j, ++i) {
        const double wi = weighted ? w[i] : 1.0;
        yb[i] = fitted[i] + e0[(s0 + static_cast<std::size_t>(j)) % n] / wi;
      }
    }
    const SeparableFitResult br = fit_separable(basis, x, yb, w, bso);
    if (br.converged && std::isfinite(br.theta)) as.push_back(br.theta);
  }
  if (as.size() >= 10) {
    double m = 0, v = 0;
    for (double a : as) m += a;
    m /= static_cast<double>(as.size());
    for (double a : as) v += (a - m) * (a - m);
    r.bootstrap = true;
    r.bootstrap_replicates = static_cast<int>(as.size());
    r.bootstrap_block_length = l;
    r.a_stderr_bootstrap = std::sqrt(v / static_cast<double>(as.size() - 1));
    // Interval: a ± t_{0.975, b−1}·sd_boot with b = N/l blocks. The block
    // variance rests on about b independent blocks, so its t quantile has
    // b − 1 degrees of freedom, as in the batch-means method (Schmeiser,
    // Oper. Res. 30, 556 (1982)); the percentile interval is kept too.
    const int blocks = std::max(2, static_cast<int>(n) / l);
    const double tb = student_t_quantile(0.975, blocks - 1);
    r.a_ci95_bootstrap = {std::max(0.0, r.a_per_s - tb * r.a_stderr_bootstrap),
                          r.a_per_s + tb * r.a_stderr_bootstrap};
    r.a_ci95_bootstrap_percentile = {percentile(as, 0.025), percentile(as, 0.975)};
    r.a_ci95 = r.a_ci95_bootstrap;
    r.a_ci95_method = "block_bootstrap";
  } else {
    r.warnings.push_back("bootstrap failed: fewer than 10 of " +
                         std::to_string(bo.replicates) + " refits converged");
  }
}

// Stage 7: warnings (docs/design.md §4 hard cases).
void add_warnings(const Prepared& d, const SeparableFitResult& fr, ExpDecayResult& r) {
  const std::size_t n = d.n;
  const double t_min = d.t_min, span = d.span;
  // Warnings (docs/design.md §4 hard cases).
  if (!r.converged) r.warnings.push_back("fit did not converge: " + fr.message);
  const double aT = r.a_per_s * span;
  // a = 0+ (a straight line, h0 and h1 collinear) inside the profile
  // interval means the data do not show a decay at 95%.
  const bool zero_in_profile = r.a_ci95_profile[0] == 0.0;
  if (fr.status == SeparableStatus::kRankDeficient || fr.theta_at_grid_min || aT < 0.05 ||
      zero_in_profile)
    r.warnings.push_back("a is not identifiable: the decay is too slow for the time span (a*T = " +
                         fmt_g(aT) + (zero_in_profile ? ", a = 0 inside the profile interval" : "") +
                         "), h0 and h1 are nearly collinear");
  else if (!(r.a_stderr < r.a_per_s))
    r.warnings.push_back("a is poorly determined: a_stderr (" + fmt_g(r.a_stderr) + ") >= a (" +
                         fmt_g(r.a_per_s) + "); see a_ci95_profile");
  if (fr.theta_at_grid_max || r.a_per_s * d.dt_first > 5.0)
    r.warnings.push_back("decay faster than the sampling: a*dt = " + fmt_g(r.a_per_s * d.dt_first) +
                         " (the decay is over within the first sample interval); a is a lower bound");
  if (std::isfinite(r.lag1_autocorrelation) &&
      std::fabs(r.lag1_autocorrelation) > 1.96 / std::sqrt(static_cast<double>(n)))
    r.warnings.push_back("residuals are autocorrelated (lag-1 r = " + fmt_g(r.lag1_autocorrelation, 3) +
                         ", Durbin-Watson " + fmt_g(r.durbin_watson, 3) +
                         "): the covariance understates the uncertainty; use the bootstrap");
  if (!std::isfinite(r.h1))
    r.warnings.push_back("h1 at t = 0 overflows (t starts at " + fmt_g(t_min) +
                         " s); use h1_at_t_ref, the amplitude at t_ref");
  if (r.dof <= 2)
    r.warnings.push_back("only " + std::to_string(n) + " points (dof = " + std::to_string(r.dof) +
                         "): the intervals are wide and rest on the normality of the noise");
}

}  // namespace

ExpDecayResult fit_exp_decay(std::span<const double> t, std::span<const double> h,
                             std::span<const double> h_stderr, const ExpDecayOptions& options) {
  const Prepared d = prepare(t, h, h_stderr, options);
  const SeparableFitOptions so = search_options(d, options);
  const ExpDecayBasis basis;
  const SeparableFitResult fr = fit_separable(basis, d.x, d.y, d.w, so);
  ExpDecayResult r;
  fill_parameters(d, options, fr, r);
  const std::vector<double> ew = fit_statistics(d, fr, r);
  const double tq = r.dof > 0 ? student_t_quantile(0.975, r.dof) : kNaN;
  r.a_ci95_wald = {std::max(0.0, r.a_per_s - tq * r.a_stderr), r.a_per_s + tq * r.a_stderr};
  r.a_ci95 = r.a_ci95_wald;

  if (options.profile_ci && r.dof > 0 && std::isfinite(tq))
    profile_interval(d, options, so, tq, r);
  else
    r.a_ci95_profile = {kNaN, kNaN};
  if (options.bootstrap.enabled && r.dof > 0) block_bootstrap(d, options, so, fr, ew, r);
  add_warnings(d, fr, r);
  return r;
}

std::string ceres_version() { return CERES_VERSION_STRING; }

std::string eigen_version() {
  return std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
         std::to_string(EIGEN_MINOR_VERSION);
}

}  // namespace selfcharge::fit
