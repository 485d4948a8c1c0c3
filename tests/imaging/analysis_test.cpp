// Decay start, level sensitivity, the automatic level and ballistic grains,
// each against the truth of a synthetic video (imaging/synth.hpp): the rate a
// it was made with, the start of its decay, its frame correlation.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "chain.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/imaging/synth.hpp"

namespace fs = std::filesystem;
using namespace selfcharge;
using namespace selfcharge::imaging;
using namespace selfcharge::imaging::testing;

namespace {
// A small lossless (PNG) video; hoppers scaled with the width as in synth.
std::string make_video(const std::string& name, SynthOptions o) {
  const fs::path p = fs::temp_directory_path() / ("selfcharge_an_" + name + std::to_string(getpid()));
  fs::remove_all(p);
  o.format = "png";
  synthesize(p.string(), o);
  return p.string();
}
SynthOptions small(double a, std::uint64_t seed) {
  SynthOptions o;
  o.a_per_s = a;
  o.width = 320;
  o.height = 240;
  o.seed = seed;
  return o;
}
SuperpositionOptions at_110() {
  SuperpositionOptions so;
  so.fps = 110;
  return so;
}
}  // namespace

TEST(DecayStart, FindsThePeakOfSyntheticHeights) {
  // Rise for 1 s then decay, sampled every 0.2 s, no noise: the peak window.
  std::vector<double> t, h;
  for (int k = 0; k < 25; ++k) {
    const double tt = 0.2 * k;
    t.push_back(tt);
    h.push_back(tt < 1.0 ? 15 + 45 * tt : 15 + 45 * std::exp(-1.31 * (tt - 1.0)));
  }
  h[12] += 30;  // one outlier window later on: the running median ignores it
  const auto d = find_decay_start(t, h);
  ASSERT_TRUE(d.found);
  EXPECT_EQ(d.index, 5u);
  EXPECT_DOUBLE_EQ(d.t_s, 1.0);
  EXPECT_EQ(d.fit_from, 6u);
  EXPECT_EQ(d.skipped, 6u);
  // With a running median of 3 an outlier above the peak is ignored.
  auto spiky = h;
  spiky[12] += 60;
  DecayStartOptions med;
  med.median_points = 3;
  EXPECT_LE(find_decay_start(t, spiky, {}, med).index, 5u);
  EXPECT_EQ(find_decay_start(t, spiky).index, 12u);  // without it the spike wins
  // A flat top of 3 windows: with a tolerance the fit starts at its beginning.
  std::vector<double> flat{10, 20, 30, 30.2, 30.1, 30.3, 25, 20, 16, 13, 11, 10.5};
  std::vector<double> tf(flat.size()), ef(flat.size(), 0.5);
  for (std::size_t i = 0; i < tf.size(); ++i) tf[i] = static_cast<double>(i);
  DecayStartOptions o;
  o.median_points = 1;
  o.tolerance_sigma = 1.0;
  EXPECT_EQ(find_decay_start(tf, flat, ef, o).index, 2u);
  o.tolerance_sigma = 0;
  EXPECT_EQ(find_decay_start(tf, flat, ef, o).index, 5u);
  o.median_points = 2;
  EXPECT_THROW(find_decay_start(tf, flat, ef, o), InputError);
}

TEST(DecayStart, SyntheticVideoWithPrelaunchPhaseRecoversStartAndRate) {
  // 1 s of rising bed before the launch, then the decay a = 1.31: the start is
  // found within one 0.2 s window of 1.0 s, and the fit from there recovers a.
  SynthOptions o = small(1.31, 21);
  o.prelaunch_s = 1.0;
  o.duration_s = 5.0;
  const auto v = make_video("pre", o);
  const auto all = run_chain(v, at_110());
  const auto d = find_decay_start(all.set.t_start_s, all.h, all.e);
  ASSERT_TRUE(d.found);
  std::printf("decay start: window %zu at %.2f s (truth 1.0 s)\n", d.index, d.t_s);
  EXPECT_NEAR(d.t_s, 1.0, 0.2 + 1e-9);
  EXPECT_EQ(d.fit_from, d.index + 1);
  const auto from = run_chain(v, at_110(), d.fit_from);
  std::printf("a from the start: %.3f +- %.3f (truth 1.31); from t = 0: %.3f\n", from.fit.a_per_s,
              from.fit.a_stderr, all.fit.a_per_s);
  EXPECT_LT(std::abs(from.fit.a_per_s - 1.31), 3 * from.fit.a_stderr);
  // Fitting through the rise instead is far off: the reason for t0 auto.
  EXPECT_GT(std::abs(all.fit.a_per_s - 1.31), 3 * all.fit.a_stderr);
  fs::remove_all(v);
}

TEST(AutoLevel, ChosenLevelGivesAnUnbiasedRateOnSyntheticVideos) {
  // Three seeds, lossless 480 x 360 frames, truth a = 1.31: at the automatically chosen
  // level the rate must agree with the truth within its own error, and the
  // mean of the standardised deviations must be compatible with 0.
  double zsum = 0;
  const int seeds = 3;
  for (int s = 0; s < seeds; ++s) {
    SynthOptions o = small(1.31, 100 + s);
    o.width = 480;  // the README's accuracy table; at 320 x 240 a came out +2% high
    o.height = 360;  // (z = 1.76, 1.08, 0.99 for these seeds, measured): docs/imaging.md
    const auto v = make_video("lvl" + std::to_string(s), o);
    const auto c = run_chain(v, at_110());
    const double z = (c.fit.a_per_s - 1.31) / c.fit.a_stderr;
    std::printf("seed %d: level %.1f, a = %.3f +- %.3f, z = %.2f\n", s, c.level.value, c.fit.a_per_s,
                c.fit.a_stderr, z);
    EXPECT_LT(std::abs(z), 3.0);
    zsum += z;
    fs::remove_all(v);
  }
  EXPECT_LT(std::abs(zsum / seeds), 2.0 / std::sqrt(static_cast<double>(seeds)));
}

TEST(LevelSensitivity, StableOnAnHonestVideoAndFlaggedWhenTheRateDependsOnTheLevel) {
  const auto v = make_video("sens", small(1.31, 31));
  const auto c = run_chain(v, at_110());
  const auto s = level_sensitivity(c.profiles, c.set.t_mid_s, c.level, rate_fit());
  ASSERT_EQ(s.level.size(), 12u);
  ASSERT_TRUE(s.chosen.ok);
  EXPECT_NEAR(s.chosen.a_per_s, c.fit.a_per_s, 1e-9);  // same fit at the chosen level
  std::printf("%s\n", s.verdict.c_str());
  for (std::size_t i = 0; i < s.level.size(); ++i)
    std::printf("  level %6.1f: a = %.3f +- %.3f (%d points)\n", s.level[i], s.a_per_s[i], s.a_stderr[i],
                s.points[i]);
  for (std::size_t i = 0; i < s.level.size(); ++i) {
    EXPECT_GE(s.level[i], c.level.noise_floor);
    EXPECT_LE(s.level[i], c.level.upper_limit);
  }
  // The synthetic scene crosses every level at z_L = s(t) ln(c/(L - b)):
  // the same a at every level, so no dependence beyond the errors.
  EXPECT_FALSE(s.sensitive) << s.verdict;
  EXPECT_EQ(s.chi2_dof, 11);
  // A fit that makes a depend on the level (here: on the mean height, which
  // grows as the level falls) must be flagged.
  RateFit biased = [](std::span<const double> t, std::span<const double> h, std::span<const double> e) {
    auto r = rate_fit()(t, h, e);
    double m = 0;
    for (double x : h) m += x;
    r.a_per_s *= 1 + 0.05 * m / static_cast<double>(h.size());
    return r;
  };
  EXPECT_TRUE(level_sensitivity(c.profiles, c.set.t_mid_s, c.level, biased).sensitive);
  fs::remove_all(v);
}

TEST(BallisticGrains, HeightUncertaintyStaysHonestWithCorrelatedFrames) {
  // Grains on arcs lasting ~8 frames: consecutive frames share grains, so the
  // per-window noise is not that of independent frames. The reported height
  // errors must still describe the scatter: chi2/dof of the fit near 1 and
  // the 95% interval of a covering the truth.
  int covered = 0;
  double chi2 = 0;
  const int seeds = 3;
  for (int s = 0; s < seeds; ++s) {
    SynthOptions o = small(1.31, 200 + s);
    o.arc_frames = 8;
    const auto v = make_video("arc" + std::to_string(s), o);
    const auto c = run_chain(v, at_110());
    const double x = chi2_per_dof(c);
    std::printf("arcs seed %d: a = %.3f +- %.3f [%.3f, %.3f], chi2/dof = %.2f\n", s, c.fit.a_per_s,
                c.fit.a_stderr, c.fit.a_ci95[0], c.fit.a_ci95[1], x);
    chi2 += x;
    covered += c.fit.a_ci95[0] <= 1.31 && 1.31 <= c.fit.a_ci95[1];
    fs::remove_all(v);
  }
  chi2 /= seeds;
  // Mean of 3 chi2/dof with 17 dof each: sd ~ sqrt(2/17/3) = 0.2.
  EXPECT_GT(chi2, 0.5);
  EXPECT_LT(chi2, 1.6);
  EXPECT_GE(covered, 2);
}

// The libav reader's luma against OpenCV's BGR -> gray through the whole
// chain: on MJPG (full-range luma) and H.264 (limited range, expanded) the
// fitted a of the two readers must agree within the OpenCV fit's standard
// error (the same frames, gray levels within rounding), and each interval
// must cover the truth the video was made with. Measured when written:
// MJPG 480x360 1.3224 with both readers; H.264 2.0354 (libav) vs 2.0333
// (OpenCV), 0.1 sigma.
TEST(VideoReader, FittedRateAgreesBetweenTheLibavAndOpenCVReaders) {
  const struct {
    const char* format;
    const char* ext;
    double a;
  } cases[] = {{"mjpg", ".avi", 1.31}, {"h264", ".mkv", 2.0}};
  for (const auto& k : cases) {
    SynthOptions o = small(k.a, 11);
    o.width = 480;
    o.height = 360;
    o.format = k.format;
    const fs::path v = fs::temp_directory_path() / ("selfcharge_an_rd" + std::to_string(getpid()) + k.ext);
    synthesize(v.string(), o);
    SuperpositionOptions so;
    so.video_reader = VideoReader::Libav;
    const auto a = run_chain(v.string(), so);
    so.video_reader = VideoReader::OpenCV;
    const auto b = run_chain(v.string(), so);
    std::printf("%s: libav a = %.4f +- %.4f (level %.2f), opencv a = %.4f +- %.4f (level %.2f)\n", k.format,
                a.fit.a_per_s, a.fit.a_stderr, a.level.value, b.fit.a_per_s, b.fit.a_stderr, b.level.value);
    EXPECT_EQ(a.set.video_reader, "libav");
    EXPECT_EQ(b.set.video_reader, "opencv");
    EXPECT_EQ(a.set.frames_read, b.set.frames_read);
    EXPECT_LT(std::abs(a.fit.a_per_s - b.fit.a_per_s), b.fit.a_stderr) << k.format;
    EXPECT_GE(a.fit.a_per_s, b.fit.a_ci95[0]);
    EXPECT_LE(a.fit.a_per_s, b.fit.a_ci95[1]);
    EXPECT_LT(a.fit.a_ci95[0], k.a);
    EXPECT_GT(a.fit.a_ci95[1], k.a);
    fs::remove(v);
  }
}
