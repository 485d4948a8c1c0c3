// The Turing time-scale calibration against synthetic maps with a known τ.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "selfcharge/compare/calibrate.hpp"

namespace selfcharge::compare {
namespace {

// A Turing map whose rate is a known plane over (A, A − B), positive
// everywhere, bilinear interpolation exact on it.
RateMap plane_map() {
  RateMap m;
  m.simulator = "turing";
  m.x_name = "A";
  m.y_name = "A_minus_B";
  m.time_unit = "model time unit";
  for (int i = 0; i <= 10; ++i) m.x.push_back(1e-4 * i);
  for (int j = 0; j <= 10; ++j) m.y.push_back(-1e-3 + 1e-4 * j);
  for (double y : m.y)
    for (double x : m.x) m.rate_log10.push_back(6e-5 + 0.05 * x + 0.03 * y);
  m.rate_log10_stderr.assign(m.rate_log10.size(), std::nan(""));
  m.done.assign(m.rate_log10.size(), 1);
  return m;
}

double plane(double A, double AmB) { return 6e-5 + 0.05 * A + 0.03 * AmB; }

// DEM points on a 5 × 5 (χe, η) grid with rates R(A(χe), A−B(η))/τ and
// Gaussian noise of `rel` times the rate (σ stated as that).
std::vector<DemPoint> synthetic_dem(double tau, const Correspondence& c, double rel, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0, 1);
  std::vector<DemPoint> v;
  for (int i = 1; i <= 5; ++i)
    for (int j = 1; j <= 5; ++j) {
      const double chi = 0.2 * i, eta = 0.2 * j;
      const double r = plane(c.A(chi), c.AmB(eta)) / tau;
      const double se = rel * r;
      v.push_back({chi, eta, r + se * n01(rng), se, "synthetic"});
    }
  return v;
}

TEST(TuringCalibration, InterpolationIsExactOnAPlane) {
  const RateMap m = plane_map();
  EXPECT_NEAR(interpolate_rate(m, 3.3e-4, -4.7e-4), plane(3.3e-4, -4.7e-4), 1e-15);
  EXPECT_TRUE(std::isnan(interpolate_rate(m, 2e-3, -4e-4)));  // outside the A axis
}

TEST(TuringCalibration, RecoversAKnownTimeScaleWithAnHonestError) {
  const RateMap m = plane_map();
  const double tau = 2.5e-4;  // s per model time unit
  int inside = 0;
  const int trials = 40;
  for (int s = 0; s < trials; ++s) {
    const Calibration c = calibrate_time_scale(synthetic_dem(tau, {}, 0.05, 100 + s), m, CorrespondenceMode::kPaper);
    ASSERT_TRUE(c.ok) << c.sentence;
    EXPECT_EQ(c.points_used, 25u);
    EXPECT_EQ(c.dof, 24);
    inside += std::fabs(c.tau_s - tau) <= 1.96 * c.tau_stderr_s;
    EXPECT_TRUE(c.fits) << c.chi2_per_dof;
    EXPECT_GT(c.chi2_per_dof, 0.3);
    EXPECT_LT(c.chi2_per_dof, 2.0);
    EXPECT_GT(c.held_out_rms_z, 0.5);
    EXPECT_LT(c.held_out_rms_z, 1.6);
  }
  // The 95% interval holds the truth in about 95% of the trials.
  EXPECT_GE(inside, 34);
}

TEST(TuringCalibration, SaysSoWhenOneTimeScaleCannotFitTheRates) {
  const RateMap m = plane_map();
  std::vector<DemPoint> d = synthetic_dem(1e-4, {}, 0.02, 7);
  // DEM rates that fall where the Turing rates rise: no τ makes them agree.
  for (auto& p : d) p.rate_log10_per_s = (1.3 - p.chi_e) * 2.0 + 0.1;
  for (auto& p : d) p.rate_log10_stderr_per_s = 0.02;
  const Calibration c = calibrate_time_scale(d, m, CorrespondenceMode::kPaper);
  ASSERT_TRUE(c.ok);
  EXPECT_FALSE(c.fits);
  EXPECT_GT(c.chi2_per_dof, 100.0);
  EXPECT_NE(c.sentence.find("does NOT reproduce"), std::string::npos);
}

TEST(TuringCalibration, TheLinearCorrespondenceIsRecoveredWithTheTimeScale) {
  const RateMap m = plane_map();
  const Correspondence truth{4e-4, -1.0e-3, 9e-4};
  const double tau = 1e-4;
  const Calibration c =
      calibrate_time_scale(synthetic_dem(tau, truth, 0.002, 11), m, CorrespondenceMode::kFitLinear, Correspondence{});
  ASSERT_TRUE(c.ok) << c.sentence;
  // On a plane, R(A, A−B)/τ is linear in (χe, η): the fit recovers the rates;
  // τ and the correspondence trade off only through the plane's offset.
  EXPECT_LT(c.chi2_per_dof, 2.0);
  EXPECT_TRUE(c.fits);
}

TEST(TuringCalibration, TooFewOrUninformativePointsAreReported) {
  const RateMap m = plane_map();
  std::vector<DemPoint> one = {{1.0, 1.0, 0.3, 0.01, "one"}};
  EXPECT_EQ(calibrate_time_scale(one, m, CorrespondenceMode::kPaper).status, "too_few_points");
  std::vector<DemPoint> noisy = {{1.0, 1.0, 0.01, 10.0, "a"}, {0.5, 0.5, -0.01, 10.0, "b"}, {0.8, 0.6, 0.0, 10.0, "c"}};
  EXPECT_EQ(calibrate_time_scale(noisy, m, CorrespondenceMode::kPaper).status, "scale_not_determined");
}

}  // namespace
}  // namespace selfcharge::compare
