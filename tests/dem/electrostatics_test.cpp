// Electrostatics against independent values: Coulomb's law with the 9-cell
// images written out by hand, a grain's far field against its multipole
// expansion, Eq. 1 in a uniform field, forces and torques against a
// finite-difference gradient of the total energy, thread independence, and
// near_far against the direct sum on an agitated-bed snapshot.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include "dem_test_util.hpp"
#include "selfcharge/core/constants.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/dem/charge.hpp"
#include "selfcharge/dem/electrostatics.hpp"

using namespace selfcharge;
using namespace selfcharge::dem;
using namespace selfcharge::dem::testing;

namespace {

constexpr double kE = constants::coulomb_k_Nm2_C2;

// The scene's grains as a state, without a Simulation (whose cell grid would
// not fit the very large boxes used here to make the copies negligible).
GrainState state_of(const DemConfig& c) {
  GrainState s;
  s.resize(c.grains.size());
  for (std::size_t i = 0; i < c.grains.size(); ++i) {
    s.position_m[i] = c.grains[i].position_m;
    s.radius_m[i] = c.grains[i].radius_m;
    s.mass_kg[i] = 2400.0 * 4.0 / 3.0 * constants::pi * std::pow(s.radius_m[i], 3);
    for (int k = 0; k < 6; ++k) s.charges_C[i][k] = c.grains[i].charges_pC[static_cast<std::size_t>(k)] * 1e-12;
  }
  return s;
}

ElectrostaticsModel model_for(const DemConfig& c, const GrainState& s) {
  double rbar = 0;
  for (double r : s.radius_m) rbar += r;
  rbar /= static_cast<double>(s.size());
  return make_electrostatics_model(c, s, rbar);
}

Quat axis_angle(const Vec3& axis, double angle) {
  const double s = std::sin(0.5 * angle);
  return {std::cos(0.5 * angle), axis.x * s, axis.y * s, axis.z * s};
}

}  // namespace

TEST(Electrostatics, TwoChargedGrainsFollowCoulombsLawWithTheNineCellImages) {
  const double r = 0.00075, L = 0.012;
  DemConfig c = Scene({Grain({0.004, 0.005, 0.006}, {}, r), Grain({0.0065, 0.0058, 0.0061}, {}, r)}, L);
  c.charging.chi_e = 0.0;
  c.charging.softening_rel = 0.0;
  c.grains[0].charges_pC = {3, 0, 0, 0, 0, 0};  // +x domain
  c.grains[1].charges_pC = {0, 0, 0, -2, 0, 0};  // −y domain
  const GrainState s = state_of(c);
  const ElectrostaticsModel m = model_for(c, s);
  const ElectrostaticsResult res = evaluate_direct(s, m);

  const double rd = 2.0 / 3.0 * r, q1 = 3e-12, q2 = -2e-12;
  const Vec3 a = s.position_m[0] + Vec3{rd, 0, 0}, b = s.position_m[1] + Vec3{0, -rd, 0};
  Vec3 f{};
  double u = 0;
  for (int sx = -1; sx <= 1; ++sx)
    for (int sy = -1; sy <= 1; ++sy) {
      const Vec3 d = a - (b + Vec3{sx * L, sy * L, 0});
      f += kE * q1 * q2 / std::pow(norm(d), 3) * d;
      u += kE * q1 * q2 / norm(d);
      if (sx != 0 || sy != 0)  // each grain and its own copies: ½ q² / |shift| twice (i and j)
        u += 0.5 * kE * (q1 * q1 + q2 * q2) / std::hypot(sx * L, sy * L);
    }
  EXPECT_NEAR(res.force_N[0].x, f.x, 1e-12 * norm(f));
  EXPECT_NEAR(res.force_N[0].y, f.y, 1e-12 * norm(f));
  EXPECT_NEAR(res.force_N[0].z, f.z, 1e-12 * norm(f));
  EXPECT_NEAR(res.force_N[1].x, -f.x, 1e-12 * norm(f));
  EXPECT_NEAR(res.energy_J, u, 1e-12 * std::abs(u));
  // Torque on grain 0 about its centre: lever arm R_d x̂ times the force.
  const Vec3 t0 = cross(Vec3{rd, 0, 0}, f);
  EXPECT_NEAR(res.torque_Nm[0].z, t0.z, 1e-12 * norm(f) * rd);
}

TEST(Electrostatics, AGrainsFarFieldMatchesItsMultipoleExpansion) {
  // Source grain with random domain charges; probe grain far away in a box so
  // large that the copies do not matter (10 m). E⁰ at the probe centre
  // against monopole + dipole + quadrupole of the source: the octupole left
  // out is O((R_d/r)³) of the monopole field.
  const double r = 0.00075, L = 10.0;
  DemConfig c = Scene({Grain({5.0, 5.0, 1.0}, {}, r), Grain({5.0 + 0.006, 5.0 + 0.003, 1.0 + 0.004}, {}, r)}, L);
  c.grains[0].charges_pC = {0.7, -0.3, 0.2, 0.9, -0.6, 0.4};
  c.charging.chi_e = 1e-6;  // E⁰ is reported for polarisable grains; negligible feedback
  GrainState s = state_of(c);
  s.orientation[0] = axis_angle(Vec3{1, 2, 2} * (1.0 / 3.0), 0.7);
  const ElectrostaticsModel m = model_for(c, s);
  const ElectrostaticsResult res = evaluate_direct(s, m);

  const double rd = 2.0 / 3.0 * r;
  double q = 0;
  Vec3 d{};
  double m2[3][3] = {};
  for (int k = 0; k < 6; ++k) {
    const double qk = s.charges_C[0][k];
    const Vec3 o = rd * rotate(s.orientation[0], domain_axis_body(k));
    const double ov[3] = {o.x, o.y, o.z};
    q += qk;
    d += qk * o;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) m2[a][b] += qk * ov[a] * ov[b];
  }
  // Potential of the expansion, differentiated numerically (independent of the
  // closed-form kernels in the library).
  auto phi = [&](const Vec3& x) {
    const Vec3 rv = x - s.position_m[0];
    const double rr = norm(rv), rvv[3] = {rv.x, rv.y, rv.z};
    double quad = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        quad += m2[a][b] * (3 * rvv[a] * rvv[b] - (a == b ? rr * rr : 0.0));
    return kE * (q / rr + dot(d, rv) / std::pow(rr, 3) + 0.5 * quad / std::pow(rr, 5));
  };
  const Vec3 x = s.position_m[1];
  const double h = 1e-6;
  const Vec3 e{-(phi(x + Vec3{h, 0, 0}) - phi(x - Vec3{h, 0, 0})) / (2 * h),
               -(phi(x + Vec3{0, h, 0}) - phi(x - Vec3{0, h, 0})) / (2 * h),
               -(phi(x + Vec3{0, 0, h}) - phi(x - Vec3{0, 0, h})) / (2 * h)};
  const double dist = norm(x - s.position_m[0]);
  const double octupole_scale = std::pow(rd / dist, 3) * kE * 6e-12 / (dist * dist);
  EXPECT_LT(norm(res.field_V_m[1] - e), octupole_scale);
  EXPECT_GT(norm(e), 20 * octupole_scale) << "the test must resolve more than the monopole";
  // And the monopole alone is visibly worse: the expansion is what matches.
  const Vec3 e_mono = kE * q / std::pow(dist, 3) * (x - s.position_m[0]);
  EXPECT_GT(norm(res.field_V_m[1] - e_mono), 3 * norm(res.field_V_m[1] - e));
}

TEST(Electrostatics, AGrainInAUniformFieldGetsEquationOnesDipoleAndNoTorque) {
  // A neutral grain 1 m from a charged one (box 100 m): the field over it is
  // uniform to 1e-3 (R/D); p = χe R_d³ E / k_e (Eq. 1), and with no permanent
  // charge on it the induced dipole exerts no torque.
  const double r = 0.00075, L = 100.0;
  DemConfig c = Scene({Grain({50.0, 50.0, 10.0}, {}, r), Grain({51.0, 50.0, 10.0}, {}, r)}, L);
  c.grains[0].charges_pC = {200, 100, 0, 0, 300, 0};
  c.charging.chi_e = 0.8;
  GrainState s = state_of(c);
  const ElectrostaticsModel m = model_for(c, s);
  const ElectrostaticsResult res = evaluate_direct(s, m);
  const double rd = 2.0 / 3.0 * r;
  const Vec3 p_expected = (0.8 * rd * rd * rd / kE) * res.field_V_m[1];
  EXPECT_LT(norm(res.dipole_Cm[1] - p_expected), 1e-9 * norm(p_expected));
  EXPECT_GT(norm(res.field_V_m[1]), 0.0);
  // E at grain 1 is the charged grain's field: Coulomb of 600 pC at 1 m, to O(R_d/D).
  EXPECT_NEAR(norm(res.field_V_m[1]), kE * 600e-12, 2e-3 * kE * 600e-12);
  EXPECT_EQ(res.torque_Nm[1].x, 0.0);
  EXPECT_EQ(res.torque_Nm[1].y, 0.0);
  EXPECT_EQ(res.torque_Nm[1].z, 0.0);
}

TEST(Electrostatics, ForcesAndTorquesAreTheGradientOfTheTotalEnergy) {
  // Four charged, polarisable grains close together in a small periodic box
  // (copies matter); central differences of U in position and orientation.
  const double r = 0.00075, L = 0.006;
  DemConfig c = Scene({Grain({0.0020, 0.0020, 0.003}, {}, r), Grain({0.0038, 0.0024, 0.0032}, {}, 0.9 * r),
                       Grain({0.0026, 0.0039, 0.0027}, {}, 1.1 * r), Grain({0.0041, 0.0041, 0.0045}, {}, r)},
                      L);
  c.charging.chi_e = 1.0;
  c.charging.domain_radius = DomainRadius::kScaledPerGrain;
  for (std::size_t i = 0; i < 4; ++i)
    for (int k = 0; k < 6; ++k)
      c.grains[i].charges_pC[static_cast<std::size_t>(k)] = 2.0 * uniform_random(5, 0, i, static_cast<std::uint64_t>(k)) - 1.0;
  GrainState s = state_of(c);
  for (std::size_t i = 0; i < 4; ++i) s.orientation[i] = axis_angle(Vec3{0.6, 0.0, 0.8}, 0.3 * static_cast<double>(i + 1));
  const ElectrostaticsModel m = model_for(c, s);
  const ElectrostaticsResult res = evaluate_direct(s, m);
  double fmax = 0, tmax = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    fmax = std::max(fmax, norm(res.force_N[i]));
    tmax = std::max(tmax, norm(res.torque_Nm[i]));
  }
  const double h = 1e-8, th = 1e-6;
  for (std::size_t i = 0; i < 4; ++i) {
    for (int a = 0; a < 3; ++a) {
      const Vec3 e{a == 0 ? 1.0 : 0.0, a == 1 ? 1.0 : 0.0, a == 2 ? 1.0 : 0.0};
      GrainState sp = s, sm = s;
      sp.position_m[i] += h * e;
      sm.position_m[i] -= h * e;
      const double fd = -(evaluate_direct(sp, m).energy_J - evaluate_direct(sm, m).energy_J) / (2 * h);
      EXPECT_NEAR(dot(res.force_N[i], e), fd, 1e-5 * fmax) << "grain " << i << " axis " << a;
      sp = s;
      sm = s;
      sp.orientation[i] = axis_angle(e, th) * s.orientation[i];
      sm.orientation[i] = axis_angle(e, -th) * s.orientation[i];
      const double td = -(evaluate_direct(sp, m).energy_J - evaluate_direct(sm, m).energy_J) / (2 * th);
      EXPECT_NEAR(dot(res.torque_Nm[i], e), td, 1e-5 * tmax) << "grain " << i << " axis " << a;
    }
  }
  // Momentum: the pair forces cancel (Newton's third law through the copies).
  Vec3 sum{};
  for (const Vec3& f : res.force_N) sum += f;
  EXPECT_LT(norm(sum), 1e-10 * fmax);
}

TEST(Electrostatics, SceneWithoutChargesCostsNothingAndGivesNoForce) {
  DemConfig c = Scene({Grain({0.004, 0.004, 0.004}, {}), Grain({0.0062, 0.004, 0.004}, {})});
  Simulation sim(c);
  Charging ch = install_charging(sim);
  sim.step_forward();
  EXPECT_EQ(ch.electrostatics->energy(sim.state()), 0.0);
  EXPECT_EQ(ch.electrostatics->induced_dipoles_Cm()[0].x, 0.0);
  EXPECT_EQ(ch.electrostatics->method(), ElectrostaticsMethod::kDirect) << "auto: two grains use the direct sum";
}

namespace {
// An agitated-bed snapshot: 100 grains in a 9 mm box kicked for 40 ms after
// falling from the lattice, then charged.
Simulation& agitated_snapshot() {
  static std::unique_ptr<Simulation> sim;
  if (!sim) {
    DemConfig c;
    c.bed.grains = 100;
    c.box.reading = BoxReading::kExplicit;
    c.box.lx_m = c.box.ly_m = 0.009;
    c.run.seed = 11;
    sim = std::make_unique<Simulation>(c);
    for (int k = 0; k < 12000; ++k) sim->step_forward();
    sim->set_kicks_enabled(true);
    for (int k = 0; k < 14000; ++k) sim->step_forward();
    assign_initial_charges(sim->mutable_state(), c.charging, 11);
    // Grown charges (×100) so that the forces are far above round-off.
    for (auto& q : sim->mutable_state().charges_C)
      for (double& v : q) v *= 100.0;
  }
  return *sim;
}

// A simulation with config c continuing from base's state, kicks on: the
// replays below feed its steps to terms under test.
std::unique_ptr<Simulation> continued(const Simulation& base, const DemConfig& c) {
  auto sim = std::make_unique<Simulation>(c);
  sim->mutable_state() = base.state();
  sim->set_kicks_enabled(true);
  sim->reinitialise();
  return sim;
}
}  // namespace

TEST(Electrostatics, DirectSumIsBitIdenticalOnOneAndTwoThreads) {
  const GrainState& s = agitated_snapshot().state();
  const ElectrostaticsModel m = make_electrostatics_model(agitated_snapshot().config(), s,
                                                          agitated_snapshot().radius_mean_m());
  omp_set_num_threads(1);
  const ElectrostaticsResult one = evaluate_direct(s, m);
  omp_set_num_threads(2);
  const ElectrostaticsResult two = evaluate_direct(s, m);
  ASSERT_GE(s.size(), 100u);
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_TRUE(one.force_N[i] == two.force_N[i]);
    EXPECT_TRUE(one.torque_Nm[i] == two.torque_Nm[i]);
  }
  EXPECT_EQ(one.energy_J, two.energy_J);
}

TEST(Electrostatics, NearFarStaysWithinItsToleranceOfTheDirectSumOnAnAgitatedBed) {
  Simulation& base = agitated_snapshot();
  DemConfig c = base.config();
  c.electrostatics.method = ElectrostaticsMethod::kNearFar;
  const double tol = c.electrostatics.tolerance;  // the default
  c.electrostatics.far_interval_steps = 8;  // a small bed changes fast: short intervals
  c.electrostatics.near_interval_steps = 1;
  c.electrostatics.error_check_interval_s = 16 * base.dt_s();
  ElectrostaticsTerm term(c, make_electrostatics_model(c, base.state(), base.radius_mean_m()),
                          base.radius_mean_m(), base.dt_s());
  // Replay 300 steps of the bed's own motion into the term.
  std::unique_ptr<Simulation> simp = continued(base, c);
  Simulation& sim = *simp;
  std::vector<Vec3> f(sim.state().size()), t(sim.state().size());
  for (int k = 0; k < 200; ++k) {
    sim.step_forward();
    std::fill(f.begin(), f.end(), Vec3{});
    std::fill(t.begin(), t.end(), Vec3{});
    term.add_forces_at_step(sim.state(), sim.step(), sim.time_s(), f, t);
  }
  EXPECT_GE(term.error_checks(), 5);
  // Independent check at the last (stale) state.
  const ElectrostaticsResult ref = evaluate_direct(sim.state(), term.model());
  const double err = rms_relative_error(f, ref.force_N);
  EXPECT_LT(err, tol);
  EXPECT_LT(term.error_after_refresh(), tol);
  EXPECT_LT(term.error_before_refresh(), tol);
  // Re-evaluating at the same step adds the same forces (purity).
  std::vector<Vec3> f2(f.size()), t2(f.size());
  term.add_forces_at_step(sim.state(), sim.step(), sim.time_s(), f2, t2);
  EXPECT_TRUE(f2 == f);
  RecordProperty("rel_force_error_last", std::to_string(err));
  RecordProperty("interval_steps", std::to_string(term.interval_steps()));
  std::printf("near_far on the snapshot: error %.2e at the end, max measured %.2e, interval %lld steps\n",
              err, term.measured_rel_force_error(), static_cast<long long>(term.interval_steps()));
}

TEST(Electrostatics, NearFarThrowsWhenItsToleranceCannotBeMet) {
  // A tolerance below round-off of the far expansion: the term widens its
  // near zone until it would exceed 1.5 box lengths, then gives up with a
  // RuntimeError naming the option.
  DemConfig c;
  c.bed.grains = 20;
  c.box.reading = BoxReading::kExplicit;
  c.box.lx_m = c.box.ly_m = 0.0048;
  c.electrostatics.method = ElectrostaticsMethod::kNearFar;
  c.electrostatics.tolerance = 1e-12;
  Simulation sim(c);
  for (int k = 0; k < 3000; ++k) sim.step_forward();
  assign_initial_charges(sim.mutable_state(), c.charging, 3);
  c.electrostatics.error_check_interval_s = sim.dt_s();
  ElectrostaticsTerm term(c, make_electrostatics_model(c, sim.state(), sim.radius_mean_m()),
                          sim.radius_mean_m(), sim.dt_s());
  std::vector<Vec3> f(sim.state().size()), t(f.size());
  try {
    for (std::uint64_t k = 0; k < 2000; ++k) term.add_forces_at_step(sim.state(), k, 0.0, f, t);
    FAIL() << "no error";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("electrostatics.tolerance"), std::string::npos) << e.what();
  }
}

namespace {
// A 200-grain bed in the default 15 mm box (more targets than the serial
// threshold, and a box wide enough for the far zone's cell grid), fallen,
// kicked briefly and charged (×100 as above).
Simulation& wide_snapshot() {
  static std::unique_ptr<Simulation> sim;
  if (!sim) {
    DemConfig c;
    c.bed.grains = 200;
    c.run.seed = 5;
    sim = std::make_unique<Simulation>(c);
    for (int k = 0; k < 8000; ++k) sim->step_forward();
    sim->set_kicks_enabled(true);
    for (int k = 0; k < 4000; ++k) sim->step_forward();
    assign_initial_charges(sim->mutable_state(), c.charging, 5);
    for (auto& q : sim->mutable_state().charges_C)
      for (double& v : q) v *= 100.0;
  }
  return *sim;
}

// Forces of a fresh near_far term (refresh + near evaluation) at the snapshot.
std::vector<Vec3> near_far_forces(const Simulation& base, const DemConfig& c) {
  ElectrostaticsTerm term(c, make_electrostatics_model(c, base.state(), base.radius_mean_m()),
                          base.radius_mean_m(), base.dt_s());
  std::vector<Vec3> f(base.state().size()), t(f.size());
  term.add_forces_at_step(base.state(), 0, 0.0, f, t);
  return f;
}
}  // namespace

TEST(Electrostatics, NearFarCellFarZoneCostsLittleAgainstTheDirectSum) {
  // The far zone from cell multipoles (octupole, the default θ) against the
  // same split with every far grain's own multipole (θ → 0), both measured
  // against the direct sum right after a refresh; the far field acting on
  // each target's quadrupole (default) and, for comparison, on its monopole
  // and dipole only.
  Simulation& base = wide_snapshot();
  DemConfig c = base.config();
  c.electrostatics.method = ElectrostaticsMethod::kNearFar;
  const ElectrostaticsResult ref = evaluate_direct(base.state(), make_electrostatics_model(c, base.state(), base.radius_mean_m()));
  const double err_cells = rms_relative_error(near_far_forces(base, c), ref.force_N);
  DemConfig dip = c;
  dip.electrostatics.far_target_quadrupole = false;
  const double err_dipole = rms_relative_error(near_far_forces(base, dip), ref.force_N);
  c.electrostatics.far_theta = 0.01;
  const double err_grains = rms_relative_error(near_far_forces(base, c), ref.force_N);
  std::printf("right after a refresh: %.3e with cells (theta %.2f), %.3e grain by grain, %.3e with the "
              "target's dipole only\n",
              err_cells, base.config().electrostatics.far_theta, err_grains, err_dipole);
  // The bound on a fresh evaluation (docs/charging.md, Tests).
  EXPECT_LT(err_grains, 1e-3);
  EXPECT_LT(err_cells, 1e-3);
  EXPECT_LT(err_cells, err_grains + 5e-4);
  // (R_d/r)² of each far pair is what the quadrupole coupling removes.
  EXPECT_GT(err_dipole, 3.0 * err_cells);
}

TEST(Electrostatics, FarFieldActsOnATargetsQuadrupole) {
  // A target whose charges form a pure quadrupole (+1 pC on the x pair of
  // domains, −1 pC on the y pair: no net charge, no dipole, no octupole)
  // beyond the near zone of a charged source, in a box so large that the
  // copies hardly matter (they are in both sums alike). Through its monopole
  // and dipole the far field exerts no force on it at all; through its
  // quadrupole (½ H : Σ q s s) the force is right up to the next even order,
  // O((R_d/r)²): doubling the distance divides the error by ~4. The source
  // acts through its own multipole (θ → 0: no cell about it).
  const double r = 0.00075, L = 0.2;
  auto error = [&](double dist, bool quadrupole) {
    const Vec3 dir = Vec3{2, 1, 2} * (1.0 / 3.0);
    DemConfig c = Scene({Grain({0.1, 0.1, 0.01}, {}, r), Grain(Vec3{0.1, 0.1, 0.01} + dist * dir, {}, r)}, L);
    c.charging.chi_e = 0.0;
    c.charging.softening_rel = 0.0;
    c.grains[0].charges_pC = {2, 0, 0, 0, 0, 0};
    c.grains[1].charges_pC = {1, 1, -1, -1, 0, 0};
    c.electrostatics.method = ElectrostaticsMethod::kNearFar;
    c.electrostatics.far_theta = 0.01;
    c.electrostatics.far_target_quadrupole = quadrupole;
    GrainState s = state_of(c);
    s.orientation[1] = axis_angle(Vec3{1, -2, 2} * (1.0 / 3.0), 0.9);
    const ElectrostaticsModel m = model_for(c, s);
    const ElectrostaticsResult ref = evaluate_direct(s, m);
    ElectrostaticsTerm term(c, m, r, 1e-6);
    std::vector<Vec3> f(2), t(2);
    term.add_forces_at_step(s, 0, 0.0, f, t);
    return norm(f[1] - ref.force_N[1]) / norm(ref.force_N[1]);
  };
  const double d1 = 0.006, d2 = 0.012;  // 4 and 8 D̄: beyond the 3 D̄ near zone
  const double q1 = error(d1, true), q2 = error(d2, true), p1 = error(d1, false), p2 = error(d2, false);
  std::printf("force error on a quadrupole at 4 / 8 D: %.2e / %.2e with the quadrupole coupling, "
              "%.2e / %.2e without\n", q1, q2, p1, p2);
  EXPECT_NEAR(p1, 1.0, 1e-6);  // no force at all from the monopole and dipole couplings
  EXPECT_NEAR(p2, 1.0, 1e-6);
  const double rd_over_r = (2.0 / 3.0 * r) / d1;
  EXPECT_LT(q1, 10.0 * rd_over_r * rd_over_r);
  EXPECT_GT(q1 / q2, 3.0);
  EXPECT_LT(q1 / q2, 5.5);
}

TEST(Electrostatics, NearFarIsBitIdenticalOnOneAndTwoThreads) {
  // 40 replayed steps (far refreshes, near evaluations, extrapolated steps):
  // every target sums its sources in a fixed order on any number of threads.
  Simulation& base = wide_snapshot();
  DemConfig c = base.config();
  c.electrostatics.method = ElectrostaticsMethod::kNearFar;
  c.electrostatics.far_interval_steps = 16;
  c.electrostatics.near_interval_steps = 4;
  std::vector<GrainState> replay;
  std::unique_ptr<Simulation> simp = continued(base, c);
  Simulation& sim = *simp;
  for (int k = 0; k < 40; ++k) {
    sim.step_forward();
    replay.push_back(sim.state());
  }
  // Two neutralisation-like exchanges between near evaluations (steps 9 and
  // 26 on), so that the charge updates run too: the changed grains' Δq into
  // every far target, and the induced dipoles around them followed (on the
  // threads when there are enough of them).
  {
    GrainState& s9 = replay[9];
    std::size_t a = 0, b = 1;
    double best = 1e9;
    for (std::size_t i = 0; i < s9.size(); ++i)
      for (std::size_t j = i + 1; j < s9.size(); ++j) {
        const double d = norm(min_image(s9.position_m[j] - s9.position_m[i], c.box.lx_m, c.box.ly_m));
        if (d < best) { best = d; a = i; b = j; }
      }
    const double m = 0.5 * (s9.charges_C[a][0] + s9.charges_C[b][3]);
    for (std::size_t k = 9; k < replay.size(); ++k) {
      replay[k].charges_C[a][0] = 40.0 * m;
      replay[k].charges_C[b][3] = -38.0 * m;
    }
    for (std::size_t k = 26; k < replay.size(); ++k) replay[k].charges_C[a][2] = -25.0 * m;
  }
  // With the default near zone, with the inner zone following the motion
  // between near evaluations (near_inner_rel), and with the held forces'
  // rate (near_rate, inner zone off), and with the rate and the far cache
  // following nearest-image flips (far_image_flips).
  for (const double inner : {0.0, 1.25, -1.0, -2.0}) {
    c.electrostatics.near_inner_rel = std::max(inner, 0.0);
    c.electrostatics.near_rate = inner < 0;
    c.electrostatics.far_image_flips = inner < -1.5;
    auto run = [&](int threads) {
      omp_set_num_threads(threads);
      ElectrostaticsTerm term(c, make_electrostatics_model(c, base.state(), base.radius_mean_m()),
                              base.radius_mean_m(), base.dt_s());
      std::vector<Vec3> all;
      for (std::size_t k = 0; k < replay.size(); ++k) {
        std::vector<Vec3> f(replay[k].size()), t(f.size());
        term.add_forces_at_step(replay[k], k, 0.0, f, t);
        all.insert(all.end(), f.begin(), f.end());
        all.insert(all.end(), t.begin(), t.end());
      }
      return all;
    };
    const std::vector<Vec3> one = run(1), two = run(2);
    ASSERT_EQ(one.size(), two.size());
    ASSERT_GE(replay.front().size(), 200u);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < one.size(); ++i) differ += !(one[i] == two[i]);
    EXPECT_EQ(differ, 0u) << "near_inner_rel = " << inner << ", near_rate = " << c.electrostatics.near_rate
                         << ", far_image_flips = " << c.electrostatics.far_image_flips;
  }
}

namespace {
// The pair of grains with the smallest centre distance (nearest images).
std::pair<std::size_t, std::size_t> closest_pair(const GrainState& s, const DemConfig& c) {
  std::size_t a = 0, b = 1;
  double best = 1e9;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      const Vec3 d = min_image(s.position_m[j] - s.position_m[i], c.box.lx_m, c.box.ly_m);
      if (norm(d) < best) { best = norm(d); a = i; b = j; }
    }
  return {a, b};
}
}  // namespace

TEST(Electrostatics, IntervalAdaptationHalvesTheFarIntervalOnlyWhenTheNearOneAloneWouldNotDo) {
  // The measurement of the saturated charging bed that halved the far
  // interval for good: stale far cache 5.79e-3, held forces 1.16e-2 at
  // 128 / 32. Their near part sqrt(1.16² − 0.579²)e-2 = 1.0e-2 halves to
  // 5.0e-3, and sqrt(5.79² + 5.0²)e-3 = 7.7e-3 ≤ 0.9 tol: only the near
  // interval halves.
  const Intervals now{128, 32};
  Intervals n = adapt_intervals_apart(now, 5.79e-3, 1.16e-2, 6.6e-4, 1e-2, 0.25, 1024, 64);
  EXPECT_EQ(n.far_steps, 128);
  EXPECT_EQ(n.near_steps, 16);
  // A stale far cache that the near interval cannot hide (the growth:
  // 1.00e-2 of 1.04e-2): both halve.
  n = adapt_intervals_apart(now, 1.0e-2, 1.04e-2, 5e-4, 1e-2, 0.25, 1024, 64);
  EXPECT_EQ(n.far_steps, 64);
  EXPECT_EQ(n.near_steps, 16);
  // The held forces within the tolerance but the stale cache over half of
  // it and "before" over the tolerance through the cache alone: the far
  // interval halves, the near one stays.
  n = adapt_intervals_apart(now, 1.1e-2, 9e-3, 5e-4, 1e-2, 0.25, 1024, 64);
  EXPECT_EQ(n.far_steps, 64);
  EXPECT_EQ(n.near_steps, 32);
  // Near alone would reach 0.95 tol, above 0.9: both halve
  // (held² = 0.8² + 1.2², halved near part 0.6: 0.8² + 0.6² = 1.0 tol²).
  n = adapt_intervals_apart(now, 8e-3, std::sqrt(0.8 * 0.8 + 1.2 * 1.2) * 1e-2, 5e-4, 1e-2, 0.25, 1024, 64);
  EXPECT_EQ(n.far_steps, 64);
  EXPECT_EQ(n.near_steps, 16);
  // Within the tolerance: the far interval doubles below far_widen_rel tol,
  // the near one below tol / 2, up to their maxima and never past the far one.
  n = adapt_intervals_apart(now, 2.0e-3, 4.0e-3, 4e-4, 1e-2, 0.25, 1024, 64);
  EXPECT_EQ(n.far_steps, 256);
  EXPECT_EQ(n.near_steps, 64);
  n = adapt_intervals_apart(Intervals{64, 64}, 3.0e-3, 4.0e-3, 4e-4, 1e-2, 0.25, 1024, 128);
  EXPECT_EQ(n.far_steps, 64);
  EXPECT_EQ(n.near_steps, 64);
  n = adapt_intervals_apart(Intervals{1024, 64}, 1.0e-3, 2.0e-3, 4e-4, 1e-2, 0.25, 1024, 64);
  EXPECT_EQ(n.far_steps, 1024);
  EXPECT_EQ(n.near_steps, 64);
  // Nothing changes right after a refresh that errs by half the tolerance.
  n = adapt_intervals_apart(now, 1.0e-3, 2.0e-3, 5e-3, 1e-2, 0.25, 1024, 64);
  EXPECT_EQ(n.far_steps, 128);
  EXPECT_EQ(n.near_steps, 32);
}

TEST(Electrostatics, NearFarAccountsItsTimeByPartAtTheConfiguredIntervals) {
  // 128 steps, far interval 64, near 8: a plain refresh at step 0, the
  // term's first error measurement with the refresh at 64 (it may adapt the
  // near interval for the second half), a near evaluation every near
  // interval, and the charge-update check at every other step and before
  // each near evaluation that follows no refresh; every part's wall time is
  // counted, and they add up to no more than the wall time of the calls.
  Simulation& base = agitated_snapshot();
  DemConfig c = base.config();
  c.electrostatics.method = ElectrostaticsMethod::kNearFar;
  c.electrostatics.far_interval_steps = c.electrostatics.max_far_interval_steps = 64;
  c.electrostatics.near_interval_steps = 8;
  c.electrostatics.error_check_interval_s = 1e9;
  c.electrostatics.far_max_displacement_rel = 1e9;
  const GrainState& s = base.state();
  ElectrostaticsTerm term(c, make_electrostatics_model(c, s, base.radius_mean_m()), base.radius_mean_m(),
                          base.dt_s());
  std::vector<Vec3> f(s.size()), t(s.size());
  const auto t0 = std::chrono::steady_clock::now();
  for (std::uint64_t k = 0; k < 128; ++k) term.add_forces_at_step(s, k, 0.0, f, t);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const ElectrostaticsTerm::Timings& tm = term.timings();
  const std::int64_t near_after = term.export_state().near_interval_steps;
  ASSERT_GE(near_after, 1);
  const std::int64_t near_evals = 64 / 8 + 64 / near_after;
  EXPECT_EQ(term.refreshes(), 2);
  EXPECT_EQ(term.error_checks(), 1);
  EXPECT_EQ(tm.near_evaluations, near_evals);
  EXPECT_EQ(tm.charge_update_calls, (128 - near_evals) + (near_evals - 2));
  EXPECT_GT(tm.refresh_s, 0.0);
  EXPECT_GT(tm.check_s, 0.0);
  EXPECT_GT(tm.near_s, 0.0);
  EXPECT_GT(tm.apply_s, 0.0);
  EXPECT_LE(tm.refresh_s + tm.check_s + tm.near_s + tm.charge_updates_s + tm.apply_s, wall);
}

TEST(Electrostatics, NearFarHeldForcesFollowChargesChangedBetweenNearEvaluations) {
  // A neutralisation-sized change of two grains' domain charges between two
  // near evaluations, positions unchanged: with near_charge_updates the
  // applied forces are at least 10× closer to the direct sum (at the new
  // charges) than held as they were, and the energy follows the change;
  // with far_charge_updates as well the far targets follow too, and the
  // applied forces are as close as a fresh evaluation's. χe = 0, so that the
  // update is exact. The replay keeps the grains where they are (their
  // velocities are not zero), so the held forces' rate is off: it would
  // apply a motion that did not happen.
  Simulation& base = agitated_snapshot();
  GrainState s = base.state();
  DemConfig c = base.config();
  c.charging.chi_e = 0.0;
  c.electrostatics.method = ElectrostaticsMethod::kNearFar;
  c.electrostatics.far_interval_steps = c.electrostatics.max_far_interval_steps = 64;
  c.electrostatics.near_interval_steps = 16;
  c.electrostatics.error_check_interval_s = 1e9;
  c.electrostatics.near_rate = false;
  const ElectrostaticsModel m = make_electrostatics_model(c, s, base.radius_mean_m());
  // Two neighbouring grains: the pair with the smallest centre distance.
  const auto [a, b] = closest_pair(s, c);
  const double q0 = s.charges_C[a][0], q3 = s.charges_C[b][3];
  auto run = [&](bool updates, bool far_updates, double& energy_change) {
    DemConfig ci = c;
    ci.electrostatics.near_charge_updates = updates;
    ci.electrostatics.far_charge_updates = far_updates;
    ElectrostaticsTerm term(ci, m, base.radius_mean_m(), base.dt_s());
    GrainState st = s;
    std::vector<Vec3> f(st.size()), t(st.size());
    term.add_forces_at_step(st, 0, 0.0, f, t);
    const double e0 = term.energy(st);
    // An η = 1 exchange between the two domains, made large against the rest.
    st.charges_C[a][0] = 50.0 * (q0 + q3);
    st.charges_C[b][3] = -49.0 * (q0 + q3);
    std::fill(f.begin(), f.end(), Vec3{});
    std::fill(t.begin(), t.end(), Vec3{});
    term.add_forces_at_step(st, 5, 0.0, f, t);
    energy_change = term.energy(st) - e0;
    const ElectrostaticsResult ref = evaluate_direct(st, m);
    return std::array<double, 2>{rms_relative_error(f, ref.force_N), rms_relative_error(t, ref.torque_Nm)};
  };
  double du_on = 0, du_off = 0, du_near = 0;
  const auto on = run(true, true, du_on), near = run(true, false, du_near), off = run(false, false, du_off);
  // The split's own error at the new charges: a fresh term there.
  GrainState st = s;
  st.charges_C[a][0] = 50.0 * (q0 + q3);
  st.charges_C[b][3] = -49.0 * (q0 + q3);
  ElectrostaticsTerm fresh(c, m, base.radius_mean_m(), base.dt_s());
  std::vector<Vec3> f(st.size()), t(st.size());
  fresh.add_forces_at_step(st, 0, 0.0, f, t);
  const ElectrostaticsResult ref_new = evaluate_direct(st, m), ref_old = evaluate_direct(s, m);
  const double fresh_err = rms_relative_error(f, ref_new.force_N);
  const double du_ref = ref_new.energy_J - ref_old.energy_J;
  std::printf("charge change: force error %.2e updated (near and far), %.2e near zones only, %.2e held, "
              "%.2e fresh; torque %.2e / %.2e / %.2e; dU %.4e updated, %.4e direct\n",
              on[0], near[0], off[0], fresh_err, on[1], near[1], off[1], du_on, du_ref);
  EXPECT_LT(near[0], 0.1 * off[0]);
  EXPECT_LT(near[1], 0.1 * off[1]);
  // The near-zone update leaves the targets beyond 3 D̄ of the changed grains
  // (at this 50× enlarged change, most of its error); the far update gives them the change too.
  EXPECT_LT(on[0], 0.1 * near[0]);
  EXPECT_LT(on[1], 0.1 * near[1]);
  // As close as a fresh evaluation at the new charges (the held forces came
  // from a fresh evaluation at the old ones; the change itself is exact).
  EXPECT_LT(on[0], fresh_err + 1e-4);
  // The energy (the changed grains' own far coupling carries their far pairs).
  EXPECT_NEAR(du_on, du_ref, 5e-2 * std::abs(du_ref));
  EXPECT_EQ(du_near, du_on);
  EXPECT_EQ(du_off, 0.0);
}

TEST(Electrostatics, NearFarInducedDipolesFollowChargesChangedBetweenNearEvaluations) {
  // The same neutralisation-sized change with χe = 1: the held forces get
  // the charge–charge change exactly, but the induced dipoles of the grains
  // next to the changed pair change with it (Δp = α ΔE⁰), and so do the
  // forces they make. Following them (dipole_follow_rel) must bring the
  // applied forces and the energy much closer to the direct sum at the new
  // charges than dipoles held until the next near evaluation; what is left
  // is the secondary dipoles of Δp (first order only, α T ~ (R_d / r)³).
  Simulation& base = agitated_snapshot();
  GrainState s = base.state();
  DemConfig c = base.config();
  c.charging.chi_e = 1.0;
  c.electrostatics.method = ElectrostaticsMethod::kNearFar;
  c.electrostatics.far_interval_steps = c.electrostatics.max_far_interval_steps = 64;
  c.electrostatics.near_interval_steps = 16;
  c.electrostatics.near_extrapolate = false;
  c.electrostatics.near_rate = false;  // a replay in place, as above
  c.electrostatics.error_check_interval_s = 1e9;
  const ElectrostaticsModel m = make_electrostatics_model(c, s, base.radius_mean_m());
  const auto [a, b] = closest_pair(s, c);
  const double q0 = s.charges_C[a][0], q3 = s.charges_C[b][3];
  GrainState changed = s;
  changed.charges_C[a][0] = 50.0 * (q0 + q3);
  changed.charges_C[b][3] = -49.0 * (q0 + q3);
  const ElectrostaticsResult ref_new = evaluate_direct(changed, m), ref_old = evaluate_direct(s, m);
  auto run = [&](double follow_rel, double& energy_change, std::vector<Vec3>* dip, bool far = false) {
    DemConfig ci = c;
    ci.electrostatics.dipole_follow_rel = follow_rel;
    ci.electrostatics.far_dipole_updates = far;
    ElectrostaticsTerm term(ci, m, base.radius_mean_m(), base.dt_s());
    GrainState st = s;
    std::vector<Vec3> f(st.size()), t(st.size());
    term.add_forces_at_step(st, 0, 0.0, f, t);
    const double e0 = term.energy(st);
    st = changed;
    std::fill(f.begin(), f.end(), Vec3{});
    std::fill(t.begin(), t.end(), Vec3{});
    term.add_forces_at_step(st, 5, 0.0, f, t);
    energy_change = term.energy(st) - e0;
    if (dip) *dip = term.induced_dipoles_Cm();
    return std::array<double, 2>{rms_relative_error(f, ref_new.force_N), rms_relative_error(t, ref_new.torque_Nm)};
  };
  double du_held = 0, du_follow = 0, du_all = 0, du_far = 0;
  std::vector<Vec3> p_held, p_follow;
  const auto held = run(0.0, du_held, &p_held), follow = run(1.5, du_follow, &p_follow),
             all = run(3.0, du_all, nullptr), far = run(1.5, du_far, nullptr, true);
  // A fresh evaluation at the new charges: the split's own error.
  ElectrostaticsTerm fresh(c, m, base.radius_mean_m(), base.dt_s());
  std::vector<Vec3> f(s.size()), t(s.size());
  GrainState st = changed;
  fresh.add_forces_at_step(st, 0, 0.0, f, t);
  const double fresh_err = rms_relative_error(f, ref_new.force_N);
  const double du_ref = ref_new.energy_J - ref_old.energy_J;
  const double dp_err_held = rms_relative_error(p_held, ref_new.dipole_Cm);
  const double dp_err_follow = rms_relative_error(p_follow, ref_new.dipole_Cm);
  std::printf("induced dipoles following a charge change: force error %.2e held, %.2e followed within 1.5 D, "
              "%.2e within 3 D, %.2e with their far fields, %.2e fresh; torque %.2e / %.2e / %.2e; dipoles %.2e held, %.2e followed; "
              "dU %.4e held, %.4e followed, %.4e direct\n",
              held[0], follow[0], all[0], far[0], fresh_err, held[1], follow[1], all[1], dp_err_held, dp_err_follow,
              du_held, du_follow, du_ref);
  EXPECT_LT(follow[0], 0.2 * held[0]);
  // Measured: 3.6e-2 against 5.1e-1; following the whole near zone (3 D̄)
  // gives no better (3.8e-2): what remains is the secondary dipoles.
  EXPECT_LT(all[0], 0.2 * held[0]);
  // The far fields of Δp (far_dipole_updates) follow more of the change.
  EXPECT_LT(far[0], follow[0]);
  EXPECT_EQ(du_far, du_follow);
  EXPECT_LT(dp_err_follow, 0.3 * dp_err_held);
  EXPECT_LT(std::abs(du_follow - du_ref), 0.2 * std::abs(du_held - du_ref));
}

TEST(Electrostatics, NearFarMeasuresItsErrorWhenTheBedsChargeHasGrownByTheFactor) {
  // Checks far apart in time, refreshes every 8 steps: the first measurement
  // comes one far interval after the start; then none until the bed's Σ|q|
  // has grown by error_check_charge_factor (here the charges are scaled by
  // 2.5 at step 30: a measurement at the refresh of step 32), and none at all
  // with the factor 0. The history keeps one row per measurement with the
  // Σ|q| it saw.
  Simulation& base = agitated_snapshot();
  const GrainState s0 = base.state();
  DemConfig c = base.config();
  c.electrostatics.method = ElectrostaticsMethod::kNearFar;
  c.electrostatics.far_interval_steps = c.electrostatics.max_far_interval_steps = 8;
  c.electrostatics.near_interval_steps = 4;
  c.electrostatics.error_check_interval_s = 1e9;
  c.electrostatics.tolerance = 0.5;  // no adaptation: the schedule alone is tested
  const ElectrostaticsModel m = make_electrostatics_model(c, s0, base.radius_mean_m());
  auto run = [&](double factor) {
    DemConfig ci = c;
    ci.electrostatics.error_check_charge_factor = factor;
    ElectrostaticsTerm term(ci, m, base.radius_mean_m(), base.dt_s());
    GrainState st = s0;
    std::vector<Vec3> f(st.size()), t(st.size());
    std::vector<std::int64_t> checks;
    for (std::uint64_t k = 0; k <= 40; ++k) {
      if (k == 30)
        for (auto& q : st.charges_C)
          for (double& v : q) v *= 2.5;
      term.add_forces_at_step(st, k, 0.0, f, t);
      checks.push_back(term.error_checks());
    }
    const auto h = term.check_history();
    EXPECT_EQ(h.size(), kCheckColumns * static_cast<std::size_t>(term.error_checks()));
    // The last measurement saw the scaled charges (factor > 0) or the first ones.
    double sq = 0;
    for (const auto& q : (factor > 0 ? st : s0).charges_C)
      for (double v : q) sq += std::abs(v);
    if (!h.empty()) {
      EXPECT_DOUBLE_EQ(h[h.size() - kCheckColumns + kCheckSumAbsCharge], sq);
    }
    return checks;
  };
  const auto on = run(1.0), off = run(0.0);
  EXPECT_EQ(on[7], 0);
  EXPECT_EQ(on[8], 1);
  EXPECT_EQ(on[31], 1);
  EXPECT_EQ(on[32], 2);
  EXPECT_EQ(on[40], 2);
  EXPECT_EQ(off[8], 1);
  EXPECT_EQ(off[40], 1);
}

namespace {
// near_far with its far cache (and with near_too its near zone) evaluated at
// the first step only: no interval, displacement limit or error measurement
// comes within reach, so later steps see them as aged.
// Grain i moved on uniformly for tau: centre by v tau, turned by w tau.
void move_uniformly(GrainState& s, std::size_t i, const Vec3& v, const Vec3& w, double tau) {
  s.position_m[i] = s.position_m[i] + tau * v;
  s.orientation[i] = axis_angle(w * (1.0 / norm(w)), norm(w) * tau) * s.orientation[i];
}
// A term evaluated at step 0 on s, then `age` steps (of dt) later on s as
// `move(s, tau)` leaves it: the forces and torques applied there (s is left
// moved).
struct Replayed {
  std::unique_ptr<ElectrostaticsTerm> term;
  std::vector<Vec3> f, t;
};
template <class Move>
Replayed evaluate_then_replay(const DemConfig& c, const ElectrostaticsModel& m, double r, double dt, GrainState& s,
                              int age, Move&& move) {
  Replayed out{std::make_unique<ElectrostaticsTerm>(c, m, r, dt), std::vector<Vec3>(s.size()),
               std::vector<Vec3>(s.size())};
  out.term->add_forces_at_step(s, 0, 0.0, out.f, out.t);
  const double tau = age * dt;
  move(s, tau);
  out.f.assign(s.size(), Vec3{});
  out.t.assign(s.size(), Vec3{});
  out.term->add_forces_at_step(s, static_cast<std::uint64_t>(age), tau, out.f, out.t);
  return out;
}
void hold_after_first_step(ElectrostaticsOptions& e, bool near_too) {
  e.method = ElectrostaticsMethod::kNearFar;
  e.far_interval_steps = e.max_far_interval_steps = 1 << 20;
  e.near_interval_steps = near_too ? 1 << 20 : 1;
  e.far_max_displacement_rel = 1e9;
  e.error_check_interval_s = 1e9;
  e.error_check_charge_factor = 0;
}
}  // namespace

TEST(Electrostatics, NearFarFarCacheRateFollowsMovingSourcesToSecondOrder) {
  // A charged source grain moving and spinning (v, ω fixed: no forces act in
  // this replay) beyond the near zone of a charged target at rest, in a box
  // so large that the copies hardly matter. The far cache is refreshed once
  // (step 0); later evaluations see it aged by the source's motion only. Held
  // (far_rate off) the force on the target errs by O(τ): doubling the age
  // doubles the error; with its rate the error is O(τ²): doubling the age
  // quadruples it, and it is far smaller. Both against the direct sum at the
  // moved state.
  const double r = 0.00075, L = 0.2, dt = 1e-5;
  const Vec3 v{0.9, -0.5, 0.4}, omega{300.0, -800.0, 500.0};
  auto error = [&](bool rate, int age) {
    DemConfig c = Scene({Grain({0.1, 0.1, 0.01}, v, r), Grain(Vec3{0.1, 0.1, 0.01} + Vec3{0.008, 0.004, 0.008}, {}, r)},
                        L);
    c.charging.chi_e = 0.0;
    c.charging.softening_rel = 0.0;
    c.grains[0].charges_pC = {3, -1, 2, 0.5, -2, 1};
    c.grains[1].charges_pC = {1, 0.2, -1, 0.7, 0.3, 0.9};
    hold_after_first_step(c.electrostatics, false);
    c.electrostatics.far_theta = 0.01;
    c.electrostatics.far_rate = rate;
    GrainState s = state_of(c);
    s.velocity_m_s[0] = v;
    s.angular_velocity_rad_s[0] = omega;
    s.orientation[0] = axis_angle(Vec3{1, 2, -2} * (1.0 / 3.0), 0.4);
    s.orientation[1] = axis_angle(Vec3{2, -1, 2} * (1.0 / 3.0), 1.1);
    const ElectrostaticsModel m = model_for(c, s);
    const Replayed rp =
        evaluate_then_replay(c, m, r, dt, s, age, [&](GrainState& st, double tau) { move_uniformly(st, 0, v, omega, tau); });
    EXPECT_EQ(rp.term->refreshes(), 1);
    const ElectrostaticsResult ref = evaluate_direct(s, m);
    return norm(rp.f[1] - ref.force_N[1]) / norm(ref.force_N[1]);
  };
  const double h1 = error(false, 20), h2 = error(false, 40), r1 = error(true, 20), r2 = error(true, 40);
  const double fresh = error(true, 0);
  std::printf("force error on the far target after 0.2 / 0.4 ms (source moved 0.22 / 0.44 mm, turned "
              "0.2 / 0.4 rad): held %.2e / %.2e, with the rate %.2e / %.2e; fresh %.2e\n",
              h1, h2, r1, r2, fresh);
  EXPECT_GT(h1, 1e-2);               // the motion matters at this age
  EXPECT_NEAR(h2 / h1, 2.0, 0.3);    // O(τ)
  EXPECT_NEAR(r2 / r1, 4.0, 0.8);    // O(τ²)
  EXPECT_LT(r1, 0.1 * h1);
  EXPECT_LT(fresh, 0.2 * r1);        // the expansion itself is not what is measured
}

TEST(Electrostatics, NearFarFarCacheFollowsANearestImageFlip) {
  // Two charged grains whose x separation crosses half the box length between
  // refreshes: the 3 × 3 sum's window jumps by one box length (the copies at
  // one end leave, copies at the other enter) and the direct sum jumps with
  // it. The far cache is made at step 0 only; 12 steps later the source has
  // moved 0.12 mm across L/2. With far_image_flips the term follows the jump
  // (error against the direct sum there as small as for a move that flips
  // nothing); without, it keeps the old window and errs by the jump.
  const double r = 0.00075, L = 0.012, dt = 1e-5;
  const Vec3 v{1.0, 0.0, 0.0};
  auto error = [&](bool flips, double chi_e, double start_gap) {
    const Vec3 x0{0.001, 0.003, 0.01};
    DemConfig c = Scene({Grain(x0, {}, r), Grain(x0 + Vec3{0.5 * L - start_gap, 0.002, 0.001}, v, r)}, L);
    c.charging.chi_e = chi_e;
    c.charging.softening_rel = 0.0;
    c.grains[0].charges_pC = {3, -1, 2, 0.5, -2, 1};
    c.grains[1].charges_pC = {1, 0.2, -1, 0.7, 0.3, 0.9};
    hold_after_first_step(c.electrostatics, false);
    c.electrostatics.far_max_displacement_rel = 0.5;  // 0.375 mm: the move stays below it
    c.electrostatics.far_image_flips = flips;  // off by default
    GrainState s = state_of(c);
    s.velocity_m_s[1] = v;
    const ElectrostaticsModel m = model_for(c, s);
    const Replayed rp =
        evaluate_then_replay(c, m, r, dt, s, 12, [&](GrainState& st, double tau) { move_uniformly(st, 1, v, Vec3{0.0, 0.0, 1.0}, tau); });
    EXPECT_EQ(rp.term->refreshes(), 1);
    const ElectrostaticsResult ref = evaluate_direct(s, m);
    return std::max(norm(rp.f[0] - ref.force_N[0]) / norm(ref.force_N[0]),
                    norm(rp.f[1] - ref.force_N[1]) / norm(ref.force_N[1]));
  };
  for (const double chi : {0.0, 1.0}) {
    const double with = error(true, chi, 6e-5), without = error(false, chi, 6e-5);
    const double no_flip = error(true, chi, 3e-4);  // the same move, ending 0.18 mm short of L/2
    std::printf("chi_e %.0f: force error after a flip %.2e followed, %.2e not; the same move without a flip %.2e\n",
                chi, with, without, no_flip);
    EXPECT_GT(without, 1e-2) << "the flip must matter in this scene";
    EXPECT_LT(with, 0.05 * without);
    EXPECT_LT(with, 3.0 * no_flip + 1e-6);
  }
}

namespace {
// Two charged grains 1.1 D̄ apart (an inner pair at near_inner_rel 1.25),
// moving and spinning uniformly (no forces act in this replay), in a box so
// large that the copies hardly matter. The near zone is evaluated at step 0
// only (hold_after_first_step; `setup` may give it an interval), then the
// term is applied `age` steps later at the moved state: RMS relative errors
// of force and torque, and the energy's relative error, against the direct
// sum there.
struct PairErrors {
  double f, t, u;
};
template <class Setup>
PairErrors moving_pair_errors(double chi_e, int age, Setup&& setup) {
  const double r = 0.00075, L = 0.2, dt = 1e-5;
  const Vec3 v[2] = {{0.2, -0.1, 0.3}, {-0.3, 0.2, -0.1}}, w[2] = {{900.0, -400.0, 200.0}, {-300.0, 700.0, 500.0}};
  const Vec3 x0{0.1, 0.1, 0.01}, x1 = x0 + 0.0011 * Vec3{2, 1, 2} * (1.0 / 3.0) * 1.5;
  DemConfig c = Scene({Grain(x0, v[0], r), Grain(x1, v[1], r)}, L);
  c.charging.chi_e = chi_e;
  c.grains[0].charges_pC = {3, -1, 2, 0.5, -2, 1};
  c.grains[1].charges_pC = {-1, 0.2, -1, 0.7, 0.3, -0.9};
  hold_after_first_step(c.electrostatics, true);
  setup(c.electrostatics);
  GrainState s = state_of(c);
  for (std::size_t i = 0; i < 2; ++i) {
    s.velocity_m_s[i] = v[i];
    s.angular_velocity_rad_s[i] = w[i];
  }
  s.orientation[0] = axis_angle(Vec3{1, 2, -2} * (1.0 / 3.0), 0.4);
  s.orientation[1] = axis_angle(Vec3{2, -1, 2} * (1.0 / 3.0), 1.1);
  const ElectrostaticsModel m = model_for(c, s);
  const Replayed rp = evaluate_then_replay(c, m, r, dt, s, age, [&](GrainState& st, double tau) {
    for (std::size_t i = 0; i < 2; ++i) move_uniformly(st, i, v[i], w[i], tau);
  });
  EXPECT_EQ(rp.term->refreshes(), 1);
  const ElectrostaticsResult ref = evaluate_direct(s, m);
  return PairErrors{rms_relative_error(rp.f, ref.force_N), rms_relative_error(rp.t, ref.torque_Nm),
                    std::abs(rp.term->energy(s) - ref.energy_J) / std::abs(ref.energy_J)};
}
}  // namespace

TEST(Electrostatics, NearFarInnerZoneFollowsTheMotionOfTouchingGrains) {
  // The moving pair with χe = 0 (no induced dipoles). Held, the forces err
  // by the pair's motion; with the inner zone the pair's charge–charge
  // forces (all there is here) are those of the moved grains, so the error
  // falls to the copies' (far, unchanged) share.
  auto inner_zone = [](double inner) {
    return [inner](ElectrostaticsOptions& e) {
      e.near_inner_rel = inner;
      e.near_rate = false;
    };
  };
  const PairErrors held = moving_pair_errors(0.0, 20, inner_zone(0.0)),
                   inner = moving_pair_errors(0.0, 20, inner_zone(1.25));
  std::printf("touching pair after 0.2 ms (moved ~0.07 mm, turned ~0.2 rad): force error held %.2e, "
              "with the inner zone %.2e; torque error %.2e / %.2e\n", held.f, inner.f, held.t, inner.t);
  EXPECT_GT(held.f, 1e-2);  // the motion matters at this age
  EXPECT_LT(inner.f, 1e-5 * held.f);  // what is left: the copies 0.2 m away
  EXPECT_LT(inner.t, 1e-5 * held.t);
}

TEST(Electrostatics, NearFarHeldForcesRateFollowsTheGrainsMotionToSecondOrder) {
  // The moving pair with χe = 1 (induced dipoles included). Held, the
  // forces err by O(τ). With near_rate the rate comes from a second
  // evaluation half the near interval N ahead (δ = N/2): linear
  // extrapolation through it errs by O(τ (δ − τ)), so at τ = δ/2 the error
  // falls as δ² (halving N quarters it), and at τ = δ it is the fresh
  // evaluation's (the motion is uniform, so the predicted state is the
  // state).
  auto held_rate = [](bool rate, int interval) {
    return [rate, interval](ElectrostaticsOptions& e) {
      e.near_interval_steps = interval;
      e.near_rate = rate;
    };
  };
  const PairErrors h1 = moving_pair_errors(1.0, 5, held_rate(false, 40)),
                   h2 = moving_pair_errors(1.0, 10, held_rate(false, 40));
  const PairErrors half20 = moving_pair_errors(1.0, 5, held_rate(true, 20)),
                   half40 = moving_pair_errors(1.0, 10, held_rate(true, 40)),
                   at40 = moving_pair_errors(1.0, 20, held_rate(true, 40));
  std::printf("touching pair, chi_e = 1: force error held after 5 / 10 steps %.2e / %.2e; with the rate at "
              "half its step (N = 20 / 40) %.2e / %.2e, at its step (N = 40, 20 steps) %.2e; torque held after "
              "5 steps %.2e, rate (N = 20) %.2e, at its step %.2e; energy held %.2e, rate at its step %.2e\n",
              h1.f, h2.f, half20.f, half40.f, at40.f, h1.t, half20.t, at40.t, h2.u, at40.u);
  EXPECT_GT(h1.f, 1e-2);                  // the motion matters at this age
  EXPECT_NEAR(h2.f / h1.f, 2.0, 0.3);     // held: O(τ)
  EXPECT_NEAR(half40.f / half20.f, 4.0, 0.8);  // rate: O(δ²) at τ = δ/2
  EXPECT_LT(half20.f, 0.1 * h1.f);        // same age, 5 steps (the pair turned ~0.05 rad)
  EXPECT_LT(half20.t, 0.1 * h1.t);
  EXPECT_LT(at40.f, 1e-6);                // the predicted state reproduced
  EXPECT_LT(at40.t, 1e-6);
  EXPECT_LT(at40.u, 1e-6);
  EXPECT_GT(h2.u, 1e3 * at40.u);
}

TEST(Electrostatics, NearFarAdaptsEachIntervalByItsOwnMeasuredError) {
  // The agitated snapshot replayed with the far cache carrying its rate and
  // the near zone held for 32 steps (without its rate, near_rate = false):
  // at the first measurement the held forces err far more than the near
  // zone evaluated fresh over the far cache (h > 2 f; with the rate they
  // err hardly more, 1.19e-2 against 1.15e-2). With a tolerance between them the rule of
  // adapt_intervals_apart moves only the interval at fault: over the
  // tolerance (2 f < tol < h) the near interval halves and the far one
  // stays; within it (h < tol, f < tol / 4) the far interval doubles and
  // the near one stays, unless far_widen_rel puts the threshold below f. The joint rule halves both in the first case.
  Simulation& base = agitated_snapshot();
  auto first_check = [&](double tol, bool apart, double widen = 0.25) {
    DemConfig c = base.config();
    c.electrostatics.method = ElectrostaticsMethod::kNearFar;
    c.electrostatics.tolerance = tol;
    c.electrostatics.far_interval_steps = 32;
    c.electrostatics.near_interval_steps = 32;
    c.electrostatics.error_check_interval_s = 32 * base.dt_s();
    c.electrostatics.error_check_charge_factor = 0;
    c.electrostatics.adapt_intervals_apart = apart;
    c.electrostatics.near_rate = false;
    c.electrostatics.far_widen_rel = widen;
    ElectrostaticsTerm term(c, make_electrostatics_model(c, base.state(), base.radius_mean_m()),
                            base.radius_mean_m(), base.dt_s());
    std::unique_ptr<Simulation> simp = continued(base, c);
    Simulation& sim = *simp;
    std::vector<Vec3> f(sim.state().size()), t(sim.state().size());
    for (int k = 0; k < 40 && term.error_checks() == 0; ++k) {
      sim.step_forward();
      term.add_forces_at_step(sim.state(), sim.step(), sim.time_s(), f, t);
    }
    EXPECT_EQ(term.error_checks(), 1);
    const auto h = term.check_history();
    return std::array<double, 4>{h[kCheckBeforeFreshNear], h[kCheckBeforeHeld], h[kCheckFarInterval],
                                 h[kCheckNearInterval]};
  };
  const auto m = first_check(0.9, true);
  const double fr = m[0], held = m[1];
  std::printf("first measurement: near fresh over the far cache %.2e, held forces %.2e\n", fr, held);
  ASSERT_GT(held, 2.5 * fr);
  const double over = 0.5 * (2.0 * fr + held);  // 2 f < tol < h
  const auto a = first_check(over, true);
  EXPECT_EQ(a[0], fr);  // the same replay measures the same
  EXPECT_EQ(a[2], 32.0);
  EXPECT_EQ(a[3], 16.0);
  const auto j = first_check(over, false);
  EXPECT_EQ(j[2], 16.0);
  EXPECT_EQ(j[3], 16.0);
  const double within = std::max(1.01 * held, 4.01 * fr);  // h < tol ≤ 2 h, f < tol / 4
  ASSERT_LT(within, 2.0 * held);
  const auto b = first_check(within, true);
  EXPECT_EQ(b[2], 64.0);
  EXPECT_EQ(b[3], 32.0);
  // far_widen_rel sets that threshold: below f / tol the far interval stays.
  const auto w = first_check(within, true, 0.9 * fr / within);
  EXPECT_EQ(w[0], fr);
  EXPECT_EQ(w[2], 32.0);
  EXPECT_EQ(w[3], 32.0);
}
