// fit_growth_rate on series whose linear region is known by construction.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "selfcharge/core/error.hpp"
#include "selfcharge/fit/growth_rate.hpp"

namespace selfcharge::fit {
namespace {

// log10 q(t): a curved transient that relaxes to -3 at t1, then exact
// exponential growth at `rate` decades/s until t2, then a hard plateau.
struct Series {
  std::vector<double> t, y;
};
Series transient_growth_plateau(double rate, double t1, double t2, double t_end, double dt) {
  Series s;
  const int n = static_cast<int>(std::lround(t_end / dt)) + 1;
  for (int i = 0; i < n; ++i) {
    const double t = i * dt;
    double y;
    if (t < t1)
      y = -3.0 + 0.5 * (1 - t / t1) * (1 - t / t1);
    else if (t <= t2)
      y = -3.0 + rate * (t - t1);
    else
      y = -3.0 + rate * (t2 - t1);
    s.t.push_back(t);
    s.y.push_back(y);
  }
  return s;
}

TEST(GrowthRate, ExactExponentialWithTransientAndPlateau) {
  const double rate = 0.35, t1 = 2.0, t2 = 12.0;
  const auto s = transient_growth_plateau(rate, t1, t2, 20.0, 0.05);
  const auto g = fit_growth_rate(s.t, s.y);
  ASSERT_TRUE(g.found);
  EXPECT_NEAR(g.rate_log10, rate, 1e-9);
  EXPECT_NEAR(g.rate_ln, rate * std::numbers::ln10, 1e-9);
  EXPECT_NEAR(g.r2, 1.0, 1e-9);
  // The window is the exact-growth region, possibly extended by a point or
  // so where the transient/plateau happen to lie within the tolerance.
  EXPECT_NEAR(g.t_begin, t1, 0.3);
  EXPECT_NEAR(g.t_end, t2, 0.3);
  EXPECT_LT(g.rms_log10, 0.02);
}

TEST(GrowthRate, PlateauAloneIsNotAGrowthRegion) {
  std::vector<double> t, y;
  for (int i = 0; i < 100; ++i) {
    t.push_back(0.1 * i);
    y.push_back(i < 20 ? -2.0 + 0.1 * i : 0.0);  // short growth (2 decades), long plateau
  }
  const auto g = fit_growth_rate(t, y);
  ASSERT_TRUE(g.found);
  EXPECT_NEAR(g.rate_log10, 1.0, 1e-9);  // 0.1 decade per 0.1 s
}

TEST(GrowthRate, LargestChangeFindsAShortSteepGrowthBeforeALongStraightDrift) {
  // A charging bed's shape: flat, a short steep growth (3 decades in 0.08 s,
  // 37.5 decades/s), a rounded knee, then a long straight drift of
  // 0.4 decades in 0.3 s; noise 0.004 decades. The longest linear window is
  // the drift; the one that changes most is the growth.
  std::vector<double> t, y;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.004);
  const double rate = 37.5;
  for (int i = 0; i <= 500; ++i) {
    const double ti = 1e-3 * i;
    double v;
    if (ti < 0.05) v = -2.0;
    else if (ti < 0.13) v = -2.0 + rate * (ti - 0.05);
    else if (ti < 0.16) v = 1.0 + 0.3 * (1 - std::exp(-(ti - 0.13) / 0.01));  // knee
    else v = 1.0 + 0.3 * (1 - std::exp(-3.0)) + (0.4 / 0.3) * (ti - 0.16);
    t.push_back(ti);
    y.push_back(v + noise(rng));
  }
  const auto longest = fit_growth_rate(t, y);
  GrowthRateOptions o;
  o.select = GrowthRateOptions::Select::kLargestChange;
  const auto steep = fit_growth_rate(t, y, o);
  ASSERT_TRUE(longest.found);
  ASSERT_TRUE(steep.found);
  EXPECT_NEAR(longest.rate_log10, 0.4 / 0.3, 0.1);  // the drift
  EXPECT_GT(longest.t_begin, 0.15);
  // The growth, to within 3 of its standard errors, and its window.
  EXPECT_NEAR(steep.rate_log10, rate, 3 * steep.rate_log10_stderr + 1e-9);
  EXPECT_LT(steep.rate_log10_stderr, 0.01 * rate);
  EXPECT_NEAR(steep.t_begin, 0.05, 0.005);
  EXPECT_NEAR(steep.t_end, 0.13, 0.005);
}

TEST(GrowthRate, NoisyGrowthWithinItsStatisticalError) {
  // Growth at 0.5 decades/s for 8 s between a flat start and saturation,
  // with 0.005-decade noise: the slope error of a least-squares line over
  // n points spaced dt is σ sqrt(12 / (n (n² − 1))) / dt.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.005);
  std::vector<double> t, y;
  for (int i = 0; i <= 400; ++i) {
    const double ti = 0.05 * i;
    const double clean = ti < 4 ? -3.0 : ti < 12 ? -3.0 + 0.5 * (ti - 4) : 1.0;
    t.push_back(ti);
    y.push_back(clean + noise(rng));
  }
  const auto g = fit_growth_rate(t, y);
  ASSERT_TRUE(g.found);
  const double n = 160, se = 0.005 * std::sqrt(12 / (n * (n * n - 1))) / 0.05;
  EXPECT_NEAR(g.rate_log10, 0.5, 4 * se);
  EXPECT_NEAR(g.t_begin, 4.0, 0.5);
  EXPECT_NEAR(g.t_end, 12.0, 0.5);
  EXPECT_GT(g.r2, 0.999);
}

TEST(GrowthRate, LongSeriesUseCoarseThenFineSearch) {
  // 20001 points (beyond the exact O(N²) limit): same answer as the short
  // series, to the resolution of the refined ends.
  const double rate = 0.35, t1 = 2.0, t2 = 12.0;
  const auto s = transient_growth_plateau(rate, t1, t2, 20.0, 0.001);
  ASSERT_EQ(s.t.size(), 20001u);
  const auto g = fit_growth_rate(s.t, s.y);
  ASSERT_TRUE(g.found);
  // At 1 ms sampling, windows that take in a few points of the corners
  // differ in RMS by less than 0.1% of the tolerance and the longer one
  // wins (growth_rate.hpp), which biases the slope by ~1e-6 relative.
  EXPECT_NEAR(g.rate_log10, rate, 1e-6);
  EXPECT_NEAR(g.t_begin, t1, 0.3);
  EXPECT_NEAR(g.t_end, t2, 0.3);
  EXPECT_EQ(s.t[g.i_begin], g.t_begin);
  EXPECT_EQ(s.t[g.i_end - 1], g.t_end);
}

TEST(GrowthRate, BadInputIsAnInputError) {
  EXPECT_THROW(fit_growth_rate(std::vector<double>{0, 1, 2}, std::vector<double>{0, 1, 2}), InputError);
  std::vector<double> t{0, 1, 2, 3, 4, 5}, y{0, 1, NAN, 3, 4, 5};
  EXPECT_THROW(fit_growth_rate(t, y), InputError);
  std::vector<double> tb{0, 1, 1, 3, 4, 5}, yb{0, 1, 2, 3, 4, 5};
  EXPECT_THROW(fit_growth_rate(tb, yb), InputError);
}

}  // namespace
}  // namespace selfcharge::fit
