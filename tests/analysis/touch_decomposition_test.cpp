// The rate read as collision frequency × gain per collision, on a scripted
// time series whose counts are known: 100 grains, 2 s of agitation sampled
// every 0.5 s, 30 first touches and 10 re-touches per second.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "selfcharge/analysis/charging.hpp"

namespace selfcharge::analysis {
namespace {

std::vector<dem::Sample> scripted() {
  std::vector<dem::Sample> s;
  for (int k = 0; k <= 8; ++k) {
    dem::Sample r;
    r.t_s = 0.5 * k;
    r.phase = r.t_s >= 1.0 ? 1 : 0;  // settling until 1 s
    r.first_touches = 15 * k;  // 30 per second
    r.retouches = 5 * k;                               // 10 per second
    s.push_back(r);
  }
  return s;
}

TEST(TouchDecomposition, CountsOverTheFitWindowAgainstHandValues) {
  const auto s = scripted();
  // Window [1.5, 3.5] s: first touches 45 -> 105 (60 in 2 s), re-touches 15 -> 35 (20).
  const TouchDecomposition d = touch_decomposition(s, 1.5, 3.5, 3.0, 100);
  ASSERT_TRUE(d.found);
  EXPECT_DOUBLE_EQ(d.touches_per_grain_per_s, 2.0 * 60 / (100 * 2.0));  // 0.6
  EXPECT_DOUBLE_EQ(d.retouch_fraction, 20.0 / 80.0);
  EXPECT_DOUBLE_EQ(d.log10_gain_per_touch, 3.0 / 0.6);
}

TEST(TouchDecomposition, SettlingSamplesAndEmptyWindowsAreLeftOut) {
  const auto s = scripted();
  // [0, 1.5] holds settling samples and two agitation ones (1.0, 1.5).
  const TouchDecomposition d = touch_decomposition(s, 0.0, 1.5, 1.0, 100);
  ASSERT_TRUE(d.found);
  EXPECT_DOUBLE_EQ(d.touches_per_grain_per_s, 2.0 * 15 / (100 * 0.5));
  EXPECT_FALSE(touch_decomposition(s, 5.0, 6.0, 1.0, 100).found);
  EXPECT_FALSE(touch_decomposition(s, 2.0, 2.2, 1.0, 100).found);  // one sample
  // No touch at all: the fraction has no meaning and says so.
  std::vector<dem::Sample> still = s;
  for (auto& r : still) r.first_touches = r.retouches = 0;
  const TouchDecomposition z = touch_decomposition(still, 1.0, 4.0, 1.0, 100);
  EXPECT_EQ(z.touches_per_grain_per_s, 0.0);
  EXPECT_TRUE(std::isnan(z.retouch_fraction));
  EXPECT_TRUE(std::isnan(z.log10_gain_per_touch));
}

}  // namespace
}  // namespace selfcharge::analysis
