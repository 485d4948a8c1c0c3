// The charge model against independent values: Eq. 2 at a first touch (10 and
// −2 pC become 7 and 1 pC at η = 0.5), the induced share and its balance on
// the opposing domain, η = 0 changes nothing, conservation of total charge,
// χe = 0 only averages, the first-touch rule, energy conservation without
// contacts, bit-identical resume through the exported state, the option
// checks, and the qualitative growth/decay of a small bed.
#include <gtest/gtest.h>

#include <cmath>

#include "dem_test_util.hpp"
#include "selfcharge/core/constants.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/dem/charge.hpp"

using namespace selfcharge;
using namespace selfcharge::dem;
using namespace selfcharge::dem::testing;

namespace {

constexpr double pC = 1e-12;

// Two grains approaching along x with identity orientations: grain 0's +x
// domain (k = 0) meets grain 1's −x domain (l = 1).
DemConfig head_on(double eta, double chi_e) {
  const double r = 0.00075;
  DemConfig c = Scene({Grain({0.004, 0.006, 0.006}, {0.05, 0, 0}, r),
                       Grain({0.004 + 2 * r + 4e-5, 0.006, 0.006}, {-0.05, 0, 0}, r)});
  c.charging.eta = eta;
  c.charging.chi_e = chi_e;
  c.grains[0].charges_pC = {10, 0, 0, 0, 0, 0};
  c.grains[1].charges_pC = {0, -2, 0, 0, 0, 0};
  return c;
}

void step_until_touch(Simulation& sim, const Charging& ch) {
  for (int k = 0; k < 100000 && ch.neutralisation->first_touches() == 0; ++k) sim.step_forward();
}

DemConfig small_bed(double chi_e, double eta, std::uint64_t seed = 21) {
  DemConfig c;
  c.bed.grains = 20;  // few grains: the direct 3×3 sum costs 9 · 42 N² kernels per step
  c.box.reading = BoxReading::kExplicit;
  c.box.lx_m = c.box.ly_m = 0.0048;
  c.run.seed = seed;
  c.charging.chi_e = chi_e;
  c.charging.eta = eta;
  return c;
}

// Falls, settles briefly, gets the paper's initial charges and is kicked.
Simulation& kicked(Simulation& sim, int settle_steps = 8000) {
  for (int k = 0; k < settle_steps; ++k) sim.step_forward();
  assign_initial_charges(sim);
  sim.set_kicks_enabled(true);
  return sim;
}

double sum_sq(const GrainState& s) {
  double a = 0;
  for (const auto& q : s.charges_C)
    for (double v : q) a += v * v;
  return a;
}

double sum_abs(const GrainState& s) {
  double a = 0;
  for (const auto& q : s.charges_C)
    for (double v : q) a += std::abs(v);
  return a;
}

}  // namespace

TEST(ChargeModel, FirstTouchAtEtaHalfTurnsTenAndMinusTwoPicoCoulombIntoSevenAndOne) {
  Simulation sim(head_on(0.5, 0.0));
  Charging ch = install_charging(sim);
  step_until_touch(sim, ch);
  ASSERT_EQ(ch.neutralisation->first_touches(), 1);
  // Δ = (η/2)(q_l − q_k) = 0.25 · (−12) = −3 pC.
  EXPECT_NEAR(sim.state().charges_C[0][0], 7 * pC, 1e-9 * pC);
  EXPECT_NEAR(sim.state().charges_C[1][1], 1 * pC, 1e-9 * pC);
  for (int k = 1; k < 6; ++k) EXPECT_EQ(sim.state().charges_C[0][k], 0.0);
  // The contact goes on for ~100 steps: no second transfer.
  for (int k = 0; k < 400; ++k) sim.step_forward();
  EXPECT_EQ(ch.neutralisation->first_touches(), 1);
  EXPECT_NEAR(sim.state().charges_C[0][0], 7 * pC, 1e-9 * pC);
}

TEST(ChargeModel, InducedShareIsBalancedOnTheOpposingDomain) {
  // Eq. 2 with Q = q + δ: q_k 10, q_l −2, δ_k 1, δ_l −0.5 pC at η = 0.5:
  // Δ = 0.25 (−2.5 − 11) = −3.375; share 0.25 (−0.5 − 1) = −0.375.
  GrainState s;
  s.resize(2);
  s.charges_C[0] = {10 * pC, 0, 0, 0, 0, 0};
  s.charges_C[1] = {0, -2 * pC, 0, 0, 0, 0};
  const double d = neutralise(s, DomainTouch{0, 1, 0, 1, 1 * pC, -0.5 * pC}, 0.5);
  EXPECT_NEAR(d, -3.375 * pC, 1e-12 * pC);
  EXPECT_NEAR(s.charges_C[0][0], 6.625 * pC, 1e-12 * pC);
  EXPECT_NEAR(s.charges_C[0][1], 0.375 * pC, 1e-12 * pC);   // opposing domain of k
  EXPECT_NEAR(s.charges_C[1][1], 1.375 * pC, 1e-12 * pC);
  EXPECT_NEAR(s.charges_C[1][0], -0.375 * pC, 1e-12 * pC);  // opposing domain of l
  // Net charges change by (η/2)(q_l − q_k) = −3 and +3 pC only.
  EXPECT_NEAR(s.charges_C[0][0] + s.charges_C[0][1], 7 * pC, 1e-12 * pC);
  EXPECT_NEAR(s.charges_C[1][0] + s.charges_C[1][1], -(2 - 3) * pC, 1e-12 * pC);
}

TEST(ChargeModel, WithPolarisationTheHookUsesTheInducedChargesOfTheLastEvaluation) {
  Simulation sim(head_on(1.0, 1.0));
  Charging ch = install_charging(sim);
  GrainState before = sim.state();
  std::vector<Vec3> p_before = ch.electrostatics->induced_dipoles_Cm();
  for (int k = 0; k < 100000 && ch.neutralisation->first_touches() == 0; ++k) {
    before = sim.state();
    p_before = ch.electrostatics->induced_dipoles_Cm();
    sim.step_forward();
  }
  ASSERT_EQ(ch.neutralisation->first_touches(), 1);
  const GrainState& s = sim.state();
  const double rd = 2.0 / 3.0 * 0.00075;
  const int k = nearest_domain(s.orientation[0], Vec3{1, 0, 0});
  const int l = nearest_domain(s.orientation[1], Vec3{-1, 0, 0});
  const double dk = dot(p_before[0], rotate(s.orientation[0], domain_axis_body(k))) / (2 * rd);
  const double dl = dot(p_before[1], rotate(s.orientation[1], domain_axis_body(l))) / (2 * rd);
  ASSERT_GT(std::abs(dk), 1e-3 * pC) << "the test needs a visible induced charge";
  GrainState expect = before;
  neutralise(expect, DomainTouch{0, 1, k, l, dk, dl}, 1.0);
  for (int m = 0; m < 6; ++m) {
    EXPECT_DOUBLE_EQ(s.charges_C[0][m], expect.charges_C[0][m]) << "domain " << m;
    EXPECT_DOUBLE_EQ(s.charges_C[1][m], expect.charges_C[1][m]) << "domain " << m;
  }
  // The induced share is frozen in: grain 0's opposite domain is no longer 0.
  EXPECT_NE(s.charges_C[0][opposite_domain(k)], 0.0);
}

TEST(ChargeModel, EtaZeroChangesNoChargeInAKickedBed) {
  Simulation sim(small_bed(1.0, 0.0));
  Charging ch = install_charging(sim);
  kicked(sim);
  const GrainState s0 = sim.state();
  for (int k = 0; k < 2000; ++k) sim.step_forward();
  EXPECT_GT(ch.neutralisation->first_touches(), 5);
  for (std::size_t i = 0; i < s0.size(); ++i)
    for (int m = 0; m < 6; ++m) ASSERT_EQ(sim.state().charges_C[i][m], s0.charges_C[i][m]);
}

TEST(ChargeModel, KickedBedConservesTotalChargeToRoundOff) {
  Simulation sim(small_bed(1.0, 1.0));
  Charging ch = install_charging(sim);
  kicked(sim);
  const double q0 = total_charge_C(sim.state());
  for (int k = 0; k < 2000; ++k) sim.step_forward();
  EXPECT_GT(ch.neutralisation->first_touches(), 5);
  // Each transfer adds and subtracts the same doubles: round-off of the sum only.
  EXPECT_NEAR(total_charge_C(sim.state()), q0, 1e-13 * sum_abs(sim.state()));
}

TEST(ChargeModel, WithoutPolarisationNeutralisationOnlyAverages) {
  // χe = 0: each transfer is a convex combination of two domain charges, so
  // Σ q² cannot grow and no domain exceeds the initial largest |q|.
  Simulation sim(small_bed(0.0, 1.0));
  Charging ch = install_charging(sim);
  kicked(sim);
  double s2 = sum_sq(sim.state());
  double qmax0 = 0;
  for (const auto& q : sim.state().charges_C)
    for (double v : q) qmax0 = std::max(qmax0, std::abs(v));
  for (int k = 0; k < 2000; ++k) {
    sim.step_forward();
    const double now = sum_sq(sim.state());
    ASSERT_LE(now, s2 * (1 + 1e-12));
    s2 = now;
  }
  EXPECT_GT(ch.neutralisation->first_touches(), 5);
  for (const auto& q : sim.state().charges_C)
    for (double v : q) EXPECT_LE(std::abs(v), qmax0);
}

TEST(ChargeModel, ContactClosingAgainBeforeSeparatingIsARetouchNotANewCollision) {
  // Two grains touch, bounce apart by a few µm and are brought back: the
  // gap never exceeded the rule's 0.05 R, so the second touch is a re-touch.
  // After a real separation (0.2 R) the next touch neutralises again.
  const double r = 0.00075, x0 = 0.004;
  DemConfig c = Scene({Grain({x0, 0.004, 0.004}, {0, 0, 0}, r), Grain({x0 + 2 * r + 1e-6, 0.004, 0.004}, {-0.02, 0, 0}, r)});
  c.charging.separation_gap_rel = 0.05;
  Simulation sim(c);
  Charging ch = install_charging(sim);
  auto approach = [&](double gap) { approach_pair(sim, x0, r, gap, 0.02, 3000); };
  approach(1e-6);
  EXPECT_EQ(ch.neutralisation->first_touches(), 1);
  approach(5e-6);  // back before the gap reached 0.05 R = 37.5 µm
  EXPECT_EQ(ch.neutralisation->first_touches(), 1);
  EXPECT_EQ(ch.neutralisation->retouches(), 1);
  approach(0.2 * r);  // a real separation
  EXPECT_EQ(ch.neutralisation->first_touches(), 2);
}

TEST(ChargeModel, WithoutContactsKineticPlusElectrostaticEnergyIsConserved) {
  // Three charged polarisable grains, no gravity, no wall, too far apart to
  // touch and too slow to reach the half-box separation where the 3×3 sum's
  // nearest image flips: velocity Verlet on U from the direct sum.
  const double r = 0.00075;
  DemConfig c = Scene({Grain({0.005, 0.005, 0.005}, {0, 0, 0}, r), Grain({0.0085, 0.0052, 0.005}, {}, r),
                       Grain({0.0065, 0.0082, 0.0058}, {}, r)});
  c.charging.chi_e = 1.0;
  c.charging.eta = 0.0;
  for (std::size_t i = 0; i < 3; ++i)
    for (int k = 0; k < 6; ++k)
      c.grains[i].charges_pC[static_cast<std::size_t>(k)] =
          10.0 * (2 * uniform_random(9, 0, i, static_cast<std::uint64_t>(k)) - 1) + 2.0;
  Simulation sim(c);
  install_charging(sim);
  auto total = [&] { return sim.kinetic_energy() + sim.rotational_energy() + sim.extra_energy(); };
  const double e0 = total();
  double ke_max = 0, drift = 0;
  const GrainState s0 = sim.state();
  for (int k = 0; k < 10000; ++k) {
    sim.step_forward();
    ke_max = std::max(ke_max, sim.kinetic_energy() + sim.rotational_energy());
    drift = std::max(drift, std::abs(total() - e0));
  }
  ASSERT_EQ(sim.total_contacts(), 0);
  ASSERT_GT(ke_max, 0.0);
  for (std::size_t i = 0; i < 3; ++i)
    ASSERT_LT(norm(sim.state().position_m[i] - s0.position_m[i]), 0.001) << "left the regime of the test";
  RecordProperty("energy_drift_rel", std::to_string(drift / ke_max));
  std::printf("energy: max |E - E0| / max KE = %.2e over 10000 steps\n", drift / ke_max);
  // Measured 1.0e-9 (velocity Verlet, dt = 2.8 µs); bound with a factor 100.
  EXPECT_LT(drift, 1e-7 * ke_max);
}

namespace {
// One run of c kicked for `total` steps, and the same run exported after
// `cut` steps and resumed into a fresh Simulation for the rest: the
// checkpoint, the counters of the three terms (whole, first part, resumed
// part) and the number of grains whose position or charges differ at the end.
struct Counters {
  std::int64_t first_touches = 0, refreshes = 0, image_flips = 0;
};
struct Resumed {
  ChargingCheckpoint cp;
  Counters whole, first, resumed;
  std::size_t differ = 0;
};
Counters counters_of(const Charging& ch) {
  return {static_cast<std::int64_t>(ch.neutralisation->first_touches()), ch.electrostatics->refreshes(),
          ch.electrostatics->timings().image_flips};
}
Resumed whole_and_resumed(const DemConfig& c, int total, int cut) {
  Simulation whole(c), first(c);
  Resumed r;
  const Charging cw = install_charging(whole), cf = install_charging(first);
  kicked(whole, 6000);
  kicked(first, 6000);
  for (int k = 0; k < total; ++k) whole.step_forward();
  for (int k = 0; k < cut; ++k) first.step_forward();
  r.cp = export_charging(cf);
  Simulation resumed(c);
  const Charging cr = install_charging(resumed);
  resumed.mutable_state() = first.state();
  resumed.set_kicks_enabled(true);
  import_charging(cr, r.cp);
  resumed.restore(first.time_s(), first.step(), first.total_contacts(), first.total_wall_contacts(),
                  first.contacts());
  for (int k = cut; k < total; ++k) resumed.step_forward();
  for (std::size_t i = 0; i < whole.state().size(); ++i)
    r.differ += !(whole.state().position_m[i] == resumed.state().position_m[i]) ||
                whole.state().charges_C[i] != resumed.state().charges_C[i];
  r.whole = counters_of(cw);
  r.first = counters_of(cf);
  r.resumed = counters_of(cr);
  return r;
}
}  // namespace

TEST(ChargeModel, ResumeFromExportedStateContinuesBitIdentically) {
  DemConfig c = small_bed(1.0, 1.0);
  c.electrostatics.method = ElectrostaticsMethod::kNearFar;  // a far cache to carry over
  c.electrostatics.error_check_interval_s = 2e-4;
  const Resumed r = whole_and_resumed(c, 3000, 1300);
  EXPECT_EQ(r.differ, 0u);
  EXPECT_EQ(r.whole.first_touches, r.resumed.first_touches);
  EXPECT_EQ(r.whole.refreshes, r.resumed.refreshes);
  EXPECT_GT(r.whole.first_touches, 5);
}

TEST(ChargeModel, ResumeWithNearestImageFlipsFollowedContinuesBitIdentically) {
  // A box wide enough (10 D̄) for far_image_flips to list pairs: the flip
  // list, the images carried and the largest displacement travel in the
  // exported state.
  DemConfig c = small_bed(1.0, 1.0);
  c.bed.grains = 100;
  c.box.lx_m = c.box.ly_m = 0.015;
  c.electrostatics.method = ElectrostaticsMethod::kNearFar;
  c.electrostatics.far_image_flips = true;
  c.electrostatics.far_max_displacement_rel = 0.5;
  c.electrostatics.error_check_interval_s = 2e-4;
  const Resumed r = whole_and_resumed(c, 8000, 5000);
  EXPECT_FALSE(r.cp.electrostatics.flip_pair.empty());
  EXPECT_EQ(r.differ, 0u);
  EXPECT_EQ(r.whole.refreshes, r.resumed.refreshes);
  EXPECT_GT(r.whole.image_flips, 0) << "no flip happened: the test would not test them";
  EXPECT_EQ(r.whole.image_flips, r.first.image_flips + r.resumed.image_flips);
}

TEST(ChargeModel, PolarisabilityAndEfficiencyOutsideTheUnitIntervalAreRefusedByName) {
  try {
    parse_dem_config("[charging]\nchi_e = 1.5\n", "t.toml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("charging.chi_e"), std::string::npos) << e.what();
  }
  try {
    parse_dem_config("[charging]\neta = -0.1\n", "t.toml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("charging.eta"), std::string::npos) << e.what();
  }
  const DemConfig c = parse_dem_config(
      "[charging]\ndomain_radius = \"scaled_per_grain\"\nfirst_touch = \"time_apart\"\n"
      "[electrostatics]\nmethod = \"direct\"\ntolerance = 0.005\n",
      "t.toml");
  EXPECT_EQ(c.charging.domain_radius, DomainRadius::kScaledPerGrain);
  EXPECT_EQ(c.charging.first_touch, FirstTouchRule::kTimeApart);
  EXPECT_EQ(c.electrostatics.method, ElectrostaticsMethod::kDirect);
  EXPECT_DOUBLE_EQ(c.electrostatics.tolerance, 0.005);
}

TEST(ChargeModel, GeneratedBedHasNoGrainSmallerThanTheTruncationBound) {
  DemConfig c;
  c.bed.grains = 3000;  // P(R < 0.75 R̄) = 0.6%: ~19 grains would be redrawn
  c.box.reading = BoxReading::kExplicit;
  c.box.lx_m = c.box.ly_m = 0.03;
  Simulation sim(c);
  double rmin = 1;
  for (double r : sim.state().radius_m) rmin = std::min(rmin, r);
  EXPECT_GE(rmin, 0.75 * c.bed.radius_mean_m);
  EXPECT_NO_THROW(domain_radii_m(sim.state(), c.charging, sim.radius_mean_m()));
}

TEST(ChargeModel, ExplicitGrainInsideItsOwnDomainRadiusIsRefusedNamingTheOption) {
  DemConfig c = Scene({Grain({0.004, 0.004, 0.004}, {}, 0.0004), Grain({0.008, 0.008, 0.004}, {}, 0.0011)});
  Simulation sim(c);
  try {
    install_charging(sim);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("charging.domain_radius"), std::string::npos) << e.what();
  }
}
