// The energy accounting of a run's samples (dem.h5 /timeseries/*_energy_J):
// with no contacts and no gravity their total is constant (velocity Verlet
// on the direct sum's energy); at a first touch it changes by what the
// neutralisation's charge change predicts, the direct sum's energy at the
// touch's positions with the new charges minus with the old ones.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "dem_test_util.hpp"
#include "selfcharge/core/random.hpp"
#include "selfcharge/dem/charge.hpp"
#include "selfcharge/dem/electrostatics.hpp"
#include "selfcharge/dem/run.hpp"

using namespace selfcharge;
using namespace selfcharge::dem;
using namespace selfcharge::dem::testing;

namespace {

double sample_total(const Sample& r) {
  return r.kinetic_J + r.rotational_J + r.gravitational_J + r.elastic_J + r.electrostatic_J;
}

TEST(EnergySeries, WithoutContactsAndGravityTheTotalIsConstant) {
  // Three charged polarisable grains, too far apart to touch.
  const double r = 0.00075;
  DemConfig c = Scene({Grain({0.005, 0.005, 0.005}, {0, 0, 0}, r), Grain({0.0085, 0.0052, 0.005}, {}, r),
                       Grain({0.0065, 0.0082, 0.0058}, {}, r)});
  c.charging.chi_e = 1.0;
  c.charging.eta = 0.0;
  c.electrostatics.method = ElectrostaticsMethod::kDirect;
  for (std::size_t i = 0; i < 3; ++i)
    for (int k = 0; k < 6; ++k)
      c.grains[i].charges_pC[static_cast<std::size_t>(k)] =
          10.0 * (2 * uniform_random(9, 0, i, static_cast<std::uint64_t>(k)) - 1) + 2.0;
  c.run.t_end_s = 1.0;
  DemRun run(c);
  ASSERT_TRUE(run.charging_on());
  run.advance(1, nullptr, nullptr);
  const Sample s0 = run.current_sample();
  double ke_max = 0, drift = 0, es_range = 0;
  for (int k = 0; k < 10000; ++k) {
    run.advance(1, nullptr, nullptr);
    const Sample s = run.current_sample();
    EXPECT_EQ(s.total_J, sample_total(s));
    EXPECT_EQ(s.elastic_J, 0.0);
    EXPECT_EQ(s.gravitational_J, 0.0);
    ke_max = std::max(ke_max, s.kinetic_J + s.rotational_J);
    es_range = std::max(es_range, std::abs(s.electrostatic_J - s0.electrostatic_J));
    drift = std::max(drift, std::abs(s.total_J - s0.total_J));
  }
  ASSERT_EQ(run.sim().total_contacts(), 0);
  ASSERT_GT(ke_max, 0.0);
  // Not vacuous: the electrostatic energy turned into kinetic energy.
  EXPECT_GT(es_range, 0.5 * ke_max);
  std::printf("energy series: max |E - E0| / max KE = %.2e over 10000 steps\n", drift / ke_max);
  // Measured 1.0e-9 (the same scene as ChargeModel's conservation test); bound with a factor 100.
  EXPECT_LT(drift, 1e-7 * ke_max);
}

// The relative difference between the total energy's change over a first
// touch (the sample before it to the sample after the next step) and the
// change the neutralisation predicts, at time step dt_s.
double touch_energy_mismatch(double dt_s) {
  // Head on, grain 0's +x domain at 10 pC meets grain 1's −x domain at −2 pC,
  // η = 1, χe = 1: the touch moves charge between the two facing domains.
  const double r = 0.00075;
  DemConfig c = Scene({Grain({0.004, 0.006, 0.006}, {0.05, 0, 0}, r),
                       Grain({0.004 + 2 * r + 4e-5, 0.006, 0.006}, {-0.05, 0, 0}, r)});
  c.charging.eta = 1.0;
  c.charging.chi_e = 1.0;
  c.electrostatics.method = ElectrostaticsMethod::kDirect;
  c.grains[0].charges_pC = {10, 0, 0, 0, 0, 0};
  c.grains[1].charges_pC = {0, -2, 0, 0, 0, 0};
  c.run.t_end_s = 1.0;
  c.run.dt_s = dt_s;
  DemRun run(c);
  run.advance(1, nullptr, nullptr);
  Sample before = run.current_sample();
  GrainState q_before = run.sim().state();
  for (int k = 0; k < 100000 && run.charging().neutralisation->first_touches() == 0; ++k) {
    before = run.current_sample();
    q_before = run.sim().state();
    run.advance(1, nullptr, nullptr);
  }
  EXPECT_EQ(run.charging().neutralisation->first_touches(), 1);
  const GrainState at_touch = run.sim().state();
  run.advance(1, nullptr, nullptr);  // the step after: forces of the new charges
  const Sample after = run.current_sample();
  // The prediction, at the touch's positions: new charges against old ones.
  const ElectrostaticsModel& m = run.charging().electrostatics->model();
  GrainState old_charges = at_touch;
  old_charges.charges_C = q_before.charges_C;
  const double du = evaluate_direct(at_touch, m).energy_J - evaluate_direct(old_charges, m).energy_J;
  const double de = after.total_J - before.total_J;
  EXPECT_GT(std::abs(du), 0.0);
  std::printf("first touch at dt %.2g s: total energy change %.6e J, predicted %.6e J (relative difference %.2e)\n",
              dt_s, de, du, std::abs(de - du) / std::abs(du));
  return std::abs(de - du) / std::abs(du);
}

TEST(EnergySeries, AFirstTouchChangesTheTotalByTheNeutralisationsEnergyChange) {
  // The charges jump within a velocity Verlet step whose half kick used the
  // old forces; the mismatch is that step's, and it vanishes with dt.
  // Measured: 1.9e-3 at 2.8 µs, 6.9e-4 at 1.4 µs, 1.2e-4 at 0.7 µs.
  const double coarse = touch_energy_mismatch(2.8e-6), fine = touch_energy_mismatch(1.4e-6);
  EXPECT_LT(coarse, 5e-3);
  EXPECT_LT(fine, 0.6 * coarse);
}

}  // namespace
