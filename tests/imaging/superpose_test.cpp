// Superposition windows on frame sequences whose pixel values encode the frame
// index, so window means and maxima are known exactly.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "png_writer.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/imaging/imaging.hpp"
#include "video_files.hpp"

namespace fs = std::filesystem;
using namespace selfcharge;
using namespace selfcharge::imaging;

namespace {
fs::path frames_dir(const std::string& name, int n, bool sixteen) {
  const fs::path d = selfcharge::imaging::testing::scratch_dir("sp_" + name);
  for (int i = 0; i < n; ++i) {
    cv::Mat m(8, 6, sixteen ? CV_16U : CV_8U, cv::Scalar(sixteen ? i * 1000 : i));
    cv::imwrite((d / cv::format("f_%04d.png", i)).string(), m);
  }
  return d;
}
}  // namespace

TEST(Superposition, MeanOverWindowsOfNominalFramesDropsPartialLastWindow) {
  // 110 fps, 0.2 s windows = 22 frames; 50 frames = 2 full windows + 6 frames.
  auto d = frames_dir("mean", 50, false);
  SuperpositionOptions o;
  o.fps = 110;
  auto s = superpose(d.string(), o);
  ASSERT_EQ(s.images.size(), 2u);
  EXPECT_EQ(s.frames_read, 50);
  EXPECT_EQ(s.frames_used, 44);
  EXPECT_EQ(s.dropped_partial_windows, 1);
  EXPECT_EQ(s.time_source, "nominal");
  EXPECT_NEAR(s.images[0].at(3, 4), 10.5, 1e-5);  // mean of 0..21
  EXPECT_NEAR(s.images[1].at(0, 0), 32.5, 1e-5);  // mean of 22..43
  EXPECT_NEAR(s.t_mid_s[0], 10.5 / 110, 1e-12);
  EXPECT_EQ(s.bit_depth, 8);
  fs::remove_all(d);
}

TEST(Superposition, SixteenBitMaxModeAndPrintfPattern) {
  auto d = frames_dir("max16", 44, true);
  SuperpositionOptions o;
  o.fps = 110;
  o.combine = Combine::Max;
  auto s = superpose((d / "f_%04d.png").string(), o);
  ASSERT_EQ(s.images.size(), 2u);
  EXPECT_EQ(s.input_kind, "pattern");
  EXPECT_EQ(s.bit_depth, 16);
  EXPECT_FLOAT_EQ(s.images[0].at(0, 0), 21000.0f);  // 16-bit values survive (IMREAD_UNCHANGED)
  EXPECT_FLOAT_EQ(s.images[1].at(0, 0), 43000.0f);
  fs::remove_all(d);
}

TEST(Superposition, T0SkipsEarlyFrames) {
  auto d = frames_dir("t0", 66, false);
  SuperpositionOptions o;
  o.fps = 110;
  o.t0_s = 0.2;  // skip the first 22 frames
  auto s = superpose(d.string(), o);
  ASSERT_EQ(s.images.size(), 2u);
  EXPECT_NEAR(s.images[0].at(0, 0), 32.5, 1e-5);
  EXPECT_NEAR(s.t_start_s[0], 0.2, 1e-12);
  fs::remove_all(d);
}

TEST(Superposition, BadInputsAreInputErrors) {
  SuperpositionOptions o;
  o.fps = 110;
  auto empty = fs::temp_directory_path() / ("selfcharge_sp_empty" + std::to_string(getpid()));
  fs::create_directories(empty);
  EXPECT_THROW(superpose(empty.string(), o), InputError);
  EXPECT_THROW(superpose("/nonexistent/video.avi", o), InputError);
  auto d = frames_dir("bad", 30, false);
  SuperpositionOptions shortw = o;
  shortw.window_s = 0.005;  // shorter than 1/110 s
  EXPECT_THROW(superpose(d.string(), shortw), InputError);
  SuperpositionOptions nofps;
  EXPECT_THROW(superpose(d.string(), nofps), InputError);  // sequences need --fps
  fs::remove_all(d);
  fs::remove_all(empty);
}

// superpositions.png is encoded with libpng directly (imaging/src/png_writer.hpp,
// so analyze need not load OpenCV's imgcodecs); its bytes must be those of
// cv::imencode(".png"), which wrote the file before. A strip-like image: flat
// areas, gradients, noise, lines and text.
TEST(Strip, PngBytesAreThoseOfOpenCvsEncoder) {
  cv::Mat img(181, 397, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::RNG rng(7);
  cv::Mat noise(120, 300, CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  noise.copyTo(img(cv::Rect(10, 30, 300, 120)));
  for (int y = 0; y < img.rows; ++y) img.at<cv::Vec3b>(y, 350) = cv::Vec3b(0, static_cast<uchar>(y), 255);
  cv::line(img, {0, 160}, {396, 170}, cv::Scalar(255, 128, 0), 2);
  cv::putText(img, "t = 1.0 s", {12, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  std::vector<uchar> ref;
  ASSERT_TRUE(cv::imencode(".png", img, ref));
  const std::string mine = detail::encode_png_bgr8(img);
  ASSERT_FALSE(mine.empty());
  EXPECT_EQ(mine.size(), ref.size());
  EXPECT_TRUE(mine == std::string(ref.begin(), ref.end()));
  // And it decodes to the image.
  const cv::Mat back = cv::imdecode(std::vector<uchar>(mine.begin(), mine.end()), cv::IMREAD_COLOR);
  ASSERT_EQ(back.size(), img.size());
  EXPECT_EQ(cv::norm(back, img, cv::NORM_INF), 0.0);
}
