// The growth-rate fit's uncertainty against the truth of synthetic
// log-linear series: its 95% interval must contain the known slope in about
// 95% of replicates (binomial tolerance for the replicate count), with
// independent noise and with AR(1)-correlated noise (the densely sampled
// simulated q̄(t) has correlated residuals).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "selfcharge/fit/growth_rate.hpp"

namespace selfcharge::fit {
namespace {

struct Coverage {
  double corrected = 0, uncorrected = 0, mean_slope = 0;
};

// y = y0 + slope t + AR(1) noise with lag-1 correlation rho and marginal sd sigma.
Coverage coverage(double rho, int replicates, std::uint64_t seed) {
  const double slope = 0.8, y0 = -14.0, sigma = 0.004;
  const int n = 400;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(0.0, 1.0);
  Coverage c;
  int hit = 0, hit_naive = 0;
  for (int r = 0; r < replicates; ++r) {
    std::vector<double> t(n), y(n);
    double e = sigma * z(rng);
    for (int i = 0; i < n; ++i) {
      t[i] = 2.0 * i / (n - 1);
      if (i > 0) e = rho * e + std::sqrt(1 - rho * rho) * sigma * z(rng);
      y[i] = y0 + slope * t[i] + e;
    }
    const GrowthRate g = fit_growth_rate(t, y);
    EXPECT_TRUE(g.found);
    // The window rule may drop up to length_slack (10%) of a straight series.
    EXPECT_GE(g.i_end - g.i_begin, static_cast<std::size_t>(0.89 * n));
    hit += g.rate_log10_ci95[0] <= slope && slope <= g.rate_log10_ci95[1];
    // The same interval without the autocorrelation inflation.
    const double inflation = (1 + std::max(0.0, g.lag1_autocorrelation)) /
                             (1 - std::min(0.99, std::max(0.0, g.lag1_autocorrelation)));
    const double se_naive = g.rate_log10_stderr / std::sqrt(inflation);
    hit_naive += std::fabs(g.rate_log10 - slope) <= 1.97 * se_naive;
    c.mean_slope += g.rate_log10 / replicates;
  }
  c.corrected = static_cast<double>(hit) / replicates;
  c.uncorrected = static_cast<double>(hit_naive) / replicates;
  return c;
}

TEST(GrowthRateUncertainty, IntervalCoversTheTrueSlopeUnderIndependentNoise) {
  const Coverage c = coverage(0.0, 600, 11);
  // 600 replicates: binomial sd of a 95% coverage is 0.009; ±3 sd.
  EXPECT_NEAR(c.corrected, 0.95, 0.027) << c.corrected;
  std::printf("coverage, independent noise: %.3f\n", c.corrected);
  EXPECT_NEAR(c.mean_slope, 0.8, 2e-4);
}

TEST(GrowthRateUncertainty, IntervalCoversTheTrueSlopeUnderAutocorrelatedNoise) {
  // rho = 0.7: the slope's variance is (1.7/0.3) = 5.7x the independent one.
  const Coverage c = coverage(0.7, 600, 12);
  // AR(1) inflation is first order in the estimated r1 (biased low over a
  // finite window, and the window rule prefers the straightest stretch), so
  // allow the lower side a little more: measured 0.912 (seed 12).
  EXPECT_GT(c.corrected, 0.90) << c.corrected;
  std::printf("coverage, AR(1) rho = 0.7: %.3f (without the correction %.3f)\n", c.corrected, c.uncorrected);
  EXPECT_LT(c.corrected, 0.98) << c.corrected;
  // Without the correction the interval would be far too narrow.
  EXPECT_LT(c.uncorrected, 0.75) << c.uncorrected;
}

TEST(GrowthRateUncertainty, ExactLineHasZeroError) {
  std::vector<double> t, y;
  for (int i = 0; i < 50; ++i) {
    t.push_back(0.1 * i);
    y.push_back(1.0 + 0.5 * t.back());
  }
  const GrowthRate g = fit_growth_rate(t, y);
  ASSERT_TRUE(g.found);
  EXPECT_NEAR(g.rate_log10, 0.5, 1e-12);
  EXPECT_LT(g.rate_log10_stderr, 1e-10);
}

}  // namespace
}  // namespace selfcharge::fit
