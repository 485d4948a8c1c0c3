// Longest linear region of log10 y(t); see growth_rate.hpp.
#include "selfcharge/fit/growth_rate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "selfcharge/core/error.hpp"

namespace selfcharge::fit {

bool GrowthRateOptions::IsValid(std::string* error) const {
  if (!(std::isfinite(tolerance_log10) && tolerance_log10 > 0)) {
    if (error) *error = "tolerance_log10 must be finite and > 0";
    return false;
  }
  if (min_points < 3) {
    if (error) *error = "min_points must be >= 3";
    return false;
  }
  if (!(length_slack >= 0 && length_slack < 1)) {
    if (error) *error = "length_slack must be in [0, 1)";
    return false;
  }
  if (!(std::isfinite(min_change_log10) && min_change_log10 >= 0)) {
    if (error) *error = "min_change_log10 must be finite and >= 0";
    return false;
  }
  return true;
}

namespace {

void check_growth_inputs(std::span<const double> t, std::span<const double> log10_y,
                         const GrowthRateOptions& options) {
  std::string err;
  if (!options.IsValid(&err)) throw InputError("growth-rate options: " + err);
  const std::size_t n = t.size();
  if (log10_y.size() != n)
    throw InputError("growth rate: t and log10 y differ in length (" + std::to_string(n) + " vs " +
                     std::to_string(log10_y.size()) + ")");
  if (n < options.min_points)
    throw InputError("growth rate: need at least " + std::to_string(options.min_points) +
                     " points (got " + std::to_string(n) + ")");
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(t[i]) || !std::isfinite(log10_y[i]))
      throw InputError("growth rate: point " + std::to_string(i) +
                       " is not finite (log10 of a zero or negative value?)");
    if (i > 0 && !(t[i] > t[i - 1]))
      throw InputError("growth rate: t must increase strictly (t[" + std::to_string(i) + "])");
  }
}

// Window regressions of log10 y on t from prefix sums of centred time
// (t − t0) and y (y − y0), for numerical stability; the window search.
class WindowSearch {
 public:
  WindowSearch(std::span<const double> time, std::span<const double> log10_y,
               const GrowthRateOptions& opts)
      : t(time), options(opts), n(time.size()), t0(time[0]), y0(log10_y[0]), S1(n + 1, 0),
        St(n + 1, 0), Sy(n + 1, 0), Stt(n + 1, 0), Sty(n + 1, 0), Syy(n + 1, 0),
        tol2(opts.tolerance_log10 * opts.tolerance_log10) {
    for (std::size_t i = 0; i < n; ++i) {
      const double u = time[i] - t0, v = log10_y[i] - y0;
      S1[i + 1] = S1[i] + 1;
      St[i + 1] = St[i] + u;
      Sy[i + 1] = Sy[i] + v;
      Stt[i + 1] = Stt[i] + u * u;
      Sty[i + 1] = Sty[i] + u * v;
      Syy[i + 1] = Syy[i] + v * v;
    }
  }

  struct Win {
    double slope, intercept, ms, r2;
  };
  // Window [i, j) statistics; false when it does not qualify.
  bool window(std::size_t i, std::size_t j, Win* w) const {
    const double m = S1[j] - S1[i];
    // Window means and central moments (differences of prefix sums; the
    // centring above keeps the cancellation small).
    const double mt = (St[j] - St[i]) / m, my = (Sy[j] - Sy[i]) / m;
    const double ctt = (Stt[j] - Stt[i]) - m * mt * mt;
    const double cty = (Sty[j] - Sty[i]) - m * mt * my;
    const double cyy = (Syy[j] - Syy[i]) - m * my * my;
    if (!(ctt > 0)) return false;
    const double slope = cty / ctt;
    const double rss = std::max(0.0, cyy - slope * cty);
    const double ms = rss / m;
    if (ms > tol2) return false;
    if (std::fabs(slope) * (t[j - 1] - t[i]) < options.min_change_log10) return false;
    if (options.direction == GrowthRateOptions::Direction::kGrowth && !(slope > 0)) return false;
    if (options.direction == GrowthRateOptions::Direction::kDecay && !(slope < 0)) return false;
    w->slope = slope;
    w->intercept = (y0 + my) - slope * (mt + t0);
    w->ms = ms;
    w->r2 = cyy > 0 ? 1.0 - rss / cyy : 1.0;
    return true;
  }

  // The window [i, j) as the result.
  void take(const Win& w, std::size_t i, std::size_t j, double rms, GrowthRate& g) const {
    g.found = true;
    g.rate_log10 = w.slope;
    g.rate_ln = w.slope * std::numbers::ln10;
    g.intercept_log10 = w.intercept;
    g.t_begin = t[i];
    g.t_end = t[j - 1];
    g.i_begin = i;
    g.i_end = j;
    g.r2 = w.r2;
    g.rms_log10 = rms;
  }

  // Windows [i, i + len) with i in [i_lo, i_hi] and i + len in [j_lo, j_hi]:
  // first the longest qualifying length L, then the lowest RMS among lengths
  // ≥ (1 − slack) L.
  GrowthRate search(std::size_t i_lo, std::size_t i_hi, std::size_t j_lo, std::size_t j_hi) const {
    if (options.select == GrowthRateOptions::Select::kLargestChange) return search_change(i_lo, i_hi, j_lo, j_hi);
    GrowthRate best;
    const std::size_t len_max = j_hi - i_lo;
    std::size_t L = 0;
    for (std::size_t len = len_max; len >= options.min_points && L == 0; --len) {
      Win w;
      for (std::size_t i = i_lo; i <= i_hi && i + len <= j_hi; ++i)
        if (i + len >= j_lo && window(i, i + len, &w)) {
          L = len;
          break;
        }
    }
    if (L == 0) return best;
    const auto L_min = std::max<std::size_t>(
        options.min_points,
        static_cast<std::size_t>(std::ceil((1.0 - options.length_slack) * static_cast<double>(L))));
    const double rms_eps = 1e-3 * options.tolerance_log10;
    double best_rms = std::numeric_limits<double>::infinity();
    for (std::size_t len = L; len >= L_min; --len) {
      for (std::size_t i = i_lo; i <= i_hi && i + len <= j_hi; ++i) {
        Win w;
        if (i + len < j_lo || !window(i, i + len, &w)) continue;
        const double rms = std::sqrt(w.ms);
        if (!(rms < best_rms - rms_eps) && best.found) continue;
        best_rms = rms;
        take(w, i, i + len, rms, best);
      }
    }
    return best;
  }

  // kLargestChange: the qualifying window with the largest change C =
  // |slope| · duration sets C; among windows changing ≥ (1 − slack) C the
  // lowest RMS wins (ties within 0.1% of the tolerance: the larger change).
  GrowthRate search_change(std::size_t i_lo, std::size_t i_hi, std::size_t j_lo, std::size_t j_hi) const {
    GrowthRate best;
    double c_max = -1;
    for (std::size_t i = i_lo; i <= i_hi; ++i)
      for (std::size_t j = std::max(j_lo, i + options.min_points); j <= j_hi; ++j) {
        Win w;
        if (window(i, j, &w)) c_max = std::max(c_max, std::fabs(w.slope) * (t[j - 1] - t[i]));
      }
    if (!(c_max >= 0)) return best;
    const double c_min = (1.0 - options.length_slack) * c_max, rms_eps = 1e-3 * options.tolerance_log10;
    double best_rms = std::numeric_limits<double>::infinity(), best_c = 0;
    for (std::size_t i = i_lo; i <= i_hi; ++i)
      for (std::size_t j = std::max(j_lo, i + options.min_points); j <= j_hi; ++j) {
        Win w;
        if (!window(i, j, &w)) continue;
        const double c = std::fabs(w.slope) * (t[j - 1] - t[i]), rms = std::sqrt(w.ms);
        if (c < c_min) continue;
        const bool better = rms < best_rms - rms_eps || (!(rms > best_rms + rms_eps) && c > best_c);
        if (best.found && !better) continue;
        best_rms = rms;
        best_c = c;
        take(w, i, j, rms, best);
      }
    return best;
  }

 private:
  std::span<const double> t;
  const GrowthRateOptions& options;
  std::size_t n;
  double t0, y0;
  std::vector<double> S1, St, Sy, Stt, Sty, Syy;
  double tol2;
};

}  // namespace

static GrowthRate choose_window(std::span<const double> t, std::span<const double> log10_y,
                           const GrowthRateOptions& options) {
  check_growth_inputs(t, log10_y, options);
  const std::size_t n = t.size();
  const WindowSearch ws(t, log10_y, options);
  auto search = [&](std::size_t i_lo, std::size_t i_hi, std::size_t j_lo, std::size_t j_hi) {
    return ws.search(i_lo, i_hi, j_lo, j_hi);
  };

  // Long series: O(N²) windows get slow beyond a few thousand points, so the
  // window is first chosen on every k-th point (N/k ≤ 1000), then its ends
  // are refined at full resolution within ±2k points of the coarse ends.
  constexpr std::size_t kExactLimit = 3000, kCoarse = 1000;
  if (n > kExactLimit) {
    const std::size_t k = (n + kCoarse - 1) / kCoarse;
    std::vector<double> tc, yc;
    for (std::size_t i = 0; i < n; i += k) {
      tc.push_back(t[i]);
      yc.push_back(log10_y[i]);
    }
    GrowthRateOptions oc = options;
    oc.min_points = std::max<std::size_t>(3, options.min_points / k);
    const GrowthRate coarse = choose_window(tc, yc, oc);
    if (!coarse.found) return coarse;
    const std::size_t ib = coarse.i_begin * k, ie = (coarse.i_end - 1) * k + 1;
    const std::size_t i_lo = ib > 2 * k ? ib - 2 * k : 0;
    const std::size_t i_hi = std::min(n - 1, ib + 2 * k);
    const std::size_t j_lo = ie > 2 * k ? ie - 2 * k : 0;
    const std::size_t j_hi = std::min(n, ie + 2 * k);
    const GrowthRate fine = search(i_lo, i_hi, std::max(j_lo, i_lo + options.min_points), j_hi);
    if (fine.found) return fine;
    GrowthRate mapped = coarse;  // indices back on the full series
    mapped.i_begin = ib;
    mapped.i_end = ie;
    return mapped;
  }
  return search(0, n - options.min_points, options.min_points, n);
}

namespace {
// Two-sided 95% quantile of Student's t with nu degrees of freedom
// (Cornish–Fisher expansion about the normal quantile; error < 2e-3 for
// nu >= 3, exact enough for an interval).
double t975(double nu) {
  const double z = 1.959963984540054;
  if (!(nu >= 1)) nu = 1;
  const double z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z;
  return z + (z3 + z) / (4 * nu) + (5 * z5 + 16 * z3 + 3 * z) / (96 * nu * nu) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * nu * nu * nu);
}

// The slope's uncertainty over the chosen window. Residuals of a simulated
// series sampled densely are autocorrelated, so the ordinary least-squares
// error (independent residuals) would be too small: with r1 the lag-1
// autocorrelation of the residuals, read as AR(1), the variance of the slope
// grows by (1 + r1)/(1 − r1) (the effective number of points shrinks by the
// same factor; Bartlett 1946, Bence 1995 for regression). r1 < 0 is not
// credited (factor 1).
void add_uncertainty(std::span<const double> t, std::span<const double> y, GrowthRate& g) {
  if (!g.found) return;
  const std::size_t i0 = g.i_begin, i1 = g.i_end, m = i1 - i0;
  double mt = 0, my = 0;
  for (std::size_t i = i0; i < i1; ++i) {
    mt += t[i];
    my += y[i];
  }
  mt /= static_cast<double>(m);
  my /= static_cast<double>(m);
  double stt = 0, sty = 0;
  for (std::size_t i = i0; i < i1; ++i) {
    stt += (t[i] - mt) * (t[i] - mt);
    sty += (t[i] - mt) * (y[i] - my);
  }
  const double b = sty / stt, a = my - b * mt;
  std::vector<double> r(m);
  double rss = 0;
  for (std::size_t i = i0; i < i1; ++i) {
    r[i - i0] = y[i] - (a + b * t[i]);
    rss += r[i - i0] * r[i - i0];
  }
  double c1 = 0;
  for (std::size_t k = 1; k < m; ++k) c1 += r[k] * r[k - 1];
  const double r1 = rss > 0 ? std::clamp(c1 / rss, 0.0, 0.99) : 0.0;
  const double inflation = (1 + r1) / (1 - r1);
  const double dof = static_cast<double>(m) - 2.0;
  const double s2 = dof > 0 ? rss / dof : 0.0;
  g.lag1_autocorrelation = c1 / std::max(rss, std::numeric_limits<double>::min());
  g.effective_points = static_cast<double>(m) / inflation;
  g.rate_log10_stderr = std::sqrt(s2 / stt * inflation);
  g.rate_ln_stderr = g.rate_log10_stderr * std::numbers::ln10;
  const double q = t975(std::max(1.0, g.effective_points - 2.0));
  g.rate_log10_ci95[0] = g.rate_log10 - q * g.rate_log10_stderr;
  g.rate_log10_ci95[1] = g.rate_log10 + q * g.rate_log10_stderr;
}

}  // namespace

GrowthRate fit_growth_rate(std::span<const double> t, std::span<const double> log10_y,
                           const GrowthRateOptions& options) {
  GrowthRate g = choose_window(t, log10_y, options);
  add_uncertainty(t, log10_y, g);
  return g;
}

}  // namespace selfcharge::fit
