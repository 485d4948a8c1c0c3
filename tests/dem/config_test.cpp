// Config parsing: docs/contract.md keys accepted exactly, both box readings, and
// bad input (negative radius, restitution > 1, dt too large, unknown keys)
// refused with one clear InputError line.
#include <gtest/gtest.h>

#include <cmath>

#include "selfcharge/core/error.hpp"
#include "selfcharge/dem/config.hpp"
#include "selfcharge/dem/run.hpp"
#include "selfcharge/dem/simulation.hpp"

using namespace selfcharge;
using namespace selfcharge::dem;

namespace {
std::string ErrorOf(const std::string& toml) {
  try {
    DemConfig c = parse_dem_config(toml, "t.toml");
    Simulation sim(c);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(DemConfig, AcceptsEveryContractKeyWithItsMeaning) {
  const DemConfig c = parse_dem_config(R"(
[box]
lx_m = 0.012
ly_m = 0.013
bottom_wall = false
[run]
settle = false
kick = false
t_end_s = 2.5
gravity_m_s2 = [0.0, 0.0, -1.62]
seed = 7
[bed]
grains = 500
radius_mean_m = 0.0005
radius_sd_rel = 0.05
density_kg_m3 = 140.0
[charging]
chi_e = 0.6
eta = 0.2
[[grain]]
position_m   = [0.0075, 0.0075, 0.0030]
velocity_m_s = [0.0, 0.0, -0.10]
radius_m     = 0.00075
charges_pC   = [1, -1, 0, 0, 0.5, 0]
[[grain]]
position_m   = [0.0075, 0.0075, 0.0060]
)", "contract.toml");
  EXPECT_EQ(c.box.reading, BoxReading::kExplicit);
  EXPECT_DOUBLE_EQ(c.box.lx_m, 0.012);
  EXPECT_DOUBLE_EQ(c.box.ly_m, 0.013);
  EXPECT_FALSE(c.box.bottom_wall);
  EXPECT_FALSE(c.run.settle);
  EXPECT_FALSE(c.run.kick);
  EXPECT_DOUBLE_EQ(c.run.t_end_s, 2.5);
  EXPECT_DOUBLE_EQ(c.run.gravity_m_s2.z, -1.62);
  EXPECT_EQ(c.run.seed, 7u);
  EXPECT_EQ(c.bed.grains, 500);
  EXPECT_DOUBLE_EQ(c.bed.radius_mean_m, 0.0005);
  EXPECT_DOUBLE_EQ(c.bed.radius_sd_rel, 0.05);
  EXPECT_DOUBLE_EQ(c.bed.density_kg_m3, 140.0);
  EXPECT_DOUBLE_EQ(c.charging.chi_e, 0.6);
  EXPECT_DOUBLE_EQ(c.charging.eta, 0.2);
  ASSERT_EQ(c.grains.size(), 2u);
  EXPECT_DOUBLE_EQ(c.grains[0].velocity_m_s.z, -0.10);
  EXPECT_DOUBLE_EQ(c.grains[0].charges_pC[4], 0.5);
  EXPECT_DOUBLE_EQ(c.grains[1].radius_m, 0.0005) << "a scene grain defaults to [bed] radius_mean_m";
  // Charges are carried in coulombs.
  Simulation sim(c);
  EXPECT_DOUBLE_EQ(sim.state().charges_C[0][0], 1e-12);
}

TEST(DemConfig, DefaultsAreThePapersValues) {
  const DemConfig c = parse_dem_config("", "empty.toml");
  EXPECT_EQ(c.bed.grains, 1000);
  EXPECT_DOUBLE_EQ(c.bed.radius_mean_m, 0.00075);
  EXPECT_DOUBLE_EQ(c.bed.radius_sd_rel, 0.10);
  EXPECT_DOUBLE_EQ(c.bed.density_kg_m3, 2400.0);
  EXPECT_NEAR(c.contact.restitution(), 0.935, 5e-4);
  EXPECT_DOUBLE_EQ(c.contact.friction, 0.4);
  EXPECT_DOUBLE_EQ(c.run.settle_max_s, 5.0);
  EXPECT_DOUBLE_EQ(c.run.kick_factor, 2.7);
  EXPECT_EQ(c.box.reading, BoxReading::kDiameters);
  EXPECT_DOUBLE_EQ(c.box.lx_m, 0.015);  // 10 D̄
}

TEST(DemConfig, BoxReadingsAreNamedOptions) {
  EXPECT_DOUBLE_EQ(parse_dem_config("[box]\nreading = \"radii_literal\"\n").box.lx_m, 0.0075);
  EXPECT_DOUBLE_EQ(parse_dem_config("[box]\nreading = \"diameters\"\n[bed]\nradius_mean_m = 0.001\n").box.ly_m, 0.02);
  EXPECT_NE(ErrorOf("[box]\nreading = \"furlongs\"\n").find("reading"), std::string::npos);
  EXPECT_NE(ErrorOf("[box]\nreading = \"diameters\"\nlx_m = 0.01\n").find("cannot be combined"),
            std::string::npos);
}

TEST(DemConfig, NegativeRadiusIsRefused) {
  const std::string e = ErrorOf("[[grain]]\nposition_m = [0.005, 0.005, 0.002]\nradius_m = -0.001\n");
  EXPECT_NE(e.find("radius_m must be > 0"), std::string::npos) << e;
  EXPECT_NE(ErrorOf("[bed]\nradius_mean_m = -1e-3\n").find("radius_mean_m"), std::string::npos);
}

TEST(DemConfig, StiffnessesImplyingRestitutionAboveOneAreRefused) {
  const std::string e = ErrorOf("[contact]\nk_load_N_m = 90.0\nk_unload_N_m = 80.0\n");
  EXPECT_NE(e.find("restitution"), std::string::npos) << e;
  EXPECT_NE(e.find("> 1"), std::string::npos) << e;
}

TEST(DemConfig, TimeStepTooLargeForACollisionIsRefused) {
  const std::string e = ErrorOf("[run]\ndt_s = 5e-5\n");  // the paper's "50 msec" read as 50 µs
  EXPECT_NE(e.find("dt_s"), std::string::npos) << e;
  EXPECT_NE(e.find("too large"), std::string::npos) << e;
}

TEST(DemConfig, UnknownKeysAndSectionsAreRefusedByName) {
  EXPECT_NE(ErrorOf("[run]\nt_end = 3.0\n").find("unknown key [run] t_end"), std::string::npos);
  EXPECT_NE(ErrorOf("[bedd]\ngrains = 3\n").find("bedd"), std::string::npos);
  EXPECT_NE(ErrorOf("[[grain]]\nposition_m = [0.005, 0.005, 0.002]\ncharge_pC = [0,0,0,0,0,0]\n")
                .find("charge_pC"),
            std::string::npos);
  EXPECT_NE(ErrorOf("[run]\nt_end_s = \"ten\"\n").find("must be a number"), std::string::npos);
  EXPECT_NE(ErrorOf("[run]\nt_end_s = \n").find("TOML syntax error"), std::string::npos);
  EXPECT_NE(ErrorOf("[run]\ngravity_m_s2 = [0, -9.81]\n").find("array of 3"), std::string::npos);
}

TEST(DemConfig, ElectrostaticsOptionsOutOfRangeOrExcludingEachOtherAreRefusedByName) {
  // near_rate follows the grains' motion between near evaluations, as the
  // extrapolation and the inner zone each do in part: only one at a time.
  const std::string a = ErrorOf("[electrostatics]\nnear_rate = true\nnear_extrapolate = true\n");
  EXPECT_NE(a.find("electrostatics.near_rate and electrostatics.near_extrapolate"), std::string::npos) << a;
  const std::string b = ErrorOf("[electrostatics]\nnear_rate = true\nnear_inner_rel = 1.25\n");
  EXPECT_NE(b.find("electrostatics.near_rate needs electrostatics.near_inner_rel = 0"), std::string::npos) << b;
  EXPECT_NE(ErrorOf("[electrostatics]\nnear_rate = 1\n").find("near_rate"), std::string::npos);
  EXPECT_EQ(ErrorOf("[electrostatics]\nnear_rate = true\n"), "");
  for (const char* bad : {"0", "-0.5", "1.5"}) {
    const std::string e = ErrorOf(std::string("[electrostatics]\nfar_widen_rel = ") + bad + "\n");
    EXPECT_NE(e.find("electrostatics.far_widen_rel must be in (0, 1]"), std::string::npos) << bad << ": " << e;
  }
  EXPECT_NE(ErrorOf("[electrostatics]\nfar_widen_rel = nan\n").find("far_widen_rel must be finite"), std::string::npos);
  for (const char* key : {"far_rate_theta_rel", "far_dipole_theta_rel"}) {
    for (const char* bad : {"0", "-1", "10.5"}) {
      const std::string e = ErrorOf(std::string("[electrostatics]\n") + key + " = " + bad + "\n");
      EXPECT_NE(e.find(std::string("electrostatics.") + key + " must be in (0, 10]"), std::string::npos)
          << key << " = " << bad << ": " << e;
    }
    EXPECT_EQ(ErrorOf(std::string("[electrostatics]\n") + key + " = 1.0\n"), "") << key;
  }
}

TEST(DemConfig, ExplicitBoxTooSmallForTheGrainsIsRefused) {
  const std::string e = ErrorOf("[box]\nlx_m = 0.003\n[[grain]]\nposition_m = [0.001, 0.001, 0.002]\n");
  EXPECT_NE(e.find("too small"), std::string::npos) << e;
}

// A resume may change [run] t_end_s and overlap_guard_rel only
// (kResumableKeys): the fingerprint without them is equal for configs that
// differ there — a value, a comment on that line, the line added or removed —
// and differs for any other change, while the full-text fingerprint sees
// every change.
TEST(DemConfig, ResumeFingerprintIgnoresExactlyTheResumableOptions) {
  const std::string head = "[bed]\ngrains = 30\n[run]\nsettle = false\n";
  auto fp = [](const std::string& text) {
    const DemConfig c = parse_dem_config(text, "t.toml");
    return std::pair{config_fingerprint(c), config_resume_fingerprint(c)};
  };
  const auto base = fp(head + "t_end_s = 1.0   # one second\nkick_factor = 2.7\n");
  for (const std::string& same :
       {head + "t_end_s = 20.0  # longer, another comment\nkick_factor = 2.7\n",
        head + "kick_factor = 2.7\n",
        head + "t_end_s = 1.0\noverlap_guard_rel = 0.4\nkick_factor = 2.7\n",
        head + "overlap_guard_rel = 0.35 # wider\nt_end_s = 3\nkick_factor = 2.7\n"}) {
    const auto f = fp(same);
    EXPECT_NE(f.first, base.first) << same;
    EXPECT_EQ(f.second, base.second) << same;
  }
  for (const std::string& other :
       {head + "t_end_s = 1.0   # one second\nkick_factor = 2.8\n",
        head + "t_end_s = 1.0   # one second\nkick_factor = 2.7\nseed = 2\n",
        head + "t_end_s = 1.0   # one second\nkick_factor = 2.7\n[contact]\nfriction = 0.3\n",
        head + "t_end_s = 1.0; kick_factor = 2.7\n"}) {
    std::string err;
    DemConfig c;
    try {
      c = parse_dem_config(other, "t.toml");
    } catch (const InputError&) {
      continue;  // not TOML (the last one): nothing to resume with
    }
    EXPECT_NE(config_resume_fingerprint(c), base.second) << other;
  }
  // A key of the same name in another section is not resumable.
  const auto a = fp(head + "[output]\nsample_interval_s = 1e-3\n");
  const auto b = fp(head + "[output]\nsample_interval_s = 2e-3\n");
  EXPECT_NE(a.second, b.second);
  // Appended text (a sweep point's tag) is part of both fingerprints.
  DemConfig c = parse_dem_config(head + "t_end_s = 1.0   # one second\nkick_factor = 2.7\n", "t.toml");
  c.source_text += "\n# point 3\n";
  EXPECT_NE(config_resume_fingerprint(c), base.second);
}
