#pragma once
// Growth rate of a simulated series: slope of log10 y(t) over its longest
// linear region (paper Fig. 2c, 4c), skipping the initial transient and the
// saturation. Used by sim/turing and sim/dem.
#include <cstddef>
#include <span>
#include <string>

namespace selfcharge::fit {

struct GrowthRateOptions {
  // Largest RMS deviation (decades of log10 y) of the points from the fitted
  // line for a region to count as linear.
  double tolerance_log10 = 0.02;
  std::size_t min_points = 5;
  bool IsValid(std::string* error) const;
};

struct GrowthRate {
  bool found = false;
  double rate_log10 = 0;  // decades per time unit
  double rate_ln = 0;     // = rate_log10 * ln 10
  double intercept_log10 = 0;
  double t_begin = 0, t_end = 0;
  std::size_t i_begin = 0, i_end = 0;  // [i_begin, i_end) of the input
  double r2 = 0;
  double rms_log10 = 0;
};

// `log10_y` must be finite. Throws InputError on size mismatch or too few points.
GrowthRate fit_growth_rate(std::span<const double> t, std::span<const double> log10_y,
                           const GrowthRateOptions& options = {});

}  // namespace selfcharge::fit
