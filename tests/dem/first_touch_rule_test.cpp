// The first-touch readings on one scripted pair: two grains touch, part and
// meet again. A gap of 0.3 R re-arms the pair under the "gap" rule (0.05 R)
// but not under "encounter" (1.5 D̄), which re-arms it only once the pair has
// been more than 1.5 mean diameters apart.
#include <gtest/gtest.h>

#include "dem_test_util.hpp"
#include "selfcharge/dem/charge.hpp"

using namespace selfcharge;
using namespace selfcharge::dem;
using namespace selfcharge::dem::testing;

namespace {

struct Counts {
  std::int64_t first = 0, re = 0;
};

// Touch, then meet again from surface gaps `gaps` (m), each approach at 0.5 m/s.
Counts touches(FirstTouchRule rule, std::initializer_list<double> gaps) {
  const double r = 0.00075, x0 = 0.002;
  DemConfig c = Scene({Grain({x0, 0.004, 0.004}, {0, 0, 0}, r), Grain({x0 + 2 * r + 1e-6, 0.004, 0.004}, {-0.5, 0, 0}, r)});
  c.charging.first_touch = rule;
  c.charging.separation_gap_rel = 0.05;
  c.charging.encounter_gap_D = 1.5;
  c.charging.eta = 1.0;
  c.charging.chi_e = 0.0;
  c.grains[0].charges_pC = {1, 0, 0, 0, 0, 0};
  Simulation sim(c);
  Charging ch = install_charging(sim);
  auto approach = [&](double gap) { approach_pair(sim, x0, r, gap, 0.5, 20000); };
  approach(1e-6);
  for (double g : gaps) approach(g);
  return {ch.neutralisation->first_touches(), ch.neutralisation->retouches()};
}

TEST(FirstTouchRule, AGapOfAThirdRadiusRearmsUnderGapButNotUnderEncounter) {
  const double r = 0.00075, d = 2 * r;
  const Counts gap = touches(FirstTouchRule::kGap, {0.3 * r});
  EXPECT_EQ(gap.first, 2);
  EXPECT_EQ(gap.re, 0);
  const Counts enc = touches(FirstTouchRule::kEncounter, {0.3 * r});
  EXPECT_EQ(enc.first, 1);
  EXPECT_EQ(enc.re, 1);
  // Beyond 1.5 D̄ apart the encounter is over: the next touch neutralises.
  const Counts apart = touches(FirstTouchRule::kEncounter, {0.3 * r, 1.6 * d});
  EXPECT_EQ(apart.first, 2);
  EXPECT_EQ(apart.re, 1);
  // Just inside 1.5 D̄ it is the same encounter.
  const Counts inside = touches(FirstTouchRule::kEncounter, {1.4 * d});
  EXPECT_EQ(inside.first, 1);
  EXPECT_EQ(inside.re, 1);
}

TEST(FirstTouchRule, EncounterGapMustBePositive) {
  ChargingOptions o;
  o.encounter_gap_D = 0;
  std::string err;
  EXPECT_FALSE(o.IsValid(&err));
  EXPECT_NE(err.find("charging.encounter_gap_D"), std::string::npos) << err;
}

}  // namespace
