// The quadrature_lasting kick reading (config.hpp KickMode::kQuadratureLasting)
// against its definition: an ordinary floor collision is kicked once at its
// release, exactly as quadrature (v_out = sqrt((e v_in)² + V²)); a grain at
// rest on the floor gets ½ m V² once (its release as it leaves is the same
// hit); a floor contact that lasts is one hit per collision duration t_c of
// that grain (π/(2ω_l) + π/(2ω_u), ω = sqrt(k/m)); and the contact's age and
// kicked flag travel through checkpoint.h5 (a killed run resumed from the
// command line writes the same result bit for bit).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>

#include "dem_test_util.hpp"
#include "selfcharge/core/constants.hpp"
#include "selfcharge/dem/contact.hpp"
#include "selfcharge/dem/run.hpp"
#include "selfcharge/dem/simulation.hpp"
#include "selfcharge/io/h5.hpp"
#include "selfcharge/io/json.hpp"

using namespace selfcharge;
using namespace selfcharge::dem;
using namespace selfcharge::dem::testing;
namespace fs = std::filesystem;

namespace {

constexpr double kR = 0.00075;
constexpr double kV = 0.3275;  // the paper's V = 2.7 sqrt(2 g R̄) for R̄ = 0.75 mm
constexpr double kG = 9.81;

double grain_mass() { return 2400.0 * 4.0 / 3.0 * constants::pi * kR * kR * kR; }

// A grain thrown at the floor at v_in (< 0) without gravity, until it has left
// the floor and flown 0.2 mm: the upward speed and the kicks.
std::pair<double, std::int64_t> bounce(KickMode mode, double v_in) {
  DemConfig c = Scene({Grain({0.006, 0.006, kR + 1e-5}, {0, 0, v_in}, kR)});
  c.box.bottom_wall = true;
  c.contact.friction = 0.0;
  c.run.kick_mode = mode;
  c.run.kick_speed_m_s = kV;
  Simulation sim(c);
  sim.set_kicks_enabled(true);
  std::int64_t kicks = 0;
  for (int k = 0; k < 100000; ++k) {
    sim.step_forward();
    kicks += sim.stats().kicks;
    if (sim.total_wall_contacts() > 0 && sim.contacts().empty() && sim.state().position_m[0].z > kR + 2e-4)
      break;
  }
  return {sim.state().velocity_m_s[0].z, kicks};
}

// A grain at rest on the floor under gravity, at its static overlap m g / k_l
// (the Walton–Braun loading branch), kicks on from the first step.
std::unique_ptr<Simulation> resting(double V) {
  const double delta = grain_mass() * kG / 70.0;
  DemConfig c = Scene({Grain({0.006, 0.006, kR - delta}, {0, 0, 0}, kR)});
  c.box.bottom_wall = true;
  c.run.gravity_m_s2 = {0, 0, -kG};
  c.run.kick_mode = KickMode::kQuadratureLasting;
  c.run.kick_speed_m_s = V;
  auto sim = std::make_unique<Simulation>(c);
  sim->set_kicks_enabled(true);
  return sim;
}

}  // namespace

TEST(DemKickLasting, AnOrdinaryCollisionIsKickedOnceAsInQuadrature) {
  const double e = std::sqrt(70.0 / 80.0);
  for (double vin : {0.1, 0.5}) {
    const auto [q, qk] = bounce(KickMode::kQuadrature, -vin);
    const auto [l, lk] = bounce(KickMode::kQuadratureLasting, -vin);
    const double expected = std::sqrt(e * e * vin * vin + kV * kV);
    EXPECT_NEAR(l, expected, 1e-4 * expected) << "v_in " << vin;
    EXPECT_EQ(l, q) << "a collision shorter than t_c is the quadrature kick, bit for bit";
    EXPECT_EQ(lk, 1);
    EXPECT_EQ(qk, 1);
  }
}

TEST(DemKickLasting, AGrainRestingOnTheFloorGetsHalfMVSquaredOnce) {
  // The grain rests in a lasting contact: after t_c of it the lasting hit
  // sends it up at V (from rest u = 0: energy ½ m V² exactly), and its
  // release as it leaves ends that hit (a second kick would make it
  // sqrt(2) V). 30 ms later, still rising (apex at V/g = 33 ms), it is
  // V t − g t²/2 above the kick point.
  auto owned = resting(kV);
  Simulation& sim = *owned;
  std::int64_t kicks = 0;
  double z_kick = -1, t_kick = 0, zmax = 0;
  while (sim.time_s() < 0.05) {
    sim.step_forward();
    kicks += sim.stats().kicks;
    if (z_kick < 0 && sim.stats().kicks > 0) {
      z_kick = sim.state().position_m[0].z;
      t_kick = sim.time_s();
      EXPECT_NEAR(0.5 * grain_mass() * sim.state().velocity_m_s[0].z * sim.state().velocity_m_s[0].z,
                  0.5 * grain_mass() * kV * kV, 1e-3 * 0.5 * grain_mass() * kV * kV);
    }
    if (z_kick >= 0 && sim.time_s() - t_kick <= 0.03) zmax = std::max(zmax, sim.state().position_m[0].z);
  }
  ASSERT_GE(z_kick, 0.0) << "the resting grain was never kicked";
  const double tc = WaltonBraunNormal::Make(70.0, 80.0).duration(grain_mass());
  EXPECT_NEAR(t_kick, tc, 2 * sim.dt_s()) << "the first hit comes one collision duration into the contact";
  EXPECT_EQ(kicks, 1);
  const double rise = kV * 0.03 - 0.5 * kG * 0.03 * 0.03;
  EXPECT_NEAR(zmax - z_kick, rise, 0.01 * rise);
}

TEST(DemKickLasting, AHeldContactIsKickedOncePerCollisionDuration) {
  // With a tiny V (1e-4 m/s) the kicked grain oscillates by V/ω ≈ 2e-8 m
  // about its static overlap of 6e-7 m: the contact never opens nor unloads,
  // so the kicks come from the age rule alone, one every ceil(t_c/dt) steps
  // counted from the first touching step. quadrature never kicks it.
  auto owned = resting(1e-4);
  Simulation& sim = *owned;
  const auto hit = static_cast<std::int64_t>(
      std::ceil(WaltonBraunNormal::Make(70.0, 80.0).duration(grain_mass()) / sim.dt_s()));
  ASSERT_GE(hit, 100);
  const std::int64_t steps = 20 * hit + hit / 2;
  std::int64_t kicks = 0, opened = 0;
  for (std::int64_t k = 0; k < steps; ++k) {
    sim.step_forward();
    kicks += sim.stats().kicks;
    opened += sim.stats().wall_contacts == 0;
  }
  EXPECT_EQ(opened, 0);
  EXPECT_EQ(kicks, steps / hit);
  EXPECT_EQ(sim.total_wall_contacts(), 1) << "one contact throughout";
}

// Named DemCli.* as the other tests that run the command-line binary (the
// sanitizer run builds the test executables only and leaves them out).
TEST(DemCli, LastingKickRunStoppedAndResumedIsBitIdentical) {
  const fs::path dir = fs::temp_directory_path() / ("selfcharge_dem_lasting" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    // 200 grains on 6 D̄ × 6 D̄, ~5 layers, settled (damped, ~0.3 s), then
    // kicked: the checkpoint 4 ms into the kicking holds wall contacts
    // partway through their t_c count (measured: 4 of them, at 100–179 of
    // ~200 steps).
    std::ofstream(dir / "bed.toml") << "[bed]\ngrains = 200\n[box]\nlx_m = 0.009\n"
                                       "[run]\nkick_mode = \"quadrature_lasting\"\nsettle_max_s = 0.4\n"
                                       "t_end_s = 0.03\n[charging]\nchi_e = 0\neta = 0\n"
                                       "[output]\nsnapshot_interval_s = 0.005\ncheckpoint_interval_s = 10\n";
  }
  const std::string bin = SELFCHARGE_BIN, cfg = (dir / "bed.toml").string();
  auto sh = [](const std::string& cmd) { return std::system((cmd + " 2>/dev/null").c_str()); };
  ASSERT_EQ(sh(bin + " -q dem --config " + cfg + " --out " + (dir / "a").string()), 0);
  const auto sa = io::read_json(dir / "a" / "summary.json");
  const auto stop = sa["settle"]["end_step"].get<long>() + std::lround(0.004 / sa["dt_s"].get<double>());
  ASSERT_EQ(sh(bin + " -q dem --config " + cfg + " --out " + (dir / "b").string() + " --max-steps " +
               std::to_string(stop)), 0);
  ASSERT_TRUE(fs::exists(dir / "b" / "checkpoint.h5"));
  {
    io::H5Reader r(dir / "b" / "checkpoint.h5");
    const auto j = r.read("/contacts/j").data, fl = r.read("/contacts/flags").data;
    int counting = 0;
    for (std::size_t k = 0; k < j.size(); ++k) counting += j[k] < 0 && (static_cast<std::int64_t>(fl[k]) >> 3) > 0;
    EXPECT_GT(counting, 0) << "no wall contact partway through its count: the test would not test the age";
  }
  ASSERT_EQ(sh(bin + " -q dem --config " + cfg + " --out " + (dir / "b").string() + " --resume"), 0);
  io::H5Reader a(dir / "a" / "dem.h5"), b(dir / "b" / "dem.h5");
  for (const char* ds : {"/particles/all/position/value", "/particles/all/velocity/value",
                         "/timeseries/kinetic_energy_J", "/timeseries/collisions"})
    EXPECT_EQ(a.read(ds).data, b.read(ds).data) << ds;
  fs::remove_all(dir);
}
