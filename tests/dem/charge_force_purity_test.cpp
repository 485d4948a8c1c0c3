// Force evaluation is pure (docs/design.md §6): re-evaluating forces does not
// advance tangential springs or drop first touches, so reinitialise(),
// add_force_term() and restore() mid-run continue bit-identically.
#include <gtest/gtest.h>

#include "dem_test_util.hpp"
#include "selfcharge/dem/simulation.hpp"

using namespace selfcharge;
using namespace selfcharge::dem;
using namespace selfcharge::dem::testing;

namespace {

// A small kicked bed: sliding and sticking contacts, wall contacts, kicks.
DemConfig small_kicked_bed() {
  DemConfig c;
  c.bed.grains = 60;
  c.box.reading = BoxReading::kExplicit;
  c.box.lx_m = c.box.ly_m = 0.006;
  c.run.seed = 3;
  return c;
}

bool same_contacts(const std::vector<PairContact>& a, const std::vector<PairContact>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const ContactHistory &x = a[k].history, &y = b[k].history;
    if (a[k].i != b[k].i || a[k].j != b[k].j || !(x.xi_m == y.xi_m) ||
        x.delta_max_m != y.delta_max_m || x.touching != y.touching || x.loaded != y.loaded)
      return false;
  }
  return true;
}

std::size_t differing_grains(const GrainState& a, const GrainState& b) {
  std::size_t diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    diff += !(a.position_m[i] == b.position_m[i]) || !(a.velocity_m_s[i] == b.velocity_m_s[i]) ||
            !(a.angular_velocity_rad_s[i] == b.angular_velocity_rad_s[i]) ||
            !(a.orientation[i] == b.orientation[i]) || !(a.force_N[i] == b.force_N[i]) ||
            !(a.torque_Nm[i] == b.torque_Nm[i]);
  return diff;
}

void run_steps(Simulation& sim, int k) {
  for (int s = 0; s < k; ++s) sim.step_forward();
}

struct NoForce : ForceTerm {
  void add_forces(const GrainState&, double, std::span<Vec3>, std::span<Vec3>) override {}
  double energy(const GrainState&) const override { return 0.0; }
};

struct CountingHook : ContactHook {
  int* events;
  explicit CountingHook(int* e) : events(e) {}
  void on_first_touch(std::span<const ContactEvent> ev, GrainState&, std::uint64_t) override {
    *events += static_cast<int>(ev.size());
  }
};

}  // namespace

TEST(DemPurity, EvaluatingForcesTwiceGivesIdenticalForcesAndHistory) {
  Simulation sim(small_kicked_bed());  // settling: lasting, sticking contacts
  run_steps(sim, 30000);
  const auto h0 = sim.contacts();
  const GrainState s0 = sim.state();
  ASSERT_GT(h0.size(), 20u) << "the scene should have many contacts";
  sim.reinitialise();
  sim.reinitialise();
  EXPECT_TRUE(same_contacts(h0, sim.contacts())) << "re-evaluation changed contact history";
  EXPECT_EQ(differing_grains(s0, sim.state()), 0u) << "re-evaluation changed forces";
}

TEST(DemPurity, AddingAForceTermMidRunContinuesBitIdentically) {
  Simulation whole(small_kicked_bed()), split(small_kicked_bed());
  whole.set_kicks_enabled(true);
  split.set_kicks_enabled(true);
  run_steps(whole, 36000);
  run_steps(split, 18000);
  split.add_force_term(std::make_unique<NoForce>());  // re-evaluates forces
  run_steps(split, 18000);
  ASSERT_GT(whole.contacts().size(), 5u);
  EXPECT_EQ(differing_grains(whole.state(), split.state()), 0u);
  EXPECT_TRUE(same_contacts(whole.contacts(), split.contacts()));
  EXPECT_EQ(whole.total_contacts(), split.total_contacts());
}

TEST(DemPurity, RestoringMidRunContinuesBitIdentically) {
  Simulation whole(small_kicked_bed()), first(small_kicked_bed());
  whole.set_kicks_enabled(true);
  first.set_kicks_enabled(true);
  run_steps(whole, 36000);
  run_steps(first, 21000);
  Simulation resumed(small_kicked_bed());
  resumed.set_kicks_enabled(true);
  resumed.mutable_state() = first.state();
  resumed.restore(first.time_s(), first.step(), first.total_contacts(),
                  first.total_wall_contacts(), first.contacts());
  resumed.reinitialise();  // pure: must not disturb the continuation either
  run_steps(resumed, 15000);
  EXPECT_EQ(differing_grains(whole.state(), resumed.state()), 0u);
  EXPECT_TRUE(same_contacts(whole.contacts(), resumed.contacts()));
  EXPECT_EQ(whole.total_contacts(), resumed.total_contacts());
}

TEST(DemPurity, FirstTouchIsRaisedOnceEvenWhenForcesAreReEvaluated) {
  const double r = 0.00075;
  Simulation sim(Scene({Grain({0.004, 0.006, 0.006}, {0.1, 0, 0}, r),
                        Grain({0.004 + 2 * r + 2e-5, 0.006, 0.006}, {-0.1, 0, 0}, r)}));
  int events = 0;
  sim.set_contact_hook(std::make_unique<CountingHook>(&events));
  while (sim.contacts().empty()) {
    sim.step_forward();
    sim.reinitialise();  // after every step: must neither drop nor repeat the touch
  }
  EXPECT_EQ(events, 1);
  for (int k = 0; k < 50; ++k) {
    sim.step_forward();
    sim.reinitialise();
  }
  EXPECT_EQ(events, 1);
  EXPECT_EQ(sim.total_contacts(), 1);
}

TEST(DemPurity, TouchCreatedByAnExternalStateChangeIsRaisedAtTheNextStep) {
  const double r = 0.00075;
  Simulation sim(Scene({Grain({0.004, 0.006, 0.006}, {0, 0, 0}, r),
                        Grain({0.004 + 2 * r + 1e-3, 0.006, 0.006}, {0, 0, 0}, r)}));
  int events = 0;
  sim.set_contact_hook(std::make_unique<CountingHook>(&events));
  sim.step_forward();
  sim.mutable_state().position_m[1].x = 0.004 + 2 * r - 1e-6;  // now overlapping
  sim.reinitialise();
  EXPECT_EQ(events, 0);
  EXPECT_LT(sim.state().force_N[0].x, 0.0) << "the overlap repels at once";
  sim.step_forward();
  EXPECT_EQ(events, 1);
  EXPECT_EQ(sim.total_contacts(), 1);
}
