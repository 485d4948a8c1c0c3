// The run-length-independent growth rate of a Turing run (turing_rate.hpp).
#include "selfcharge/pipeline/turing.hpp"

#include <cmath>
#include <limits>
#include <vector>

namespace selfcharge::pipeline {

namespace {

struct Fit3 {
  bool ok = false;
  double a = 0, r = 0, b = 0;  // y = a + r t + b log10 t
  double r_var_unit = 0;       // (XᵀX)⁻¹ entry of r (times s² gives the variance)
  double rss = 0;
  std::size_t n = 0;
};

// Least squares of y on (1, τ, ℓ) with τ = (t − t0)/T and ℓ = log10 t − mean,
// scaled for conditioning, solved by Gaussian elimination with pivoting.
Fit3 fit3(const std::vector<double>& t, const std::vector<double>& y, std::size_t i0, std::size_t i1) {
  Fit3 f;
  f.n = i1 - i0;
  if (f.n < 4) return f;
  const double t0 = t[i0], T = t[i1 - 1] - t[i0];
  if (!(T > 0)) return f;
  double lm = 0;
  for (std::size_t i = i0; i < i1; ++i) lm += std::log10(t[i]);
  lm /= static_cast<double>(f.n);
  double M[3][4] = {};
  for (std::size_t i = i0; i < i1; ++i) {
    const double x[3] = {1.0, (t[i] - t0) / T, std::log10(t[i]) - lm};
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) M[r][c] += x[r] * x[c];
      M[r][3] += x[r] * y[i];
    }
  }
  // Inverse of the normal matrix (for the variance) and the solution.
  double A[3][6];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 6; ++c) A[r][c] = c < 3 ? M[r][c] : (c - 3 == r ? 1.0 : 0.0);
  for (int c = 0; c < 3; ++c) {
    int piv = c;
    for (int r = c + 1; r < 3; ++r)
      if (std::fabs(A[r][c]) > std::fabs(A[piv][c])) piv = r;
    if (!(std::fabs(A[piv][c]) > 1e-300)) return f;
    for (int k = 0; k < 6; ++k) std::swap(A[c][k], A[piv][k]);
    const double d = A[c][c];
    for (int k = 0; k < 6; ++k) A[c][k] /= d;
    for (int r = 0; r < 3; ++r)
      if (r != c) {
        const double m = A[r][c];
        for (int k = 0; k < 6; ++k) A[r][k] -= m * A[c][k];
      }
  }
  double beta[3];
  for (int r = 0; r < 3; ++r) beta[r] = A[r][3] * M[0][3] + A[r][4] * M[1][3] + A[r][5] * M[2][3];
  // Condition check: a near-singular design (τ and ℓ collinear on a short
  // window) shows as a huge variance, which the caller reports as it is.
  f.r = beta[1] / T;
  f.b = beta[2];
  f.a = beta[0] - beta[1] * t0 / T - beta[2] * lm;
  f.r_var_unit = A[1][4] / (T * T);
  for (std::size_t i = i0; i < i1; ++i) {
    const double e = y[i] - (f.a + f.r * t[i] + f.b * std::log10(t[i]));
    f.rss += e * e;
  }
  f.ok = std::isfinite(f.r) && f.r_var_unit >= 0;
  return f;
}

}  // namespace

AsymptoticRate fit_asymptotic_rate(const turing::Series& s, double t_transient, std::size_t min_points) {
  AsymptoticRate out;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out.t_transient = t_transient;
  out.rate_log10 = out.rate_log10_stderr = out.rate_log10_lsq_stderr = out.rate_log10_late = out.nu = nan;
  std::vector<double> t, y;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    const double c = s.mean_abs_C[i];
    if (!(c > 0) || !std::isfinite(c)) break;  // log10 undefined from here on
    t.push_back(s.t[i]);
    y.push_back(std::log10(c));
  }
  const double t_last = t.empty() ? 0.0 : t.back();
  // The window needs as much time after the transient as the transient took
  // (so the t and log t terms separate), and at least min_points outputs.
  const double first_positive = s.t.size() > 1 ? s.t[1] : 1.0;
  out.min_t_end = std::max(2.0 * t_transient, first_positive * static_cast<double>(min_points));
  std::size_t i0 = 0;
  while (i0 < t.size() && (t[i0] < t_transient || !(t[i0] > 0))) ++i0;
  const std::size_t i1 = t.size();
  out.t_begin = i0 < t.size() ? t[i0] : t_transient;
  out.t_end = t_last;
  out.points = i1 > i0 ? i1 - i0 : 0;
  if (t_last < out.min_t_end * (1 - 1e-12) || out.points < min_points) {
    out.status = "run_too_short";
    return out;
  }
  const Fit3 f = fit3(t, y, i0, i1);
  if (!f.ok) {
    out.status = "run_too_short";
    return out;
  }
  out.found = true;
  out.status = "ok";
  out.rate_log10 = f.r;
  out.nu = -f.b * 1.0;  // y = a + r t − ν log10 t
  out.intercept_log10 = f.a;
  const double s2 = f.n > 3 ? f.rss / static_cast<double>(f.n - 3) : 0.0;
  out.rms_log10 = std::sqrt(f.rss / static_cast<double>(f.n));
  out.rate_log10_lsq_stderr = std::sqrt(s2 * f.r_var_unit);
  // The later half of the window.
  const double t_mid = 0.5 * (out.t_begin + out.t_end);
  std::size_t j0 = i0;
  while (j0 < i1 && t[j0] < t_mid) ++j0;
  double shift = 0;
  if (i1 - j0 >= min_points / 2 && i1 - j0 >= 4) {
    const Fit3 h = fit3(t, y, j0, i1);
    if (h.ok) {
      out.rate_log10_late = h.r;
      shift = h.r - f.r;
    }
  }
  // The window's bias falls roughly like 1/(its centre): the full window's
  // centre is ~T/2, the later half's ~3T/4, so the full window's bias is
  // about 3 × their difference (measured on the defaults at t_end 2e4, 1e5,
  // 4e5: the actual error against the dispersion rate is 0.4–2.6 × the shift).
  out.rate_log10_stderr = std::hypot(out.rate_log10_lsq_stderr, 3.0 * shift);
  return out;
}

}  // namespace selfcharge::pipeline
