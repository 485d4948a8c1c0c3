// Start of the decay ("t0 auto") and the level sensitivity a(level); see imaging.hpp.
#include <algorithm>
#include <cmath>
#include <limits>

#include "selfcharge/core/error.hpp"
#include "selfcharge/imaging/imaging.hpp"
#include "crossings.hpp"
#include "parallel.hpp"

namespace selfcharge::imaging {

bool DecayStartOptions::IsValid(std::string* error) const {
  auto bad = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (median_points < 1 || median_points % 2 == 0)
    return bad("DecayStartOptions.median_points must be odd and >= 1");
  if (!(tolerance_sigma >= 0) || !std::isfinite(tolerance_sigma))
    return bad("DecayStartOptions.tolerance_sigma must be finite and >= 0");
  if (min_points_after < 1) return bad("DecayStartOptions.min_points_after must be >= 1");
  return true;
}

DecayStart find_decay_start(std::span<const double> t, std::span<const double> h,
                            std::span<const double> e, const DecayStartOptions& o) {
  std::string err;
  if (!o.IsValid(&err)) throw InputError(err);
  if (t.size() != h.size() || (!e.empty() && e.size() != h.size()))
    throw InputError("find_decay_start: t, height (and height_stderr) differ in length");
  DecayStart d;
  const std::size_t n = h.size();
  if (n < static_cast<std::size_t>(o.min_points_after)) return d;
  // Running median: one bright window (an outlier burst) cannot become the peak.
  const std::size_t r = static_cast<std::size_t>(o.median_points / 2);
  std::vector<double> sm(n), buf;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i >= r ? i - r : 0, b = std::min(n, i + r + 1);
    buf.assign(h.begin() + static_cast<long>(a), h.begin() + static_cast<long>(b));
    std::nth_element(buf.begin(), buf.begin() + static_cast<long>(buf.size() / 2), buf.end());
    sm[i] = buf[buf.size() / 2];
  }
  // The peak must leave min_points_after windows for the fit.
  const std::size_t last = n - static_cast<std::size_t>(o.min_points_after);
  std::size_t ipk = 0;
  for (std::size_t i = 1; i <= last; ++i)
    if (sm[i] > sm[ipk]) ipk = i;
  std::size_t start = ipk;
  if (o.tolerance_sigma > 0 && !e.empty()) {
    for (std::size_t i = 0; i < ipk; ++i) {
      const double s = std::hypot(e[i], e[ipk]);
      if (sm[ipk] - sm[i] <= o.tolerance_sigma * s) {
        // Earliest window of a flat top: only if every window from it to the
        // peak is on the top too (a rise interrupted by a dip is not a top).
        bool flat = true;
        for (std::size_t j = i; j < ipk && flat; ++j)
          flat = sm[ipk] - sm[j] <= o.tolerance_sigma * std::hypot(e[j], e[ipk]);
        if (flat) {
          start = i;
          break;
        }
      }
    }
  }
  d.found = true;
  d.index = start;
  d.t_s = t[start];
  d.peak_height = sm[start];
  d.fit_from = start == 0 ? 0 : std::min(start + 1, last);
  d.skipped = d.fit_from;
  return d;
}

bool LevelSensitivityOptions::IsValid(std::string* error) const {
  if (levels < 2) {
    if (error) *error = "LevelSensitivityOptions.levels must be >= 2";
    return false;
  }
  return true;
}

namespace {
// Heights crossed at `level`, as fit input (only the superpositions crossed).
RateEstimate fit_at_level(const RowProfiles& p, const detail::SmoothedProfiles& sp,
                          std::span<const double> t, double level, const RateFit& fit,
                          const CrossingOptions& co, int* points) {
  const auto hs = detail::crossing_heights(p, sp, level, co);
  std::vector<double> tt, hh, ee;
  for (std::size_t k = 0; k < hs.size(); ++k) {
    if (!hs[k].found || !(hs[k].stderr_px > 0)) continue;
    tt.push_back(t[k]);
    hh.push_back(hs[k].height_px);
    ee.push_back(hs[k].stderr_px);
  }
  *points = static_cast<int>(tt.size());
  if (tt.size() < 4) return {};
  try {
    return fit(tt, hh, ee);
  } catch (const InputError&) {
    return {};  // e.g. constant heights at a level on the bed's edge: no fit there
  }
}
}  // namespace

LevelSensitivity level_sensitivity(const RowProfiles& p, std::span<const double> t,
                                   const LevelChoice& choice, const RateFit& fit,
                                   const LevelSensitivityOptions& o) {
  std::string err;
  if (!o.IsValid(&err)) throw InputError(err);
  if (t.size() != p.profile.size())
    throw InputError("level_sensitivity: one time per superposition expected (" +
                     std::to_string(t.size()) + " vs " + std::to_string(p.profile.size()) + ")");
  if (!fit) throw InputError("level_sensitivity: no fit function given");
  LevelSensitivity s;
  s.chosen_level = choice.value;
  int chosen_points = 0;
  // The smoothing is the same at every level (crossings.hpp): once.
  const detail::SmoothedProfiles sp = detail::smooth_profiles(p, o.crossing.smooth_rows);
  s.chosen = fit_at_level(p, sp, t, choice.value, fit, o.crossing, &chosen_points);
  const double lo = choice.noise_floor, hi = choice.upper_limit;
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  s.a_min = kNaN;
  s.a_max = kNaN;
  // The levels' fits are independent: computed on every core, collected in order.
  const int nl = hi > lo ? o.levels : 0;
  std::vector<RateEstimate> fits(static_cast<std::size_t>(nl));
  std::vector<int> fit_points(static_cast<std::size_t>(nl));
  detail::parallel_for(nl, [&](int i) {
    const double L = lo + (hi - lo) * (i + 0.5) / o.levels;
    fits[static_cast<std::size_t>(i)] = fit_at_level(p, sp, t, L, fit, o.crossing, &fit_points[static_cast<std::size_t>(i)]);
  });
  for (int i = 0; i < nl; ++i) {
    // Cell centres, as choose_level() spaces its candidates.
    const double L = lo + (hi - lo) * (i + 0.5) / o.levels;
    const int pts = fit_points[static_cast<std::size_t>(i)];
    const RateEstimate& r = fits[static_cast<std::size_t>(i)];
    s.level.push_back(L);
    s.points.push_back(pts);
    s.a_per_s.push_back(r.ok ? r.a_per_s : kNaN);
    s.a_stderr.push_back(r.ok ? r.a_stderr : kNaN);
    s.a_ci95_lo.push_back(r.ok ? r.a_ci95[0] : kNaN);
    s.a_ci95_hi.push_back(r.ok ? r.a_ci95[1] : kNaN);
    if (!r.ok) continue;
    s.a_min = std::isnan(s.a_min) ? r.a_per_s : std::min(s.a_min, r.a_per_s);
    s.a_max = std::isnan(s.a_max) ? r.a_per_s : std::max(s.a_max, r.a_per_s);
    if (s.chosen.ok) {
      if (s.chosen.a_stderr > 0)
        s.max_shift_sigma = std::max(s.max_shift_sigma,
                                     std::abs(r.a_per_s - s.chosen.a_per_s) / s.chosen.a_stderr);
      if (r.a_per_s < s.chosen.a_ci95[0] || r.a_per_s > s.chosen.a_ci95[1]) ++s.outside_chosen_interval;
    }
  }
  // Weighted scatter of a(level) about its weighted mean (see the header).
  double sw = 0, swa = 0;
  int m = 0;
  for (std::size_t i = 0; i < s.level.size(); ++i)
    if (std::isfinite(s.a_per_s[i]) && s.a_stderr[i] > 0) {
      const double w = 1.0 / (s.a_stderr[i] * s.a_stderr[i]);
      sw += w;
      swa += w * s.a_per_s[i];
      ++m;
    }
  if (m >= 2) {
    const double mean = swa / sw;
    for (std::size_t i = 0; i < s.level.size(); ++i)
      if (std::isfinite(s.a_per_s[i]) && s.a_stderr[i] > 0)
        s.chi2 += std::pow((s.a_per_s[i] - mean) / s.a_stderr[i], 2);
    s.chi2_dof = m - 1;
    s.sensitive = s.chi2 > s.chi2_dof + 3.0 * std::sqrt(2.0 * s.chi2_dof);
  }
  char buf[300];
  if (!s.chosen.ok) {
    s.verdict = "no fit at the chosen level: sensitivity not assessed";
  } else if (std::isnan(s.a_min)) {
    s.verdict = "no level of the range gave a fit: sensitivity not assessed";
  } else {
    std::snprintf(buf, sizeof buf,
                  "a ranges over [%.4g, %.4g] 1/s across gray levels %.4g..%.4g (chosen %.4g: "
                  "a = %.4g, 95%% [%.4g, %.4g]); scatter chi2 = %.1f for %d dof: %s",
                  s.a_min, s.a_max, lo, hi, choice.value, s.chosen.a_per_s, s.chosen.a_ci95[0],
                  s.chosen.a_ci95[1], s.chi2, s.chi2_dof,
                  s.sensitive ? "a depends on the level beyond its own errors"
                              : "a does not depend on the level beyond its own errors");
    s.verdict = buf;
  }
  return s;
}

}  // namespace selfcharge::imaging
