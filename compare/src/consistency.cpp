// The parameter region of a rate map consistent with a measured rate.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "selfcharge/compare/compare.hpp"
#include "selfcharge/core/format.hpp"

namespace selfcharge::compare {

const char* to_string(CompareMode m) { return m == CompareMode::kRate ? "rate" : "onset_side"; }

double measured_in_map_units(const RateMap& map, double a_per_s, const Conventions& c) {
  const double per_s = height_rate_to_charge_log10(a_per_s, c);
  if (map.time_unit == "s") return per_s;
  // decades per model time unit = decades per second · seconds per unit.
  return c.has_time_scale() ? per_s * c.turing_time_scale_s : std::nan("");
}

namespace {

std::string range_text(double lo, double hi) {
  return lo == hi ? format_number(lo) : format_number(lo) + " to " + format_number(hi);
}

void describe(const RateMap& map, Consistency& k) {
  std::ostringstream s;
  const std::string sim = map.simulator == "dem" ? "The DEM map" : "The Turing map";
  if (k.with_rate == 0 && k.mode == CompareMode::kRate) {
    s << sim << " (" << map.source.filename().string()
      << ") holds no rate at any point, so it can neither support nor exclude the measurement.";
  } else if (k.mode == CompareMode::kOnsetSide && k.measured_sign == 0) {
    s << "The measured interval contains a = 0, so it does not decide between growth and decay: by the onset "
         "side alone it is consistent with every point of the Turing map.";
  } else if (!k.any) {
    s << "The measurement is not consistent with " << (map.simulator == "dem" ? "the DEM" : "the Turing model")
      << " anywhere on this map (" << k.with_rate << " points with a rate"
      << (k.mode == CompareMode::kOnsetSide ? ", compared by onset side only" : "") << ").";
  } else {
    s << "The measurement is consistent with " << (map.simulator == "dem" ? "the DEM" : "the Turing model") << " at "
      << k.count << " of " << k.with_rate << " points"
      << (k.mode == CompareMode::kOnsetSide
              ? (k.measured_sign > 0 ? " (onset side only: the points that grow)" : " (onset side only: the points that do not grow)")
              : "")
      << ", spanning "
      << map.x_name << " " << range_text(k.x_min, k.x_max) << " and " << map.y_name << " "
      << range_text(k.y_min, k.y_max) << ".";
  }
  k.sentence = s.str();
}

}  // namespace

Consistency consistent_region(const RateMap& map, double a, double a_lo, double a_hi, const Conventions& c) {
  Consistency k;
  const std::size_t n = map.x.size() * map.y.size();
  k.consistent.assign(n, 0);
  const bool onset_side = map.simulator == "turing" && map.time_unit != "s" && !c.has_time_scale();
  k.mode = onset_side ? CompareMode::kOnsetSide : CompareMode::kRate;
  if (!onset_side) {
    k.target = measured_in_map_units(map, a, c);
    k.target_lo = measured_in_map_units(map, a_lo, c);
    k.target_hi = measured_in_map_units(map, a_hi, c);
    if (k.target_lo > k.target_hi) std::swap(k.target_lo, k.target_hi);
  }
  // Onset side: a measured growth is an interval above 0 (a > 0 is the
  // height decaying, i.e. the charge growing).
  const bool measured_grows = a_lo > 0;
  const bool measured_decays = a_hi < 0;
  k.measured_sign = measured_grows ? 1 : measured_decays ? -1 : 0;
  for (std::size_t iy = 0; iy < map.ny(); ++iy)
    for (std::size_t ix = 0; ix < map.nx(); ++ix) {
      const std::size_t i = map.index(ix, iy);
      if (!map.done.empty() && !map.done[i]) continue;
      bool ok = false;
      if (onset_side) {
        if (map.onset.empty() || !std::isfinite(map.rate_log10[i])) continue;
        ++k.with_rate;
        ok = (measured_grows && map.onset[i] == 1) || (measured_decays && map.onset[i] == 0) ||
             (!measured_grows && !measured_decays);
      } else {
        const double r = map.rate_log10[i];
        if (!std::isfinite(r)) continue;
        ++k.with_rate;
        double se = map.rate_log10_stderr[i];
        if (!std::isfinite(se) || se < 0) se = 0;
        ok = r + c.z * se >= k.target_lo && r - c.z * se <= k.target_hi;
      }
      if (!ok) continue;
      k.consistent[i] = 1;
      ++k.count;
      const double x = map.x[ix], y = map.y[iy];
      if (k.count == 1) {
        k.x_min = k.x_max = x;
        k.y_min = k.y_max = y;
      } else {
        k.x_min = std::min(k.x_min, x);
        k.x_max = std::max(k.x_max, x);
        k.y_min = std::min(k.y_min, y);
        k.y_max = std::max(k.y_max, y);
      }
    }
  k.any = k.count > 0;
  describe(map, k);
  return k;
}

}  // namespace selfcharge::compare
