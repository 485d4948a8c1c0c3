// Contact-law tests against analytic results: Walton–Braun restitution
// sqrt(k_l/k_u) and duration π/(2ω_l) + π/(2ω_u); Coulomb sliding to rolling at
// 5/7 of the initial speed (angular momentum about the contact point);
// energy conservation of an elastic, frictionless gas; periodic crossing.
#include <gtest/gtest.h>

#include <cmath>

#include "dem_test_util.hpp"
#include "selfcharge/core/constants.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/dem/simulation.hpp"

using namespace selfcharge;
using namespace selfcharge::dem;
using namespace selfcharge::dem::testing;

namespace {

double Mass(double r) { return 2400.0 * 4.0 / 3.0 * constants::pi * r * r * r; }

// Analytic Walton–Braun contact duration for reduced mass m (force > 0).
double wb_duration(double m, double kl = 70.0, double ku = 80.0) {
  return 0.5 * constants::pi * (std::sqrt(m / kl) + std::sqrt(m / ku));
}

struct CountingHook : ContactHook {
  int* events;
  explicit CountingHook(int* e) : events(e) {}
  void on_first_touch(std::span<const ContactEvent> ev, GrainState&, std::uint64_t) override {
    *events += static_cast<int>(ev.size());
  }
};

struct Collision {
  double e = 0;          // restitution measured from normal relative velocities
  int loaded_steps = 0;  // steps with Walton–Braun force > 0
  double dt = 0;
  int events = 0;
  std::int64_t first_touches = 0;
};

Collision run_head_on(double r1, double r2, double v, double x_mid, double drift, double box) {
  const double gap = 1e-4;
  DemConfig c = Scene({Grain({x_mid - r1 - gap / 2, box / 2, box / 2}, {v + drift, 0, 0}, r1),
                       Grain({x_mid + r2 + gap / 2, box / 2, box / 2}, {-v + drift, 0, 0}, r2)},
                      box);
  Simulation sim(c);
  Collision out;
  sim.set_contact_hook(std::make_unique<CountingHook>(&out.events));
  out.dt = sim.dt_s();
  const double before = -2 * v;  // v2 - v1 along x
  bool touched = false;
  for (int k = 0; k < 200000; ++k) {
    sim.step_forward();
    const auto contacts = sim.contacts();
    if (!contacts.empty()) {
      touched = true;
      if (contacts[0].history.loaded) ++out.loaded_steps;
    } else if (touched) {
      break;
    }
  }
  const auto& s = sim.state();
  out.e = -(s.velocity_m_s[1].x - s.velocity_m_s[0].x) / before;
  out.first_touches = sim.total_contacts();
  return out;
}

}  // namespace

TEST(DemContact, HeadOnCollisionHasWaltonBraunRestitutionAndLastsAtLeast100Steps) {
  const double r = 0.00075;
  const Collision c = run_head_on(r, r, 0.1, 0.006, 0.0, 0.012);
  const double e_exact = std::sqrt(70.0 / 80.0);
  EXPECT_NEAR(c.e, e_exact, 1e-3);
  EXPECT_NEAR(c.e, e_exact, 1e-4) << "second-order integrator should do better than 1e-3";
  const double m_eff = Mass(r) / 2;
  EXPECT_GE(c.loaded_steps, 100);
  EXPECT_NEAR(c.loaded_steps * c.dt, wb_duration(m_eff), 2 * c.dt);
  EXPECT_EQ(c.events, 1);
  EXPECT_EQ(c.first_touches, 1);
  std::printf("head-on: e = %.7f (exact %.7f, error %.2e), %d steps in contact\n", c.e, e_exact,
              std::abs(c.e - e_exact), c.loaded_steps);
}

TEST(DemContact, UnequalGrainsCollideWithTheSameRestitutionAndTheirReducedMassDuration) {
  // Polydisperse pair: e does not depend on masses; duration follows m* = m1 m2/(m1+m2).
  const double r1 = 0.0006, r2 = 0.0009;
  const Collision c = run_head_on(r1, r2, 0.15, 0.006, 0.0, 0.012);
  EXPECT_NEAR(c.e, std::sqrt(70.0 / 80.0), 1e-3);
  const double m1 = Mass(r1), m2 = Mass(r2);
  EXPECT_NEAR(c.loaded_steps * c.dt, wb_duration(m1 * m2 / (m1 + m2)), 2 * c.dt);
  EXPECT_GE(c.loaded_steps, 100);
}

TEST(DemContact, WallCollisionHasWaltonBraunRestitutionAndLastsAtLeast100Steps) {
  const double r = 0.00075;
  DemConfig c = Scene({Grain({0.006, 0.006, r + 5e-5}, {0, 0, -0.1}, r)});
  c.box.bottom_wall = true;
  Simulation sim(c);
  int loaded = 0;
  bool touched = false;
  for (int k = 0; k < 100000; ++k) {
    sim.step_forward();
    const auto contacts = sim.contacts();
    if (!contacts.empty()) {
      touched = true;
      EXPECT_EQ(contacts[0].j, kWall);
      loaded += contacts[0].history.loaded;
    } else if (touched) {
      break;
    }
  }
  const double e = sim.state().velocity_m_s[0].z / 0.1;
  EXPECT_NEAR(e, std::sqrt(70.0 / 80.0), 1e-3);
  EXPECT_GE(loaded, 100);
  EXPECT_NEAR(loaded * sim.dt_s(), wb_duration(Mass(r)), 2 * sim.dt_s());
  EXPECT_EQ(sim.total_wall_contacts(), 1);
  std::printf("wall: e = %.7f (error %.2e), %d steps in contact\n", e,
              std::abs(e - std::sqrt(70.0 / 80.0)), loaded);
}

TEST(DemContact, CollisionAcrossThePeriodicBoundaryKeepsItsContactAndMatchesAnInteriorOne) {
  // The pair drifts at 0.5 m/s so its contact point crosses x = L during the
  // contact, with several neighbour-list rebuilds on the way (skin/2 ≈ 0.11 mm).
  const double r = 0.00075, box = 0.012;
  const Collision edge = run_head_on(r, r, 0.1, box - 0.00035, 0.5, box);
  const Collision mid = run_head_on(r, r, 0.1, box / 2 - 0.00035, 0.5, box);
  EXPECT_EQ(edge.first_touches, 1) << "contact was lost and re-made at the boundary";
  EXPECT_EQ(edge.loaded_steps, mid.loaded_steps);
  EXPECT_NEAR(edge.e, mid.e, 1e-12);
  EXPECT_NEAR(edge.e, std::sqrt(70.0 / 80.0), 1e-3);
}

TEST(DemFriction, SphereSlidingOnTheWallEndsRollingAtFiveSeventhsOfItsSpeed) {
  // Friction acts at the contact point, so angular momentum about it is
  // conserved: m v0 R = m v R + (2/5) m R² ω, and rolling (v = ωR) gives
  // v = 5/7 v0, reached after t = 2 v0 / (7 μ g).
  const double r = 0.00075, v0 = 0.1, g = 9.81, mu = 0.4;
  const double sag = Mass(r) * g / 70.0;  // static overlap under gravity
  DemConfig c = Scene({Grain({0.006, 0.006, r - sag}, {v0, 0, 0}, r)});
  c.box.bottom_wall = true;
  c.run.gravity_m_s2 = {0, 0, -g};
  Simulation sim(c);
  const double t_roll = 2 * v0 / (7 * mu * g);
  // Before t_roll: kinetic friction decelerates at exactly μ g.
  while (sim.time_s() < 0.5 * t_roll) sim.step_forward();
  const double v_half = sim.state().velocity_m_s[0].x;
  EXPECT_NEAR(v_half, v0 - mu * g * sim.time_s(), 2e-3 * v0);
  while (sim.time_s() < 3 * t_roll) sim.step_forward();
  // After: rolling. The Cundall–Strack spring oscillates (stick); average it.
  double v_sum = 0, slip_sum = 0;
  int k = 0;
  for (; sim.time_s() < 10 * t_roll; ++k) {
    sim.step_forward();
    v_sum += sim.state().velocity_m_s[0].x;
    slip_sum += sim.state().velocity_m_s[0].x - sim.state().angular_velocity_rad_s[0].y * r;
  }
  const double v_roll = v_sum / k;
  EXPECT_NEAR(v_roll / v0, 5.0 / 7.0, 1e-3);
  EXPECT_LT(std::abs(slip_sum / k), 1e-3 * v0);
  std::printf("rolling: v/v0 = %.6f (5/7 = %.6f), mean slip %.2e m/s\n", v_roll / v0, 5.0 / 7.0,
              slip_sum / k);
}

TEST(DemEnergy, ElasticFrictionlessGasConservesEnergyToAMeasuredBound) {
  // k_l = k_u, μ = 0: the only forces are conservative (contacts, gravity, the
  // wall), so velocity Verlet must keep E = kinetic + gravitational + contact
  // energy bounded (no drift). Measured: max |ΔE|/E = 3.4e-5 over 0.3 s and
  // ~900 collisions at 102 steps per collision; the bound is 1e-4.
  std::vector<GrainSpec> grains;
  for (int i = 0; i < 40; ++i) {
    const double x = 0.0015 + 0.0025 * (i % 4), y = 0.0015 + 0.0025 * ((i / 4) % 4),
                 z = 0.001 + 0.0025 * (i / 16);
    grains.push_back(Grain({x, y, z},
                           {0.3 * std::sin(1.7 * i), 0.3 * std::cos(2.3 * i), 0.3 * std::sin(0.9 * i + 1)},
                           0.0007 + 0.0001 * std::sin(3.1 * i)));
  }
  DemConfig c = Scene(grains, 0.01);
  c.box.bottom_wall = true;
  c.run.gravity_m_s2 = {0, 0, -9.81};
  c.contact.k_unload_N_m = c.contact.k_load_N_m;
  c.contact.friction = 0.0;
  Simulation sim(c);
  auto energy = [&] {
    return sim.kinetic_energy() + sim.rotational_energy() + sim.gravitational_energy() + sim.contact_energy();
  };
  const double e0 = energy();
  double worst = 0;
  while (sim.time_s() < 0.3) {
    sim.step_forward();
    worst = std::max(worst, std::abs(energy() - e0) / e0);
  }
  EXPECT_GT(sim.total_contacts() + sim.total_wall_contacts(), 500);
  EXPECT_LT(worst, 1e-4);
  std::printf("elastic gas: %lld collisions, max |dE|/E = %.3e\n",
              static_cast<long long>(sim.total_contacts() + sim.total_wall_contacts()), worst);
}

TEST(DemGuard, OverlapBeyondTheGuardStopsWithARuntimeError) {
  // 5 m/s head-on: overlap v sqrt(m*/k_l) ≈ 0.87 mm > 25% of R.
  DemConfig c = Scene({Grain({0.004, 0.006, 0.006}, {5, 0, 0}), Grain({0.008, 0.006, 0.006}, {-5, 0, 0})});
  Simulation sim(c);
  try {
    for (int k = 0; k < 100000; ++k) sim.step_forward();
    FAIL() << "no RuntimeError";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("overlap guard"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("grains 0 and 1"), std::string::npos) << e.what();
  }
}

TEST(DemKick, GrainTouchingTheBottomLeavesWithTheKickVelocity) {
  // V = 2.7 sqrt(2 g R̄) = 0.3275 m/s for R̄ = 0.75 mm, g = 9.81 (paper Methods).
  const double r = 0.00075;
  DemConfig c = Scene({Grain({0.006, 0.006, r + 1e-5}, {0.01, 0, -0.05}, r)});
  c.box.bottom_wall = true;
  c.run.gravity_m_s2 = {0, 0, -9.81};
  c.contact.friction = 0.0;  // isolate the kick from wall friction
  // This reading, not the default (quadrature since the bed-state table,
  // docs/dem.md): v_z = V from the first touching step.
  c.run.kick_mode = KickMode::kSetOnTouch;
  Simulation sim(c);
  sim.set_kicks_enabled(true);
  const double V = 2.7 * std::sqrt(2 * 9.81 * r);
  EXPECT_NEAR(sim.kick_speed_m_s(), V, 1e-12);
  int k = 0;
  while (sim.total_wall_contacts() == 0 && k++ < 10000) sim.step_forward();
  EXPECT_DOUBLE_EQ(sim.state().velocity_m_s[0].z, V);
  EXPECT_DOUBLE_EQ(sim.state().velocity_m_s[0].x, 0.01) << "kick must not touch v_x";
  // It flies ballistically to about V²/(2g) = 2.7² R̄ above the floor.
  double zmax = 0;
  for (int s = 0; s < 30000; ++s) {
    sim.step_forward();
    zmax = std::max(zmax, sim.state().position_m[0].z);
  }
  EXPECT_NEAR(zmax - r, V * V / (2 * 9.81), 0.02 * V * V / (2 * 9.81));
}

TEST(DemKick, MaxOnReleaseKicksWhenTheWallCollisionEnds) {
  // The alternative reading: v_z <- max(v_z, V) when the Walton–Braun force
  // returns to zero. A slow grain (e·0.1 m/s < V) leaves with exactly V.
  const double r = 0.00075;
  DemConfig c = Scene({Grain({0.006, 0.006, r + 1e-5}, {0, 0, -0.1}, r)});
  c.box.bottom_wall = true;
  c.run.kick_mode = KickMode::kMaxOnRelease;
  Simulation sim(c);
  sim.set_kicks_enabled(true);
  const double V = sim.kick_speed_m_s();
  int loaded = 0;
  for (int k = 0; k < 2000; ++k) {
    sim.step_forward();
    const auto contacts = sim.contacts();
    if (!contacts.empty() && contacts[0].history.loaded) {
      ++loaded;
      EXPECT_LT(sim.state().velocity_m_s[0].z, V) << "no kick before the collision ends";
    }
  }
  EXPECT_GE(loaded, 100) << "the collision ran its full Walton-Braun course first";
  EXPECT_DOUBLE_EQ(sim.state().velocity_m_s[0].z, V);
}
