// Row profiles, plate detection and crossing heights on analytic images,
// against values computed by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "selfcharge/core/error.hpp"
#include "selfcharge/imaging/imaging.hpp"

using namespace selfcharge;
using namespace selfcharge::imaging;

namespace {
Image analytic(int w, int h, auto f) {
  Image im;
  im.width = w;
  im.height = h;
  im.pixels.resize(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) im.pixels[static_cast<std::size_t>(y) * w + x] = static_cast<float>(f(x, y));
  return im;
}
// p(h) = 100 - 2 h + noise at h = 0.5, 1.5, ..., 59.5.
std::pair<std::vector<double>, std::vector<double>> noisy_line(std::mt19937& rng,
                                                               std::normal_distribution<double>& N) {
  std::vector<double> h, p;
  for (int j = 0; j < 60; ++j) {
    h.push_back(j + 0.5);
    p.push_back(100 - 2 * (j + 0.5) + N(rng));
  }
  return {h, p};
}
SuperpositionSet one(const Image& im) {
  SuperpositionSet s;
  s.images.push_back(im);
  s.t_start_s = {0};
  s.t_mid_s = {0.1};
  s.frame_count = {1};
  return s;
}
}  // namespace

TEST(RowProfile, IsTheMeanOverRoiColumnsIndexedByHeightAbovePlate) {
  // f(x, y) = 10 y + x: the mean over columns x0..x0+w-1 is 10 y + x0 + (w-1)/2.
  auto im = analytic(40, 30, [](int x, int y) { return 10.0 * y + x; });
  Roi roi{5, 2, 8, 20};  // rows 2..21
  double plate = 20.5;   // rows 2..20 lie above the plate
  auto p = row_profiles(one(im), roi, plate);
  ASSERT_EQ(p.height_px.size(), 19u);
  for (std::size_t j = 0; j < p.height_px.size(); ++j) {
    int row = 20 - static_cast<int>(j);
    EXPECT_DOUBLE_EQ(p.height_px[j], plate - row);
    EXPECT_NEAR(p.profile[0][j], 10.0 * row + 5 + 3.5, 1e-4);
  }
}

TEST(RowProfile, DoesNotDependOnRoiWidth) {
  auto im = analytic(64, 40, [](int, int y) { return 3.0 + 0.5 * y; });
  auto a = row_profiles(one(im), Roi{0, 0, 64, 40}, 35.5);
  auto b = row_profiles(one(im), Roi{10, 0, 7, 40}, 35.5);
  ASSERT_EQ(a.profile[0].size(), b.profile[0].size());
  for (std::size_t j = 0; j < a.profile[0].size(); ++j) EXPECT_NEAR(a.profile[0][j], b.profile[0][j], 1e-5);
}

TEST(PlateRow, IsTheStrongestHorizontalEdgeBetweenRows) {
  // Bright bed over rows 0..99, dark plate from row 100: the edge lies at 99.5,
  // shifted by the parabola through the gradients |g| = 0.3, 169.7, 0 around it:
  // delta = 0.5 (0.3 - 0) / (0.3 - 2 * 169.7 + 0).
  auto im = analytic(50, 120, [](int, int y) { return y < 100 ? 200.0 - 0.3 * (100 - y) : 30.0; });
  EXPECT_NEAR(detect_plate_row(im, Roi{}), 99.5 + 0.5 * 0.3 / (0.3 - 2 * 169.7), 1e-5);
  // A clean step: exactly between the rows.
  auto step = analytic(50, 120, [](int, int y) { return y < 100 ? 200.0 : 30.0; });
  EXPECT_NEAR(detect_plate_row(step, Roi{}), 99.5, 1e-12);
}

TEST(CrossingHeight, InterpolatesLinearlyBetweenRows) {
  // p(h) = 100 - 2 h at h = 0.5, 1.5, ...: level 51 is crossed at h = 24.5 exactly,
  // level 50.2 at h = 24.9.
  std::vector<double> h, p;
  for (int j = 0; j < 60; ++j) {
    h.push_back(j + 0.5);
    p.push_back(100 - 2 * (j + 0.5));
  }
  CrossingOptions interp;
  interp.fit_rows = 0;
  auto c = crossing_height(h, p, 51.0, 0, {}, interp);
  ASSERT_TRUE(c.found);
  EXPECT_NEAR(c.height_px, 24.5, 1e-12);
  EXPECT_NEAR(c.slope_per_px, -2.0, 1e-12);
  EXPECT_NEAR(c.stderr_px, 0.0, 1e-12);  // a straight line has no second differences
  auto c2 = crossing_height(h, p, 50.2, 0, {}, interp);
  EXPECT_NEAR(c2.height_px, 24.9, 1e-12);
  // The local line fit reproduces a straight profile exactly.
  auto c3 = crossing_height(h, p, 50.2, 0);
  EXPECT_NEAR(c3.height_px, 24.9, 1e-10);
  EXPECT_NEAR(c3.slope_per_px, -2.0, 1e-10);
  EXPECT_FALSE(crossing_height(h, p, 150.0, 0).found);
}

TEST(CrossingHeight, FirstCrossingAboveTheBedIgnoresOutlierBumpsHigherUp) {
  // Decaying profile with a bright bump (an outlier) at h ~ 40: the crossing of
  // level 20 just above the bed (h = 15 + ...) is kept, not one in the bump.
  std::vector<double> h, p;
  for (int j = 0; j < 80; ++j) {
    double hh = j + 0.5;
    h.push_back(hh);
    p.push_back(100 * std::exp(-hh / 10.0) + (std::abs(hh - 40) < 2 ? 50.0 : 0.0));
  }
  CrossingOptions interp;
  interp.fit_rows = 0;
  auto c = crossing_height(h, p, 20.0, bed_peak_index(p), {}, interp);
  ASSERT_TRUE(c.found);
  double exact = 10.0 * std::log(100.0 / 20.0);  // 16.09
  EXPECT_NEAR(c.height_px, exact, 0.05);  // linear interpolation of an exponential over 1 px
  // Line fit over +-4 rows: bias about m^2 / (6 s) = 0.27 px (see the header).
  auto cf = crossing_height(h, p, 20.0, bed_peak_index(p));
  EXPECT_NEAR(cf.height_px, exact, 0.35);
}

TEST(CrossingHeight, UncertaintyMatchesNoiseOverSlope) {
  // Straight profile with white noise sigma = 0.5 and slope -2, level 50 crossed
  // midway between rows (f = 1/2): first-order propagation gives
  // sigma sqrt(1/4 + 1/4) / 2 = 0.177 px. The scatter of the crossing heights
  // over many noisy profiles is the independent check of the reported stderr.
  std::mt19937 rng(7);
  std::normal_distribution<double> N(0.0, 0.5);
  double sum_err = 0, sum_h = 0, sum_h2 = 0;
  const int trials = 4000;
  for (int k = 0; k < trials; ++k) {
    auto [h, p] = noisy_line(rng, N);
    CrossingOptions interp;
    interp.fit_rows = 0;
    auto c = crossing_height(h, p, 50.0, 0, {}, interp);
    ASSERT_TRUE(c.found);
    sum_err += c.stderr_px;
    sum_h += c.height_px;
    sum_h2 += c.height_px * c.height_px;
  }
  double mean_err = sum_err / trials;
  double sd = std::sqrt(sum_h2 / trials - (sum_h / trials) * (sum_h / trials));
  // Slope noise and the choice of interval add to the first-order figure (the
  // scatter is ~0.21 px here); what matters is that the reported stderr tracks it.
  EXPECT_GT(sd, 0.177 * 0.9);
  EXPECT_LT(sd, 0.177 * 1.4);
  EXPECT_NEAR(mean_err / sd, 1.0, 0.25);
  std::printf("crossing sd %.4f px, mean reported stderr %.4f px\n", sd, mean_err);
}

TEST(CrossingHeight, LineFitUncertaintyMatchesScatterAndBeatsInterpolation) {
  // Same noisy straight profile, known per-row sigma given: the 8-row line fit
  // must report a stderr that matches the scatter it achieves, which is
  // smaller than the two-row interpolation's.
  std::mt19937 rng(11);
  std::normal_distribution<double> N(0.0, 0.5);
  std::vector<double> perr(60, 0.5);
  double se = 0, s1 = 0, s2 = 0;
  const int trials = 4000;
  for (int k = 0; k < trials; ++k) {
    auto [h, p] = noisy_line(rng, N);
    auto c = crossing_height(h, p, 50.0, 0, perr);
    ASSERT_TRUE(c.found);
    se += c.stderr_px;
    s1 += c.height_px;
    s2 += c.height_px * c.height_px;
  }
  double sd = std::sqrt(s2 / trials - (s1 / trials) * (s1 / trials));
  EXPECT_NEAR(s1 / trials, 25.0, 0.02);  // unbiased
  EXPECT_LT(sd, 0.15);                   // 2-row interpolation scatters ~0.21 px
  EXPECT_NEAR(se / trials / sd, 1.0, 0.2);
}

TEST(AutoLevel, StaysAboveTheNoisyTailAndBelowTheBed) {
  // Profiles b + A exp(-h / s_k) with s_k shrinking, plus noise high up.
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0.0, 0.3);
  RowProfiles p;
  for (int j = 0; j < 150; ++j) p.height_px.push_back(j + 0.5);
  for (int k = 0; k < 10; ++k) {
    double s = 15 + 30 * std::exp(-0.3 * k);
    std::vector<double> prof;
    for (double hh : p.height_px) prof.push_back(10 + 150 * std::exp(-hh / s) + N(rng));
    p.profile.push_back(prof);
  }
  auto L = choose_level(p);
  EXPECT_EQ(L.mode, "auto");
  EXPECT_GT(L.value, L.noise_floor);
  EXPECT_LT(L.value, L.upper_limit);
  EXPECT_GT(L.noise_floor, 10.0);
  for (auto& c : crossing_heights(p, L.value)) EXPECT_TRUE(c.found);
}

TEST(Roi, ParsesAndRejectsBadStrings) {
  auto r = parse_roi("1,2,30,40");
  EXPECT_EQ(r.x, 1);
  EXPECT_EQ(r.h, 40);
  EXPECT_THROW(parse_roi("1,2,3"), InputError);
  EXPECT_THROW(parse_roi("a,b,c,d"), InputError);
  EXPECT_THROW(parse_roi("0,0,0,5"), InputError);
  EXPECT_THROW(resolve_roi(Roi{10, 10, 100, 100}, 50, 50), InputError);
}
