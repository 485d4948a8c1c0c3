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
  // The window must change log10 y by at least this much (|slope|·duration),
  // so a long flat saturation plateau, itself a straight line, is not taken
  // for the growth region. Default: ten times the tolerance.
  double min_change_log10 = 0.2;
  // Which sign of slope qualifies: growth (> 0), decay (< 0) or either.
  enum class Direction { kAny, kGrowth, kDecay };
  Direction direction = Direction::kAny;
  // Windows up to this fraction shorter than the longest valid one compete on
  // RMS: the longest window may include a point or two of the transient or
  // the plateau that lie just within the tolerance and bias the slope; a
  // slightly shorter, straighter window then wins.
  double length_slack = 0.1;
  // Which linear window is "the" region. kLongest: the longest (a steady
  // exponential phase, as the Turing model's). kLargestChange: the one over
  // which log10 y changes most (|slope| · duration), for a series whose
  // growth phase is short and steep and is followed by a long, shallow drift
  // that is itself straight (a DEM bed charging up and saturating); windows
  // within length_slack of that change then compete on RMS, as above.
  enum class Select { kLongest, kLargestChange };
  Select select = Select::kLongest;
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
  // Uncertainty of the slope over the window: least squares with the
  // variance inflated by (1 + r1)/(1 − r1) for lag-1 autocorrelated
  // residuals (r1 >= 0; see growth_rate.cpp), and a Student-t 95% interval
  // on the effective number of points.
  double rate_log10_stderr = 0;
  double rate_ln_stderr = 0;
  double rate_log10_ci95[2] = {0, 0};
  double lag1_autocorrelation = 0;  // of the residuals (reported unclamped)
  double effective_points = 0;      // points / inflation
};

// Method: every window [i, j) is fitted by least squares in O(1) from prefix
// sums; the longest window whose RMS deviation is within the tolerance and
// whose change passes min_change_log10 sets L; among windows of length
// ≥ (1 − length_slack)·L the one with the lowest RMS wins (RMS differences
// below 0.1% of the tolerance favour the longer window). The
// transient before and the saturation after it fail the tolerance and fall
// outside. O(N²) windows in the worst case (1e4 points: ~0.1 s).
// `log10_y` must be finite. Throws InputError on size mismatch or too few points.
GrowthRate fit_growth_rate(std::span<const double> t, std::span<const double> log10_y,
                           const GrowthRateOptions& options = {});

}  // namespace selfcharge::fit
