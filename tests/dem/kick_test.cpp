// The bottom wall's kick readings (config.hpp KickMode, docs/dem.md Kick rule)
// against their formulas: a single grain thrown at the floor without gravity,
// so the Walton–Braun rebound is exactly e·|v_in| with e = sqrt(k_l/k_u)
// (contact_test measures it to 7e-6), then the kick:
//   max_on_release  v_out = max(e|v_in|, V)
//   additive        v_out = e|v_in| + V
//   quadrature      v_out = sqrt((e v_in)² + V²)   (energy per kick ½ m V²)
// Both ways of getting e·|v_in| (the contact's measured outgoing speed, and
// the Walton–Braun law from the contact's δ_max) must agree here. Then the
// rule for grains in lasting floor contact (one kick when kicks start), and
// the damped settling phase against the undamped one.
#include <gtest/gtest.h>

#include <cmath>

#include "dem_test_util.hpp"
#include "selfcharge/core/constants.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/dem/run.hpp"
#include "selfcharge/dem/simulation.hpp"

using namespace selfcharge;
using namespace selfcharge::dem;
using namespace selfcharge::dem::testing;

namespace {

constexpr double kR = 0.00075;
constexpr double kV = 0.3275;  // the paper's V = 2.7 sqrt(2 g R̄) for R̄ = 0.75 mm, given explicitly

struct Bounce {
  double v_out = 0;    // upward speed after the collision and the kick
  double e_in = 0;     // kinetic energy before the impact (J)
  double e_out = 0;    // after
  std::int64_t kicks = 0;
};

// A grain thrown at the floor at v_in (< 0) without gravity; runs until it has
// left the floor and flown 0.2 mm.
Bounce throw_at_floor(KickMode mode, KickRestitution restitution, double v_in) {
  DemConfig c = Scene({Grain({0.006, 0.006, kR + 1e-5}, {0, 0, v_in}, kR)});
  c.box.bottom_wall = true;
  c.contact.friction = 0.0;
  c.run.kick_mode = mode;
  c.run.kick_restitution = restitution;
  c.run.kick_speed_m_s = kV;
  Simulation sim(c);
  sim.set_kicks_enabled(true);
  Bounce b;
  b.e_in = sim.kinetic_energy();
  for (int k = 0; k < 100000; ++k) {
    sim.step_forward();
    b.kicks += sim.stats().kicks;
    if (sim.total_wall_contacts() > 0 && sim.contacts().empty() &&
        sim.state().position_m[0].z > kR + 2e-4)
      break;
  }
  b.v_out = sim.state().velocity_m_s[0].z;
  b.e_out = sim.kinetic_energy();
  return b;
}

double e_wb() { return std::sqrt(70.0 / 80.0); }
double grain_mass() { return 2400.0 * 4.0 / 3.0 * constants::pi * kR * kR * kR; }

}  // namespace

TEST(DemKickReadings, KickedSpeedFollowsEachReadingsFormula) {
  EXPECT_DOUBLE_EQ(kicked_speed(KickMode::kSetOnTouch, 0.1, kV), kV);
  EXPECT_DOUBLE_EQ(kicked_speed(KickMode::kMaxOnRelease, 0.5, kV), 0.5);
  EXPECT_DOUBLE_EQ(kicked_speed(KickMode::kAdditive, 0.1, kV), 0.1 + kV);
  EXPECT_DOUBLE_EQ(kicked_speed(KickMode::kQuadrature, 0.3, 0.4), 0.5);
}

TEST(DemKickReadings, SingleGrainLeavesTheFloorAtTheFormulasSpeed) {
  const double e = e_wb();
  for (KickRestitution rest : {KickRestitution::kContact, KickRestitution::kWaltonBraun}) {
    for (double vin : {0.1, 0.5}) {  // rebound below and above V
      const double u = e * vin;
      struct Case {
        KickMode mode;
        double expected;
      } cases[] = {{KickMode::kMaxOnRelease, std::max(u, kV)},
                   {KickMode::kAdditive, u + kV},
                   {KickMode::kQuadrature, std::sqrt(u * u + kV * kV)}};
      for (const Case& cs : cases) {
        const Bounce b = throw_at_floor(cs.mode, rest, -vin);
        SCOPED_TRACE(std::string(to_string(cs.mode)) + " / " + to_string(rest) +
                     ", v_in = " + std::to_string(vin));
        EXPECT_NEAR(b.v_out, cs.expected, 1e-4 * cs.expected);
        // One collision, kicked once (max_on_release leaves a fast rebound alone).
        EXPECT_EQ(b.kicks, cs.mode == KickMode::kMaxOnRelease && u >= kV ? 0 : 1);
      }
    }
  }
}

TEST(DemKickReadings, EnergyPerKickIsHalfMVSquaredInQuadratureAndGrowsWithImpactWhenAdditive) {
  const double m = grain_mass(), e = e_wb();
  for (double vin : {0.1, 0.3, 0.6}) {
    const double rebound = e * e * 0.5 * m * vin * vin;  // what the contact alone returns
    const Bounce q = throw_at_floor(KickMode::kQuadrature, KickRestitution::kContact, -vin);
    EXPECT_NEAR(q.e_out - rebound, 0.5 * m * kV * kV, 2e-4 * 0.5 * m * kV * kV) << "v_in " << vin;
    const Bounce a = throw_at_floor(KickMode::kAdditive, KickRestitution::kContact, -vin);
    const double gain = 0.5 * m * (2 * e * vin * kV + kV * kV);  // ½m((u+V)² − u²)
    EXPECT_NEAR(a.e_out - rebound, gain, 2e-4 * gain) << "v_in " << vin;
  }
}

TEST(DemKickReadings, SetOnTouchStillLeavesWithV) {
  const Bounce b = throw_at_floor(KickMode::kSetOnTouch, KickRestitution::kContact, -0.05);
  // v_z = V from the first touching step; the one-step overlap adds < 1%.
  EXPECT_NEAR(b.v_out, kV, 0.01 * kV);
}

namespace {
// A grain resting on the floor under gravity, then kicks start.
DemConfig resting_grain(KickMode mode, bool kick_at_start) {
  DemConfig c = Scene({Grain({0.006, 0.006, kR - 8.0e-7}, {0, 0, 0}, kR)});
  c.box.bottom_wall = true;
  c.run.gravity_m_s2 = {0, 0, -9.81};
  c.run.settle = true;
  c.run.settle_max_s = 0.05;
  c.run.settle_speed_ratio = 0.0;  // the full 0.05 s
  c.run.kick = true;
  c.run.t_end_s = 0.03;
  c.run.kick_mode = mode;
  c.run.kick_speed_m_s = kV;
  c.run.kick_resting_at_start = kick_at_start;
  c.source_text = "resting grain";
  return c;
}
double apex_after_settling(const DemConfig& c) {
  DemRun run(c);
  double zmax = 0;
  while (!run.advance(64, nullptr, nullptr))
    if (run.phase() == Phase::kAgitation) zmax = std::max(zmax, run.sim().state().position_m[0].z);
  return zmax - kR;
}
}  // namespace

TEST(DemKickReadings, AGrainRestingOnTheFloorGetsOneKickWhenKicksStart) {
  // From rest u = 0: every release reading leaves with V once (the start kick
  // is the resting contact's release: no second kick as it opens), so 30 ms
  // later, still rising (the apex is at V/g = 33 ms), it is V t − g t²/2
  // above its resting height. A double kick would put it at 9–15 mm.
  const double h = kV * kV / (2 * 9.81);  // 5.5 mm
  const double rise_30ms = kV * 0.03 - 0.5 * 9.81 * 0.03 * 0.03;  // 5.4 mm: still rising
  for (KickMode mode : {KickMode::kMaxOnRelease, KickMode::kAdditive, KickMode::kQuadrature}) {
    EXPECT_NEAR(apex_after_settling(resting_grain(mode, true)), rise_30ms, 0.02 * h) << to_string(mode);
    EXPECT_LT(apex_after_settling(resting_grain(mode, false)), 1e-6)
        << to_string(mode) << ": without the start kick a resting grain never releases";
  }
}

namespace {
// The 200-grain bed of bed_test, settling for up to 0.4 s.
SettleInfo settle_small_bed(double damping_per_s) {
  DemConfig c;
  c.bed.grains = 200;
  c.box.reading = BoxReading::kExplicit;
  c.box.lx_m = c.box.ly_m = 0.009;
  c.run.settle_max_s = 0.4;
  c.run.settle_damping_per_s = damping_per_s;
  c.run.t_end_s = 0.0;
  c.charging.chi_e = c.charging.eta = 0.0;
  c.source_text = "settling bed";
  DemRun run(c);
  EXPECT_TRUE(run.advance(0, nullptr, nullptr));
  return run.settle();
}
}  // namespace

TEST(DemSettling, DampedSettlingReachesThePapersCriterionTheUndampedOneDoesNot) {
  // Paper: settle until speeds < V/1000. Undamped, the Walton–Braun +
  // Cundall–Strack bed keeps ringing above it and the time cap ends settling.
  const SettleInfo plain = settle_small_bed(0.0);
  const SettleInfo damped = settle_small_bed(50.0);
  const double V = 2.7 * std::sqrt(2 * 9.81 * 0.00075);
  std::printf("undamped: %s at %.3f s, max speed %.3g m/s; damped (50/s): %s at %.3f s, %.3g m/s\n",
              plain.reason.c_str(), plain.end_s, plain.max_speed_m_s, damped.reason.c_str(),
              damped.end_s, damped.max_speed_m_s);
  EXPECT_EQ(plain.reason, "settle_max_s reached");
  EXPECT_GT(plain.max_speed_m_s, 1e-3 * V);
  EXPECT_EQ(damped.reason, "max speed below settle_speed_ratio * V");
  EXPECT_LT(damped.max_speed_m_s, 1e-3 * V);
  EXPECT_LT(damped.end_s, 0.4);
  // Damping changes how the bed comes to rest, not what a random packing is.
  EXPECT_GT(damped.packing_fraction, 0.52);
  EXPECT_LT(damped.packing_fraction, 0.66);
}

TEST(DemKickReadings, TomlKeysSelectTheReadingsAndBadValuesNameTheKey) {
  for (KickMode m : {KickMode::kSetOnTouch, KickMode::kMaxOnRelease, KickMode::kAdditive, KickMode::kQuadrature,
                     KickMode::kQuadratureLasting}) {
    const DemConfig c = parse_dem_config(std::string("[run]\nkick_mode = \"") + to_string(m) + "\"\n");
    EXPECT_EQ(c.run.kick_mode, m);
  }
  const DemConfig c = parse_dem_config(
      "[run]\nkick_restitution = \"walton_braun\"\nkick_resting_at_start = false\nsettle_damping_per_s = 0\n");
  EXPECT_EQ(c.run.kick_restitution, KickRestitution::kWaltonBraun);
  EXPECT_STREQ(to_string(c.run.kick_restitution), "walton_braun");
  EXPECT_FALSE(c.run.kick_resting_at_start);
  EXPECT_EQ(c.run.settle_damping_per_s, 0.0);
  auto error_of = [](const char* text) {
    try {
      parse_dem_config(text, "t.toml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of("[run]\nkick_mode = \"added\"\n").find("kick_mode"), std::string::npos);
  EXPECT_NE(error_of("[run]\nkick_restitution = \"x\"\n").find("kick_restitution"), std::string::npos);
  EXPECT_NE(error_of("[run]\nsettle_damping_per_s = -1\n").find("settle_damping_per_s"), std::string::npos);
  EXPECT_NE(error_of("[run]\nkick_resting_at_start = 1\n").find("kick_resting_at_start"), std::string::npos);
}
