#include "selfcharge/fit/stats.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace selfcharge::fit {

namespace {
// Continued fraction of I_x(a, b) (NR3 §6.4, betacf), modified Lentz.
double beta_cf(double a, double b, double x) {
  constexpr int kMaxIter = 300;
  constexpr double kEps = 1e-16;
  constexpr double kFpMin = 1e-300;
  const double qab = a + b, qap = a + 1.0, qam = a - 1.0;
  double c = 1.0, d = 1.0 - qab * x / qap;
  if (std::fabs(d) < kFpMin) d = kFpMin;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= kMaxIter; ++m) {
    const double dm = m;
    const double m2 = 2.0 * dm;
    double aa = dm * (b - dm) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < kFpMin) d = kFpMin;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kFpMin) c = kFpMin;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + dm) * (qab + dm) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < kFpMin) d = kFpMin;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kFpMin) c = kFpMin;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::fabs(del - 1.0) < kEps) break;
  }
  return h;
}
}  // namespace

double incomplete_beta(double a, double b, double x) {
  if (!(x > 0)) return 0.0;
  if (!(x < 1)) return 1.0;
  const double lbt = std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) +
                     b * std::log1p(-x);
  const double bt = std::exp(lbt);
  // The continued fraction converges fast for x < (a+1)/(a+b+2); use the symmetry otherwise.
  if (x < (a + 1.0) / (a + b + 2.0)) return bt * beta_cf(a, b, x) / a;
  return 1.0 - bt * beta_cf(b, a, 1.0 - x) / b;
}

double student_t_cdf(double t, double dof) {
  if (std::isinf(t)) return t > 0 ? 1.0 : 0.0;
  // P(|T| > |t|) = I_{ν/(ν+t²)}(ν/2, 1/2).
  const double x = dof / (dof + t * t);
  const double tail = 0.5 * incomplete_beta(0.5 * dof, 0.5, x);
  return t > 0 ? 1.0 - tail : tail;
}

namespace {
double student_t_pdf(double t, double dof) {
  const double lc = std::lgamma(0.5 * (dof + 1)) - std::lgamma(0.5 * dof) -
                    0.5 * std::log(dof * std::numbers::pi);
  return std::exp(lc - 0.5 * (dof + 1) * std::log1p(t * t / dof));
}
}  // namespace

double student_t_quantile(double p, double dof) {
  if (!(p > 0 && p < 1) || !(dof > 0)) return std::numeric_limits<double>::quiet_NaN();
  if (p == 0.5) return 0.0;
  if (p < 0.5) return -student_t_quantile(1.0 - p, dof);
  // Closed forms for ν = 1 (Cauchy) and ν = 2.
  if (dof == 1) return std::tan(std::numbers::pi * (p - 0.5));
  if (dof == 2) return (2 * p - 1) / std::sqrt(2 * p * (1 - p));
  // Fits ask for the same (p, ν) over and over (Monte Carlo, bootstrap,
  // repeated analyses): a one-entry cache per thread makes that free.
  thread_local double cached_p = -1, cached_dof = -1, cached_t = 0;
  if (p == cached_p && dof == cached_dof) return cached_t;
  // Start: normal quantile (Abramowitz & Stegun 26.2.23, |error| < 4.5e-4)
  // carried to t by the Cornish–Fisher expansion (A&S 26.7.5); then Newton
  // on the CDF, safeguarded by bisection of the bracket [lo, hi].
  const double q = 1 - p, tt = std::sqrt(-2 * std::log(q));
  const double z = tt - (2.515517 + 0.802853 * tt + 0.010328 * tt * tt) /
                            (1 + 1.432788 * tt + 0.189269 * tt * tt + 0.001308 * tt * tt * tt);
  const double z2 = z * z, z3 = z2 * z, z5 = z3 * z2, z7 = z5 * z2;
  double t = z + (z3 + z) / (4 * dof) + (5 * z5 + 16 * z3 + 3 * z) / (96 * dof * dof) +
             (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * dof * dof * dof);
  double lo = 0, hi = std::numeric_limits<double>::infinity();
  for (int it = 0; it < 100; ++it) {
    const double F = student_t_cdf(t, dof);
    if (F < p)
      lo = t;
    else
      hi = t;
    const double step = (F - p) / student_t_pdf(t, dof);
    double tn = t - step;
    if (!(tn > lo && tn < hi)) tn = std::isfinite(hi) ? 0.5 * (lo + hi) : 2 * t;
    const bool done = std::fabs(tn - t) <= 1e-14 * std::fabs(t);
    t = tn;
    if (done) break;
  }
  cached_p = p;
  cached_dof = dof;
  cached_t = t;
  return t;
}

double durbin_watson(std::span<const double> e) {
  if (e.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  double num = 0, den = e[0] * e[0];
  for (std::size_t i = 1; i < e.size(); ++i) {
    const double d = e[i] - e[i - 1];
    num += d * d;
    den += e[i] * e[i];
  }
  return den > 0 ? num / den : std::numeric_limits<double>::quiet_NaN();
}

double lag1_autocorrelation(std::span<const double> e) {
  if (e.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  double num = 0, den = e[0] * e[0];
  for (std::size_t i = 1; i < e.size(); ++i) {
    num += e[i] * e[i - 1];
    den += e[i] * e[i];
  }
  return den > 0 ? num / den : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace selfcharge::fit
