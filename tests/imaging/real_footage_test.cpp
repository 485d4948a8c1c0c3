// Real-footage handling of superpose(): drop-frame and gapped videos made by
// FFmpeg with known frame slots, truncation judged from the stream, repeated
// frames, orientation and 12-bit data in 16-bit files. The truth of each case
// is how the file was made (which slots were coded, which pixels were set).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "selfcharge/core/error.hpp"
#include "selfcharge/imaging/imaging.hpp"
#include "video_files.hpp"

namespace fs = std::filesystem;
using namespace selfcharge;
using namespace selfcharge::imaging;
using namespace selfcharge::imaging::testing;

namespace {
bool have_ffmpeg() { return std::system("ffmpeg -hide_banner -loglevel error -version >/dev/null 2>&1") == 0; }
void ffmpeg(const std::string& args) {
  const std::string cmd = "ffmpeg -hide_banner -loglevel error -y " + args;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
}
// 25 fps test pattern, 4 s = 100 slots; `select` keeps the slots it names and
// -fps_mode passthrough keeps their timestamps, so the AVI muxer fills the
// others with null chunks (as drop-frame capture software does) while MKV
// simply has a gap.
const char* kSource = "-f lavfi -i testsrc=size=64x48:rate=25:duration=4 ";
}  // namespace

TEST(RealFootage, DropFrameAviWithNullChunksIsNotTruncated) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg not installed";
  auto d = scratch_dir("rf_drop");
  const auto v = (d / "drop.avi").string();
  // Every 6th slot coded (17 of 97 index entries), like the 68-of-444 Cinepak
  // file of the drop tower; the rest are null chunks.
  ffmpeg(std::string(kSource) + "-vf \"select='not(mod(n,6))'\" -fps_mode passthrough -c:v cinepak -pix_fmt rgb24 " + v);
  SuperpositionOptions o;
  o.window_s = 0.48;  // 12 slots, 2 coded frames per window
  const auto s = superpose(v, o);
  EXPECT_FALSE(s.truncated);
  EXPECT_EQ(s.frames_read, 17);
  EXPECT_EQ(s.frames_announced, 97);
  EXPECT_EQ(s.frames_missing, 97 - 17);  // 16 gaps of 5 slots
  EXPECT_EQ(s.timestamp_gaps, 16);
  EXPECT_NEAR(s.fps, 25.0, 1e-6);        // the camera's rate, not that of the coded frames
  EXPECT_NEAR(s.duration_s, 97 / 25.0, 1e-6);
  EXPECT_NEAR(s.stream_end_s, s.duration_s, 1e-6);
  // Windows [0, 0.48), ... up to 3.84: all 8 complete, frames at their true times.
  ASSERT_EQ(s.images.size(), 8u);
  for (int n : s.frame_count) EXPECT_EQ(n, 2);
  EXPECT_NEAR(s.t_mid_s[0], (0 + 6) / 2.0 / 25.0, 1e-6);
  bool noted = false;
  for (const auto& n : s.notes) noted |= n.find("no coded frame") != std::string::npos;
  EXPECT_TRUE(noted);
  fs::remove_all(d);
}

TEST(RealFootage, GapInTimestampsIsCountedNotTruncation) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg not installed";
  auto d = scratch_dir("rf_gap");
  const auto v = (d / "gap.mkv").string();
  // Slots 40..59 missing: one 0.84 s gap, 20 frames.
  ffmpeg(std::string(kSource) + "-vf \"select='not(between(n,40,59))'\" -fps_mode passthrough -c:v mjpeg " + v);
  SuperpositionOptions o;
  const auto s = superpose(v, o);
  EXPECT_FALSE(s.truncated);
  EXPECT_EQ(s.frames_read, 80);
  EXPECT_EQ(s.timestamp_gaps, 1);
  EXPECT_EQ(s.frames_missing, 20);
  // 0.2 s windows of 5 slots: the two windows inside the gap hold no frame
  // and are absent; the ones around it are complete.
  EXPECT_EQ(s.images.size(), 16u);
  fs::remove_all(d);
}

TEST(RealFootage, TruncatedFileIsJudgedFromItsLastTimestamp) {
  if (!have_ffmpeg()) GTEST_SKIP() << "ffmpeg not installed";
  auto d = scratch_dir("rf_trunc");
  const auto v = (d / "full.avi").string(), cut = (d / "cut.avi").string();
  ffmpeg(std::string(kSource) + "-c:v mjpeg " + v);
  {
    const std::string data = file_bytes(v);
    std::ofstream(cut, std::ios::binary) << data.substr(0, data.size() / 2);
  }
  SuperpositionOptions o;
  const auto full = superpose(v, o);
  EXPECT_FALSE(full.truncated);
  EXPECT_EQ(full.frames_missing, 0);
  const std::string msg = input_error([&] { superpose(cut, o); });
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  EXPECT_NE(msg.find("SuperpositionOptions.allow_truncated"), std::string::npos) << msg;
  o.allow_truncated = true;
  const auto s = superpose(cut, o);
  EXPECT_TRUE(s.truncated);
  EXPECT_LT(s.stream_end_s, 0.75 * s.duration_s);
  fs::remove_all(d);
}

TEST(RealFootage, RepeatedFramesAreCountedAndLeftOutOfTheWindows) {
  // Frames 0..43 at 110 fps, each value i; frames 5, 6 and 30 are exact
  // copies of their predecessor (a capture program repeating a frame).
  auto d = scratch_dir("rf_rep");
  for (int i = 0; i < 44; ++i) {
    const int v = (i == 5 || i == 6) ? 4 : (i == 30 ? 29 : i);
    cv::Mat m(8, 6, CV_8U, cv::Scalar(v));
    cv::imwrite((d / cv::format("f_%04d.png", i)).string(), m);
  }
  SuperpositionOptions o;
  o.fps = 110;
  const auto s = superpose(d.string(), o);
  EXPECT_EQ(s.frames_read, 44);
  EXPECT_EQ(s.frames_repeated, 3);
  ASSERT_EQ(s.images.size(), 2u);
  EXPECT_EQ(s.frame_count[0], 20);  // 22 slots, 2 repeats
  EXPECT_EQ(s.frame_count[1], 21);
  // Window 0 mean over the distinct frames: (sum 0..21 - 5 - 6) / 20.
  EXPECT_NEAR(s.images[0].at(0, 0), (231.0 - 11.0) / 20.0, 1e-4);
  SuperpositionOptions keep = o;
  keep.keep_repeated_frames = true;
  const auto k = superpose(d.string(), keep);
  EXPECT_EQ(k.frame_count[0], 22);
  EXPECT_EQ(k.frames_repeated, 3);
  fs::remove_all(d);
}

TEST(Orientation, RotationsAndFlipsMoveAKnownPixel) {
  // A 6 x 4 (w x h) frame, all 0 except one pixel (x = 1, y = 0) = 200.
  auto d = scratch_dir("rf_rot");
  cv::Mat m(4, 6, CV_8U, cv::Scalar(0));
  m.at<unsigned char>(0, 1) = 200;
  for (int i = 0; i < 2; ++i) cv::imwrite((d / cv::format("f_%d.png", i)).string(), m);
  struct Case {
    int rot;
    Flip flip;
    int w, h, x, y;
  };
  // Clockwise rotation by 90 of (x, y) in a W x H frame: (H-1-y, x) in H x W.
  for (const Case& c : {Case{0, Flip::None, 6, 4, 1, 0}, Case{90, Flip::None, 4, 6, 3, 1},
                        Case{180, Flip::None, 6, 4, 4, 3}, Case{270, Flip::None, 4, 6, 0, 4},
                        Case{0, Flip::Horizontal, 6, 4, 4, 0}, Case{0, Flip::Vertical, 6, 4, 1, 3},
                        Case{90, Flip::Vertical, 4, 6, 3, 4}}) {
    SuperpositionOptions o;
    o.fps = 10;
    o.window_s = 0.2;
    o.rotate_deg = c.rot;
    o.flip = c.flip;
    const auto s = superpose(d.string(), o);
    SCOPED_TRACE(std::to_string(c.rot) + " " + to_string(c.flip));
    ASSERT_EQ(s.images.size(), 1u);
    const Image& im = s.images[0];
    ASSERT_EQ(im.width, c.w);
    ASSERT_EQ(im.height, c.h);
    EXPECT_FLOAT_EQ(im.at(c.x, c.y), 200.0f);
  }
  SuperpositionOptions bad;
  bad.fps = 10;
  bad.rotate_deg = 45;
  const std::string msg = input_error([&] { superpose(d.string(), bad); });
  EXPECT_NE(msg.find("SuperpositionOptions.rotate_deg"), std::string::npos) << msg;
  EXPECT_EQ(parse_flip("v"), Flip::Vertical);
  EXPECT_THROW(parse_flip("diagonal"), InputError);
  fs::remove_all(d);
}

TEST(BitDepth, TwelveBitDataInSixteenBitFilesIsDetected) {
  // Low-aligned (values 0..4095) and high-aligned (the same << 4) 12-bit data.
  for (bool high : {false, true}) {
    auto d = scratch_dir(high ? "rf_b12h" : "rf_b12l");
    for (int i = 0; i < 4; ++i) {
      cv::Mat m(8, 8, CV_16U);
      for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
          const int v = (x * 512 + y * 64 + i * 7) % 4096;
          m.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(high ? v << 4 : v);
        }
      m.at<std::uint16_t>(0, 0) = static_cast<std::uint16_t>(high ? 4095 << 4 : 4095);
      cv::imwrite((d / cv::format("f_%d.png", i)).string(), m);
    }
    SuperpositionOptions o;
    o.fps = 10;
    o.window_s = 0.4;
    const auto s = superpose(d.string(), o);
    SCOPED_TRACE(high ? "high" : "low");
    EXPECT_EQ(s.bit_depth, 16);
    EXPECT_EQ(s.effective_bit_depth, 12);
    EXPECT_EQ(s.bit_alignment, high ? "high" : "low");
    EXPECT_DOUBLE_EQ(s.gray_max, high ? 65535.0 : 4095.0);
    fs::remove_all(d);
  }
  // Full 16-bit data stays 16.
  auto d = scratch_dir("rf_b16");
  for (int i = 0; i < 2; ++i) {
    cv::Mat m(4, 4, CV_16U, cv::Scalar(1));
    m.at<std::uint16_t>(0, 0) = 65535;
    cv::imwrite((d / cv::format("f_%d.png", i)).string(), m);
  }
  SuperpositionOptions o;
  o.fps = 10;
  EXPECT_EQ(superpose(d.string(), o).effective_bit_depth, 16);
  fs::remove_all(d);
}

TEST(Superposition, ErrorMessagesNameOptionFieldsNotFlags) {
  auto d = scratch_dir("rf_msg");
  cv::imwrite((d / "f_0.png").string(), cv::Mat(4, 4, CV_8U, cv::Scalar(1)));
  SuperpositionOptions o;  // no fps for an image sequence
  std::string msg = input_error([&] { superpose(d.string(), o); });
  EXPECT_NE(msg.find("SuperpositionOptions.fps must be > 0 for an image sequence"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("--"), std::string::npos) << msg;
  o.fps = 10;
  o.window_s = -1;
  msg = input_error([&] { superpose(d.string(), o); });
  EXPECT_NE(msg.find("SuperpositionOptions.window_s"), std::string::npos) << msg;
  fs::remove_all(d);
}
