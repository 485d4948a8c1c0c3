// The compare library against independent references: hand-computed unit
// conversions, an analytic iso-line, a hand-made map whose consistent region
// is known by construction; and the sweep config reader's refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "selfcharge/compare/compare.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/pipeline/sweep.hpp"

namespace cmp = selfcharge::compare;
namespace pl = selfcharge::pipeline;

TEST(Conventions, MeasuredRateIsDividedByTwoLnTen) {
  cmp::Conventions c;  // n = 2
  // docs/design.md §7: 1.31 1/s is 0.284 decades/s of charge with n = 2.
  EXPECT_NEAR(cmp::height_rate_to_charge_log10(1.31, c), 1.31 / (2 * std::log(10.0)), 1e-15);
  EXPECT_NEAR(cmp::height_rate_to_charge_log10(1.31, c), 0.2845, 5e-4);
  c.exponent_n = 1;
  EXPECT_NEAR(cmp::charge_log10_to_height_rate(1.0, c), std::log(10.0), 1e-15);
}

TEST(Conventions, RejectsNonPositiveExponentAndTimeScale) {
  cmp::Conventions c;
  std::string e;
  c.exponent_n = 0;
  EXPECT_FALSE(c.IsValid(&e));
  EXPECT_NE(e.find("{exponent_n}"), std::string::npos);
  c = {};
  c.turing_time_scale_s = -1;
  EXPECT_FALSE(c.IsValid(&e));
}

TEST(Difference, PaperBareAndTapedPlatesDifferAtTwoSigma) {
  // Paper: 1.31 ± 0.03 and 1.40 ± 0.03 1/s: 0.09 / (0.03 √2) = 2.12 sigma.
  cmp::Measurement a, b;
  a.a_per_s = 1.31;
  a.a_stderr = 0.03;
  b.a_per_s = 1.40;
  b.a_stderr = 0.03;
  const auto d = cmp::difference(a, b, 1.96);
  EXPECT_NEAR(d.z_score, 0.09 / (0.03 * std::sqrt(2.0)), 1e-12);
  EXPECT_TRUE(d.differ);
  EXPECT_FALSE(cmp::difference(a, b, 2.5).differ);
}

TEST(IsoLine, LiesOnTheAnalyticContourOfALinearField) {
  std::vector<double> x = {0, 0.25, 0.5, 0.75, 1}, y = {0, 0.5, 1};
  std::vector<double> f;
  for (double yy : y)
    for (double xx : x) f.push_back(xx + 2 * yy);  // bilinear-exact
  const auto segs = cmp::iso_line(x, y, f, 1.3);
  ASSERT_FALSE(segs.empty());
  for (const auto& s : segs) {
    EXPECT_NEAR(s.x0 + 2 * s.y0, 1.3, 1e-12);
    EXPECT_NEAR(s.x1 + 2 * s.y1, 1.3, 1e-12);
  }
  // A level outside the field's range has no line; NaN cells are skipped.
  EXPECT_TRUE(cmp::iso_line(x, y, f, 10).empty());
  f[0] = std::nan("");
  for (const auto& s : cmp::iso_line(x, y, f, 0.2)) EXPECT_GT(s.x0 + s.y0, 0.0);
}

namespace {
// A DEM-like map: rate = eta (decades/s) at every chi_e, stderr 0.01.
cmp::RateMap hand_map() {
  cmp::RateMap m;
  m.simulator = "dem";
  m.x_name = "chi_e";
  m.y_name = "eta";
  m.time_unit = "s";
  m.x = {0, 0.5, 1};
  m.y = {0.0, 0.1, 0.2, 0.3, 0.4};
  for (double eta : m.y)
    for (double chi : m.x) {
      (void)chi;
      m.rate_log10.push_back(eta);
      m.rate_log10_stderr.push_back(0.01);
      m.done.push_back(1);
    }
  return m;
}
}  // namespace

TEST(ConsistentRegion, HandMadeMapGivesTheRowsWithinTheBand) {
  const cmp::RateMap m = hand_map();
  cmp::Conventions c;  // n = 2, z = 1.96
  // a = 0.3·2·ln10 maps to 0.3 decades/s; its interval ±0.05 1/s maps to
  // ±0.05/(2 ln10) = ±0.0109. With the points' ±0.0196 only eta = 0.3 overlaps.
  const double a = 0.3 * 2 * std::log(10.0);
  auto k = cmp::consistent_region(m, a, a - 0.05, a + 0.05, c);
  EXPECT_TRUE(k.any);
  EXPECT_EQ(k.count, 3u);
  EXPECT_DOUBLE_EQ(k.y_min, 0.3);
  EXPECT_DOUBLE_EQ(k.y_max, 0.3);
  EXPECT_DOUBLE_EQ(k.x_min, 0.0);
  EXPECT_DOUBLE_EQ(k.x_max, 1.0);
  // A wide interval (±0.5 1/s → ±0.109 decades/s) takes eta 0.2, 0.3, 0.4.
  k = cmp::consistent_region(m, a, a - 0.5, a + 0.5, c);
  EXPECT_EQ(k.count, 9u);
  EXPECT_DOUBLE_EQ(k.y_min, 0.2);
  // Between two rows, beyond the points' own errors: nothing.
  const double between = 0.35 * 2 * std::log(10.0);
  EXPECT_FALSE(cmp::consistent_region(m, between, between - 0.01, between + 0.01, c).any);
}

TEST(ConsistentRegion, NaNPointsAreNoRateNotZero) {
  cmp::RateMap m = hand_map();
  for (auto& r : m.rate_log10) r = std::nan("");
  const auto k = cmp::consistent_region(m, 0.0, -0.1, 0.1, {});
  EXPECT_FALSE(k.any);
  EXPECT_EQ(k.with_rate, 0u);
  EXPECT_NE(k.sentence.find("no rate"), std::string::npos);
}

TEST(ConsistentRegion, TuringWithoutTimeScaleComparesTheOnsetSide) {
  cmp::RateMap m;
  m.simulator = "turing";
  m.x_name = "A";
  m.y_name = "A_minus_B";
  m.time_unit = "model time unit";
  m.x = {0, 1};
  m.y = {-1, 0};
  m.rate_log10 = {0, 0.1, 0.0, 0.2};
  m.rate_log10_stderr.assign(4, 0);
  m.onset = {0, 1, 1, 1};
  m.done.assign(4, 1);
  auto k = cmp::consistent_region(m, 1.31, 1.25, 1.37, {});
  EXPECT_EQ(k.mode, cmp::CompareMode::kOnsetSide);
  EXPECT_EQ(k.count, 3u);
  EXPECT_EQ(k.consistent[0], 0);
  // With a time scale the rates are compared: 1 model unit = 1 s → the measured
  // 0.2845 dec/s is 0.2845 dec/unit; only rate 0.2 ... not within ±0.013: none.
  cmp::Conventions c;
  c.turing_time_scale_s = 1.0;
  k = cmp::consistent_region(m, 1.31, 1.25, 1.37, c);
  EXPECT_EQ(k.mode, cmp::CompareMode::kRate);
  EXPECT_FALSE(k.any);
  // τ = 0.2/0.2845 s per unit puts the measurement on the 0.2 point.
  c.turing_time_scale_s = 0.2 / cmp::height_rate_to_charge_log10(1.31, {});
  k = cmp::consistent_region(m, 1.31, 1.25, 1.37, c);
  EXPECT_EQ(k.count, 1u);
  EXPECT_EQ(k.consistent[3], 1);
}

TEST(ReadMeasurement, RefusesWhatIsNeitherAnAnalyzeDirNorAFitJson) {
  namespace fs = std::filesystem;
  const fs::path d = fs::temp_directory_path() / "selfcharge_compare_test_meas";
  fs::remove_all(d);
  fs::create_directories(d / "emptydir");
  std::ofstream(d / "other.json") << R"({"frames": 3})";
  std::ofstream(d / "fit.json") << R"({"converged": true, "a_per_s": 1.31, "a_stderr": 0.03, "a_ci95": [1.25, 1.37]})";
  EXPECT_THROW(cmp::read_measurement(d / "missing"), selfcharge::InputError);
  EXPECT_THROW(cmp::read_measurement(d / "emptydir"), selfcharge::InputError);
  EXPECT_THROW(cmp::read_measurement(d / "other.json"), selfcharge::InputError);
  const auto m = cmp::read_measurement(d / "fit.json", "bare");
  EXPECT_EQ(m.kind, "fit");
  EXPECT_EQ(m.label, "bare");
  EXPECT_DOUBLE_EQ(m.a_ci95_hi, 1.37);
  EXPECT_FALSE(m.level_sensitivity.has_value());
  fs::remove_all(d);
}

TEST(SweepConfig, RefusesUnknownKeysEmptyAndHugeGrids) {
  const std::string axes = "[sweep]\nA = { min = 0.0, max = 0.001, n = 3 }\nA_minus_B = [-0.001, 0.0]\n";
  EXPECT_NO_THROW(pl::parse_sweep_config(axes, pl::SweepSimulator::kTuring, "."));
  EXPECT_THROW(pl::parse_sweep_config(axes + "typo = 1\n", pl::SweepSimulator::kTuring, "."), selfcharge::InputError);
  EXPECT_THROW(pl::parse_sweep_config(axes + "[turing]\nnxx = 3\n", pl::SweepSimulator::kTuring, "."),
               selfcharge::InputError);
  EXPECT_THROW(pl::parse_sweep_config("[sweep]\nA = { min = 0.0, max = 1.0, n = 0 }\nA_minus_B = [0.0]\n",
                                      pl::SweepSimulator::kTuring, "."),
               selfcharge::InputError);
  EXPECT_THROW(pl::parse_sweep_config("[sweep]\nA = { min = 0.0, max = 1.0, n = 1000 }\n"
                                      "A_minus_B = { min = -1.0, max = 0.0, n = 1000 }\n",
                                      pl::SweepSimulator::kTuring, "."),
               selfcharge::InputError);
  // DEM axes must lie in [0, 1]; the base config may not set chi_e/eta.
  EXPECT_THROW(pl::parse_sweep_config("[sweep]\nchi_e = [0.5, 1.5]\neta = [1.0]\n[dem.bed]\ngrains = 4\n",
                                      pl::SweepSimulator::kDem, "."),
               selfcharge::InputError);
  EXPECT_THROW(pl::parse_sweep_config("[sweep]\nchi_e = [0.5]\neta = [1.0]\n[dem.charging]\neta = 0.3\n",
                                      pl::SweepSimulator::kDem, "."),
               selfcharge::InputError);
  const auto c = pl::parse_sweep_config("[sweep]\nchi_e = [0.5, 1.0]\neta = { min = 0.0, max = 1.0, n = 3 }\n"
                                        "seed_stride = 2\n[dem.bed]\ngrains = 4\n",
                                        pl::SweepSimulator::kDem, ".");
  EXPECT_EQ(c.points(), 6u);
  EXPECT_EQ(c.dem.bed.grains, 4);
  EXPECT_DOUBLE_EQ(c.y.values[1], 0.5);
}

TEST(SweepConfig, ReadsAReferencedDemConfigRelativeToItselfAndIgnoresComments) {
  namespace fs = std::filesystem;
  const fs::path d = fs::temp_directory_path() / "selfcharge_sweep_config_test";
  fs::remove_all(d);
  fs::create_directories(d / "sub");
  std::ofstream(d / "sub" / "bed.toml") << "[bed]\ngrains = 5\n";
  std::ofstream(d / "sub" / "sweep.toml") << "[sweep]\nchi_e = [1.0]\neta = [0.5, 1.0]\n[dem]\nconfig = \"bed.toml\"\n";
  std::ofstream(d / "sub" / "sweep2.toml")
      << "# a comment\n[sweep]\nchi_e = [1.0]   # another\neta = [0.5, 1.0]\n\n[dem]\nconfig = \"bed.toml\"\n";
  const auto c = pl::load_sweep_config(d / "sub" / "sweep.toml", pl::SweepSimulator::kDem);
  EXPECT_EQ(c.dem.bed.grains, 5);
  EXPECT_EQ(c.points(), 2u);
  const auto c2 = pl::load_sweep_config(d / "sub" / "sweep2.toml", pl::SweepSimulator::kDem);
  EXPECT_EQ(c.canonical_text, c2.canonical_text);
  std::ofstream(d / "sub" / "bad.toml") << "[sweep]\nchi_e = [1.0]\neta = [1.0]\n[dem]\nconfig = \"missing.toml\"\n";
  EXPECT_THROW(pl::load_sweep_config(d / "sub" / "bad.toml", pl::SweepSimulator::kDem), selfcharge::InputError);
  fs::remove_all(d);
}
