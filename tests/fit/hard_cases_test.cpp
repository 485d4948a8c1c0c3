// docs/design.md §4 hard cases: a → 0, a huge, N = 4–6, outliers with a robust
// loss, a large offset h0 with a small h1, t starting at 1e4 s. Truths are
// the generating parameters or the independent reference (reference_fit.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "reference_fit.hpp"
#include "selfcharge/fit/exp_decay.hpp"

namespace selfcharge::fit {
namespace {

bool has_warning(const ExpDecayResult& r, const std::string& what) {
  return std::any_of(r.warnings.begin(), r.warnings.end(),
                     [&](const std::string& w) { return w.find(what) != std::string::npos; });
}

std::vector<double> uniform_t(int n, double dt, double t0 = 0) {
  std::vector<double> t(n);
  for (int i = 0; i < n; ++i) t[i] = t0 + dt * i;
  return t;
}

TEST(FitHardCases, RateTendingToZeroIsFlaggedNotIdentifiable) {
  // a·T = 1e-3: over the record the decay is a straight line; h0 and h1 are
  // collinear and a is not determined by the data.
  const auto t = uniform_t(30, 0.2);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<double> h(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) h[i] = 10 + 50 * std::exp(-1.7e-4 * t[i]) + noise(rng);
  const auto r = fit_exp_decay(t, h);
  EXPECT_TRUE(has_warning(r, "not identifiable")) << r.BriefReport();
  // The interval admits a = 0 (the straight-line limit) or is otherwise huge.
  EXPECT_TRUE(r.a_ci95_profile[0] == 0.0 || r.a_ci95_profile[1] > 100 * r.a_per_s)
      << r.BriefReport();
  // The fitted curve still describes the data: as good as a straight line.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    sx += t[i]; sy += h[i]; sxx += t[i] * t[i]; sxy += t[i] * h[i];
  }
  const double n = static_cast<double>(t.size());
  const double b = (n * sxy - sx * sy) / (n * sxx - sx * sx), c = (sy - b * sx) / n;
  double rss_line = 0;
  for (std::size_t i = 0; i < t.size(); ++i) rss_line += std::pow(h[i] - c - b * t[i], 2);
  EXPECT_LE(r.rss, rss_line * (1 + 1e-6));
}

TEST(FitHardCases, DecayWithinOneSampleIsFlaggedAndH0Recovered) {
  // a = 500/s sampled every 0.2 s: only the first point sees the decay.
  const auto t = uniform_t(20, 0.2);
  std::mt19937_64 rng(6);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<double> h(t.size());
  double mean_tail = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    h[i] = 3 + 40 * std::exp(-500 * t[i]) + noise(rng);
    if (i > 0) mean_tail += h[i] / static_cast<double>(t.size() - 1);
  }
  const auto r = fit_exp_decay(t, h);
  EXPECT_TRUE(has_warning(r, "faster than the sampling")) << r.BriefReport();
  EXPECT_GT(r.a_per_s * 0.2, 5.0);
  // The minimum agrees with the reference over a range far beyond the grid...
  const auto ref = reference::global_minimum(t, h, 1e-2, 1e6);
  EXPECT_LE(r.rss, static_cast<double>(ref.rss) * (1 + 1e-9));
  // ...and h0 is, within its noise, the mean of the points after the decay.
  EXPECT_NEAR(r.h0, mean_tail, 3 * 0.05 / std::sqrt(19.0));
}

TEST(FitHardCases, FourToSixPointsExactAndNoisy) {
  for (int n : {4, 5, 6}) {
    const auto t = uniform_t(n, 0.5);
    std::vector<double> h(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) h[i] = 2 + 7 * std::exp(-0.9 * t[i]);
    const auto r = fit_exp_decay(t, h);
    EXPECT_TRUE(r.converged) << n;
    EXPECT_NEAR(r.a_per_s, 0.9, 1e-7) << n;
    EXPECT_NEAR(r.h0, 2.0, 1e-7) << n;
    EXPECT_NEAR(r.h1, 7.0, 1e-7) << n;
    EXPECT_EQ(r.dof, n - 3);
    // Noisy: still a minimum as good as the reference, finite uncertainty.
    auto hn = h;
    std::mt19937_64 rng(static_cast<std::uint64_t>(n));
    std::normal_distribution<double> noise(0.0, 0.05);
    for (auto& v : hn) v += noise(rng);
    const auto rn = fit_exp_decay(t, hn);
    const auto ref = reference::global_minimum(t, hn, 1e-3, 1e3);
    EXPECT_LE(rn.rss, static_cast<double>(ref.rss) * (1 + 1e-9) + 1e-15) << n;
    EXPECT_TRUE(std::isfinite(rn.a_stderr)) << n;
    EXPECT_LE(rn.a_ci95[0], rn.a_per_s);
    EXPECT_GE(rn.a_ci95[1], rn.a_per_s);
    if (n == 4) {
      EXPECT_TRUE(has_warning(rn, "only 4 points"));
    }
  }
}

TEST(FitHardCases, RobustLossResistsOutliers) {
  const auto t = uniform_t(40, 0.15);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::vector<double> h(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) h[i] = 20 + 35 * std::exp(-1.31 * t[i]) + noise(rng);
  const double clean_se = fit_exp_decay(t, h).a_stderr;  // the error without outliers
  for (std::size_t i : {3u, 11u, 17u, 25u}) h[i] += 6.0;  // 10% gross outliers
  const auto plain = fit_exp_decay(t, h);
  for (Loss loss : {Loss::kHuber, Loss::kCauchy}) {
    ExpDecayOptions o;
    o.loss.kind = loss;
    o.loss.scale = 0.2;  // two noise standard deviations
    const auto r = fit_exp_decay(t, h, {}, o);
    SCOPED_TRACE(to_string(loss));
    EXPECT_TRUE(r.converged);
    // Within 4 standard errors of the truth (the clean-data error), while
    // the squared loss is pulled much further.
    EXPECT_LT(std::fabs(r.a_per_s - 1.31), 4 * clean_se) << r.BriefReport();
    EXPECT_GT(std::fabs(plain.a_per_s - 1.31), 3 * std::fabs(r.a_per_s - 1.31));
    EXPECT_EQ(r.loss, to_string(loss));
  }
}

TEST(FitHardCases, LargeOffsetSmallAmplitude) {
  const auto t = uniform_t(30, 0.2);
  std::vector<double> h(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) h[i] = 1e6 + 1.0 * std::exp(-1.31 * t[i]);
  const auto r = fit_exp_decay(t, h);
  EXPECT_TRUE(r.converged);
  // Rounding of h at 1e6 is ~1e-10 absolute against a signal of 1: a and h1
  // to ~1e-7, h0 to ~1e-10 relative.
  EXPECT_NEAR(r.a_per_s, 1.31, 1e-6);
  EXPECT_NEAR(r.h1, 1.0, 1e-6);
  EXPECT_NEAR(r.h0, 1e6, 1e-4);
}

TEST(FitHardCases, TimeStartingAt1e4Seconds) {
  const auto t = uniform_t(30, 0.2, 1e4);
  std::vector<double> h(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) h[i] = 20 + 35 * std::exp(-1.31 * (t[i] - 1e4));
  for (Polish polish : {Polish::kCeres, Polish::kGaussNewton, Polish::kTinySolver}) {
    ExpDecayOptions o;
    o.polish = polish;
    const auto r = fit_exp_decay(t, h, {}, o);
    EXPECT_TRUE(r.converged);
    EXPECT_NEAR(r.a_per_s, 1.31, 1e-8);
    EXPECT_NEAR(r.h0, 20, 1e-7);
    EXPECT_EQ(r.t_ref, 1e4);
    EXPECT_NEAR(r.h1_at_t_ref, 35, 1e-7);
    // h1 at t = 0 would be 35·e^{13100}: not representable, and said so.
    EXPECT_FALSE(std::isfinite(r.h1));
    EXPECT_TRUE(has_warning(r, "h1 at t = 0 overflows"));
    EXPECT_NEAR(r.model(1e4 + 1.0), 20 + 35 * std::exp(-1.31), 1e-8);
  }
}

TEST(FitHardCases, AutocorrelatedResidualsAreFlagged) {
  // AR(1) noise with ρ = 0.8 against independent noise, same σ.
  const auto t = uniform_t(60, 0.2);
  std::mt19937_64 rng(8);
  std::normal_distribution<double> z(0.0, 1.0);
  std::vector<double> h_ar(t.size()), h_iid(t.size());
  double e = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    e = 0.8 * e + 0.3 * std::sqrt(1 - 0.64) * z(rng);
    const double m = 20 + 35 * std::exp(-1.31 * t[i]);
    h_ar[i] = m + e;
    h_iid[i] = m + 0.3 * z(rng);
  }
  const auto r_ar = fit_exp_decay(t, h_ar), r_iid = fit_exp_decay(t, h_iid);
  EXPECT_TRUE(has_warning(r_ar, "autocorrelated")) << r_ar.BriefReport();
  EXPECT_LT(r_ar.durbin_watson, 1.0);
  EXPECT_FALSE(has_warning(r_iid, "autocorrelated")) << r_iid.BriefReport();
  EXPECT_NEAR(r_iid.durbin_watson, 2.0, 0.6);
}

TEST(FitHardCases, WeightsFromStandardErrors) {
  // Heteroscedastic noise with known σ_i: the weighted fit matches the
  // reference fit of the rescaled problem (both minimise Σ((h−m)/σ)²), here
  // checked against the unweighted fit of data where one σ_i is 1e6: that
  // point must not matter.
  const auto t = uniform_t(25, 0.2);
  std::vector<double> h(t.size()), se(t.size(), 0.1);
  for (std::size_t i = 0; i < t.size(); ++i) h[i] = 5 + 10 * std::exp(-2.0 * t[i]) + (i % 2 ? 0.05 : -0.05);
  h[12] += 100;  // a wild point…
  se[12] = 1e6;  // …with a huge standard error
  const auto r = fit_exp_decay(t, h, se);
  EXPECT_TRUE(r.weighted);
  std::vector<double> t2, h2;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (i != 12) {
      t2.push_back(t[i]);
      h2.push_back(h[i]);
    }
  const auto r2 = fit_exp_decay(t2, h2);
  EXPECT_NEAR(r.a_per_s, r2.a_per_s, 1e-6 * r2.a_per_s);
}

}  // namespace
}  // namespace selfcharge::fit
