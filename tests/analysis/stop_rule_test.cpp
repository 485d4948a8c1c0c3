// The rate_known stop rule on synthetic q̄ series whose answer is known:
// growth then saturation stops once both are seen, not before; a decay stops
// once its rate is measured; flat noise stops as flat; growth that never
// saturates never stops. Series sampled every 1 ms, small deterministic
// noise (0.005 decades, a fixed pseudo-random sequence).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "selfcharge/analysis/stop_rule.hpp"
#include "selfcharge/core/random.hpp"

namespace selfcharge::analysis {
namespace {

// log10 q̄(t) over [0, t_end] of agitation (phase 1), after 0.1 s of settling.
std::vector<dem::Sample> series(double t_end, const std::function<double(double)>& log10_q, double noise = 0.005) {
  std::vector<dem::Sample> s;
  for (int k = 0; k <= static_cast<int>(std::lround((t_end + 0.1) / 1e-3)); ++k) {
    dem::Sample r;
    r.t_s = 1e-3 * k;
    r.phase = r.t_s >= 0.1 ? 1 : 0;
    const double ta = std::max(0.0, r.t_s - 0.1);
    const double e = noise * (2 * dem::uniform_random(5, 0, static_cast<std::uint64_t>(k), 0) - 1);
    r.q_bar_C = std::pow(10.0, log10_q(ta) + e);
    s.push_back(r);
  }
  return s;
}

RateKnownRule rule() {
  RateKnownRule r;
  r.rate_rel = 0.1;
  r.flat_s = 0.2;
  r.flat_decades = 0.1;
  r.decay_decades = 1.0;
  return r;
}

// Growth at 10 decades/s for 0.3 s from -14, then flat at -11.
double grow_then_flat(double ta) { return ta < 0.3 ? -14.0 + 10.0 * ta : -11.0; }

TEST(StopRule, GrowthThenSaturationStopsOnceTheSaturationHasLastedFlatS) {
  // 0.35 s in: the growth is measured but only 0.05 s of saturation follow.
  EXPECT_FALSE(rate_known(series(0.35, grow_then_flat), rule()).stop);
  // 0.6 s in: 0.3 s of saturation.
  const StopDecision d = rate_known(series(0.6, grow_then_flat), rule());
  EXPECT_TRUE(d.stop);
  EXPECT_EQ(d.reason, "growth then saturation");
}

TEST(StopRule, GrowthThatNeverSaturatesNeverStops) {
  for (double t : {0.3, 0.6, 1.0})
    EXPECT_FALSE(rate_known(series(t, [](double ta) { return -14.0 + 3.0 * ta; }), rule()).stop) << t;
}

TEST(StopRule, ADecayStopsOnceItsRateIsMeasured) {
  const StopDecision d = rate_known(series(0.5, [](double ta) { return -14.0 - 2.0 * ta; }), rule());
  EXPECT_TRUE(d.stop);
  EXPECT_EQ(d.reason, "decay");
  // A slow decay, 0.05 decades over 0.25 s, is not yet measured to 10%.
  EXPECT_FALSE(rate_known(series(0.25, [](double ta) { return -14.0 - 0.2 * ta; }, 0.02), rule()).stop);
}

TEST(StopRule, FlatNoiseStopsAsFlatAfterTwiceFlatS) {
  auto flat = [](double) { return -14.0; };
  EXPECT_FALSE(rate_known(series(0.3, flat, 0.02), rule()).stop);
  const StopDecision d = rate_known(series(0.5, flat, 0.02), rule());
  EXPECT_TRUE(d.stop);
  EXPECT_EQ(d.reason, "flat");
}

TEST(StopRule, ADipThatTurnsIntoGrowthIsNeitherFlatNorADecay) {
  // As measured on the paper's bed at chi_e = 0.4 (0.25 R gap): log10 q̄
  // falls at -0.4 decades/s for 0.2 s, is flat to 0.3 s, then climbs at
  // +0.25 decades/s (0.05 decades over the last 0.2 s, ten times the noise
  // of 0.003 decades); the rule stopped such runs as "flat" before.
  auto late = [](double ta) {
    return ta < 0.2 ? -14.0 - 0.4 * ta : (ta < 0.3 ? -14.08 : -14.08 + 0.25 * (ta - 0.3));
  };
  for (double t : {0.5, 0.6, 0.8})
    EXPECT_FALSE(rate_known(series(t, late, 0.003), rule()).stop) << t;
  // The same dip followed by a flat q̄ does stop (as flat).
  auto dip_flat = [](double ta) { return ta < 0.2 ? -14.0 - 0.4 * ta : -14.08; };
  const StopDecision d = rate_known(series(0.6, dip_flat, 0.003), rule());
  EXPECT_TRUE(d.stop);
  EXPECT_EQ(d.reason, "flat");
}

TEST(StopRule, SettlingSamplesAreNotJudged) {
  std::vector<dem::Sample> s = series(0.6, grow_then_flat);
  for (auto& r : s) r.phase = 0;
  EXPECT_FALSE(rate_known(s, rule()).stop);
}

}  // namespace
}  // namespace selfcharge::analysis
