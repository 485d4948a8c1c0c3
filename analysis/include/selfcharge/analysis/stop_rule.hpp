#pragma once
// When a charging run has measured what it is for (RunOptions::stop_when =
// rate_known): judged on the run's time series so far, with the same growth
// fit the summary reports (analysis::fit_charge_growth), so the rate a
// stopped run reports is the one the rule accepted.
#include <span>
#include <string>

#include "selfcharge/dem/run.hpp"

namespace selfcharge::analysis {

struct RateKnownRule {
  double rate_rel = 0.1;        // 95% half-width of the rate / |rate|
  double flat_s = 0.2;          // saturation: this long after the growth window, flat
  double flat_decades = 0.1;    // flat: log10 q̄'s least-squares line changes by <= this over flat_s
  double decay_decades = 1.0;   // a decay by this many decades is measured whatever its precision
};

// Neither a decay nor a flat q̄ is accepted while the last flat_s is rising
// (its line climbs by more than three times the scatter about it): a dip
// that turns into growth goes on.
struct StopDecision {
  bool stop = false;
  std::string reason;  // "growth then saturation", "decay", "flat" (empty: go on)
};

// samples: the whole series so far (settling samples are left out).
StopDecision rate_known(std::span<const dem::Sample> samples, const RateKnownRule& rule);

}  // namespace selfcharge::analysis
