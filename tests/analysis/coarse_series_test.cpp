// The coarse log10 q̄ a rate map keeps per point: on a scripted series whose
// samples fall on, beside and between the multiples of the interval.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "selfcharge/analysis/charging.hpp"

namespace selfcharge::analysis {
namespace {

TEST(CoarseSeries, TakesTheFirstSampleAtOrAfterEachMultipleOfTheAgitation) {
  // Settling to 0.1 s, then samples every 3 ms (0.1 + 0.003 k): the multiples
  // of 10 ms after the first kick at 0.1 s are first reached at k = 0, 4, 7,
  // 10, 14, ... (0, 12, 21, 30, 42 ms: 12 ms is the first at or after 10 ms).
  std::vector<dem::Sample> s;
  for (int k = -5; k <= 20; ++k) {
    dem::Sample r;
    r.t_s = 0.1 + 0.003 * k;
    r.phase = k >= 0 ? 1 : 0;
    r.q_bar_C = std::pow(10.0, -14.0 + 0.01 * k);
    s.push_back(r);
  }
  const CoarseSeries c = coarse_log10_q_bar(s, 0.1, 0.01);
  const std::vector<int> ks{0, 4, 7, 10, 14, 17, 20};
  ASSERT_EQ(c.t_s.size(), ks.size());
  for (std::size_t m = 0; m < ks.size(); ++m) {
    EXPECT_NEAR(c.t_s[m], 0.003 * ks[m], 1e-15) << m;
    EXPECT_NEAR(c.log10_q_bar_C[m], -14.0 + 0.01 * ks[m], 1e-12) << m;
  }
  EXPECT_EQ(c.interval_s, 0.01);
}

TEST(CoarseSeries, ZeroChargeIsNaNAndNoAgitationIsEmpty) {
  std::vector<dem::Sample> s(3);
  for (int k = 0; k < 3; ++k) {
    s[k].t_s = 0.01 * k;
    s[k].phase = 1;
    s[k].q_bar_C = k == 1 ? 0.0 : 1e-14;
  }
  const CoarseSeries c = coarse_log10_q_bar(s, 0.0, 0.01);
  ASSERT_EQ(c.t_s.size(), 3u);
  EXPECT_TRUE(std::isnan(c.log10_q_bar_C[1]));
  EXPECT_DOUBLE_EQ(c.log10_q_bar_C[2], -14.0);
  for (auto& r : s) r.phase = 0;
  EXPECT_TRUE(coarse_log10_q_bar(s, 0.0, 0.01).t_s.empty());
  EXPECT_TRUE(coarse_log10_q_bar(s, 0.0, 0.0).t_s.empty());
}

}  // namespace
}  // namespace selfcharge::analysis
