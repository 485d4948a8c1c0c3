// Monte Carlo coverage of the 95% intervals for a (docs/design.md §4): the truth
// is known, so the fraction of intervals that contain it is checked directly.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "selfcharge/fit/exp_decay.hpp"

namespace selfcharge::fit {
namespace {

constexpr double kA = 1.31, kH0 = 20.0, kH1 = 35.0;

struct Coverage {
  int n = 0, wald = 0, profile = 0, boot = 0;
  double frac(int k) const { return static_cast<double>(k) / n; }
};

bool inside(const std::array<double, 2>& ci, double v) { return ci[0] <= v && v <= ci[1]; }

// `datasets` noisy copies of h0 + h1 e^{−a t}, N points every dt, noise AR(1)
// with coefficient rho and marginal standard deviation sigma.
Coverage run(int datasets, int n_points, double dt, double sigma, double rho, bool bootstrap,
             std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Coverage c;
  std::vector<double> t(n_points), h(n_points);
  const double innov = sigma * std::sqrt(1 - rho * rho);
  for (int d = 0; d < datasets; ++d) {
    double e = sigma * normal(rng);
    for (int i = 0; i < n_points; ++i) {
      if (i > 0) e = rho * e + innov * normal(rng);
      t[i] = i * dt;
      h[i] = kH0 + kH1 * std::exp(-kA * t[i]) + e;
    }
    ExpDecayOptions o;
    o.bootstrap.enabled = bootstrap;
    o.bootstrap.replicates = 200;
    o.bootstrap.seed = seed + static_cast<std::uint64_t>(d);
    const auto r = fit_exp_decay(t, h, {}, o);
    ++c.n;
    c.wald += inside(r.a_ci95_wald, kA);
    c.profile += inside(r.a_ci95_profile, kA);
    if (bootstrap) c.boot += inside(r.a_ci95_bootstrap, kA);
  }
  return c;
}

TEST(FitCoverage, IndependentNoiseCovers95Percent) {
  const auto c = run(1000, 30, 0.2, 0.5, 0.0, false, 12345);
  std::printf("independent noise, 1000 datasets: Wald %.1f%%, profile %.1f%%\n",
              100 * c.frac(c.wald), 100 * c.frac(c.profile));
  EXPECT_GE(c.frac(c.wald), 0.93);
  EXPECT_LE(c.frac(c.wald), 0.97);
  EXPECT_GE(c.frac(c.profile), 0.93);
  EXPECT_LE(c.frac(c.profile), 0.97);
}

TEST(FitCoverage, BlockBootstrapKeepsCoverageUnderAr1Noise) {
  // Held out from the calibration of the block length (the factor 1.5 in
  // exp_decay.cpp was tuned with rho = 0.5 at N = 30 and 60, docs/fit.md):
  // here rho = 0.3 at N = 45 and rho = 0.7 at N = 90, seeds unused there.
  for (const auto& [rho, n] : {std::pair{0.3, 45}, std::pair{0.7, 90}}) {
    const auto c = run(600, n, 0.2, 0.5, rho, true, 9001 + static_cast<std::uint64_t>(n));
    std::printf("AR(1) rho=%.1f N=%d, 600 datasets: Wald %.1f%%, profile %.1f%%, bootstrap %.1f%%\n",
                rho, n, 100 * c.frac(c.wald), 100 * c.frac(c.profile), 100 * c.frac(c.boot));
    EXPECT_LT(c.frac(c.wald), 0.92);
    EXPECT_GE(c.frac(c.boot), 0.90);
    EXPECT_LE(c.frac(c.boot), 0.985);
  }
}

TEST(FitCoverage, BlockBootstrapIsNotInflatedUnderIndependentNoise) {
  // Without autocorrelation the automatic block length is ~1 and the
  // bootstrap interval must stay near nominal, not buy coverage with width.
  const auto c = run(300, 30, 0.2, 0.5, 0.0, true, 4242);
  std::printf("independent noise, 300 datasets: bootstrap %.1f%%\n", 100 * c.frac(c.boot));
  EXPECT_GE(c.frac(c.boot), 0.91);
  EXPECT_LE(c.frac(c.boot), 0.99);
}

}  // namespace
}  // namespace selfcharge::fit
