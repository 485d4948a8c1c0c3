// The libav video reader against the OpenCV one (cv::VideoCapture, the
// independent reference: another decoding route through swscale's YUV -> BGR
// and OpenCV's BGR -> gray), thread-count independence of the decoded planes,
// and corrupt input. One-frame windows make each "superposition" one decoded
// frame, so frames are compared through the public API.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "selfcharge/core/error.hpp"
#include "selfcharge/imaging/imaging.hpp"
#include "selfcharge/imaging/synth.hpp"
#include "video_files.hpp"

namespace fs = std::filesystem;
using namespace selfcharge;
using namespace selfcharge::imaging;
using namespace selfcharge::imaging::testing;

namespace {

std::string make_video(const fs::path& dir, const std::string& format, double seconds = 1.0) {
  SynthOptions o;
  o.width = 160;
  o.height = 120;
  o.h0_px = 5;
  o.h1_px = 15;
  o.duration_s = seconds;
  o.format = format;
  const auto p = (dir / (format == "h264" ? "v.mkv" : "v.avi")).string();
  synthesize(p, o);
  return p;
}

// Every decoded frame as its own window (repeats kept: the readers must agree
// frame for frame).
SuperpositionSet frames_of(const std::string& v, VideoReader reader, int threads = 0) {
  SuperpositionOptions o;
  o.window_s = 1.0 / 110.0;
  o.video_reader = reader;
  o.decode_threads = threads;
  o.keep_repeated_frames = true;
  return superpose(v, o);
}

struct Diff {
  double max_abs = 0, mean = 0, mean_abs = 0;
};
Diff diff(const SuperpositionSet& a, const SuperpositionSet& b) {
  Diff d;
  double n = 0;
  for (std::size_t k = 0; k < a.images.size(); ++k)
    for (std::size_t i = 0; i < a.images[k].pixels.size(); ++i) {
      const double e = a.images[k].pixels[i] - b.images[k].pixels[i];
      d.max_abs = std::max(d.max_abs, std::abs(e));
      d.mean += e;
      d.mean_abs += std::abs(e);
      ++n;
    }
  d.mean /= n;
  d.mean_abs /= n;
  return d;
}

bool identical(const SuperpositionSet& a, const SuperpositionSet& b) {
  if (a.images.size() != b.images.size()) return false;
  for (std::size_t k = 0; k < a.images.size(); ++k)
    if (a.images[k].pixels != b.images[k].pixels || a.t_mid_s[k] != b.t_mid_s[k]) return false;
  return true;
}

// `t_tol_s`: MKV stores ms ticks, and OpenCV's reader reports the frames
// flushed from an H.264 decoder at the end at 0 ms, which the clock repairs
// by 1/fps; libav gives their container times.
void expect_same_accounting(const SuperpositionSet& a, const SuperpositionSet& b, double t_tol_s = 1e-9) {
  EXPECT_EQ(a.frames_read, b.frames_read);
  EXPECT_EQ(a.frames_announced, b.frames_announced);
  EXPECT_EQ(a.frames_missing, b.frames_missing);
  EXPECT_EQ(a.timestamp_gaps, b.timestamp_gaps);
  EXPECT_EQ(a.truncated, b.truncated);
  EXPECT_NEAR(a.fps, b.fps, 1e-9);
  EXPECT_NEAR(a.duration_s, b.duration_s, 1e-9);
  ASSERT_EQ(a.t_mid_s.size(), b.t_mid_s.size());
  for (std::size_t k = 0; k < a.t_mid_s.size(); ++k) EXPECT_NEAR(a.t_mid_s[k], b.t_mid_s[k], t_tol_s) << k;
}

// A 2 s MJPEG video in `dir` with the bytes from `from_percent` to
// `to_percent` of its length replaced by seeded noise: bad.avi.
std::string damaged_mjpg(const fs::path& dir, std::size_t from_percent, std::size_t to_percent, unsigned seed) {
  const auto bad = (dir / "bad.avi").string();
  copy_with_noise(make_video(dir, "mjpg", 2.0), bad, from_percent, to_percent, seed);
  return bad;
}

// The InputError message of each reader for `file`, libav's first (empty:
// that reader read the file).
struct ReaderErrors {
  std::string libav, opencv;
};
ReaderErrors reader_errors(const std::string& file) {
  SuperpositionOptions o;
  ReaderErrors e;
  o.video_reader = VideoReader::Libav;
  e.libav = input_error([&] { superpose(file, o); });
  o.video_reader = VideoReader::OpenCV;
  e.opencv = input_error([&] { superpose(file, o); });
  return e;
}
}  // namespace

// MJPEG is full-range YUV (yuvj420p): the Y plane is the gray image; OpenCV's
// route (chroma upsampled, YUV -> BGR in swscale's fixed point, BGR -> gray)
// returns it up to its rounding. The synthetic scene is gray (Cb = Cr = 128),
// so any difference is rounding, bounded by 2 levels; on average it cancels.
TEST(VideoReader, LibavLumaMatchesOpenCVGrayOnMjpg) {
  auto d = scratch_dir("vr_mjpg");
  const auto v = make_video(d, "mjpg");
  const auto a = frames_of(v, VideoReader::Libav), b = frames_of(v, VideoReader::OpenCV);
  EXPECT_EQ(a.video_reader, "libav");
  EXPECT_EQ(b.video_reader, "opencv");
  EXPECT_EQ(a.frames_read, 110);
  expect_same_accounting(a, b);
  ASSERT_EQ(a.images.size(), b.images.size());
  const Diff e = diff(a, b);
  RecordProperty("max_abs_diff", std::to_string(e.max_abs));
  RecordProperty("mean_diff", std::to_string(e.mean));
  EXPECT_LE(e.max_abs, 2.0);
  EXPECT_LT(std::abs(e.mean), 0.05);
  EXPECT_LT(e.mean_abs, 0.5);
  fs::remove_all(d);
}

// H.264 from OpenCV's writer is limited range (yuv420p): the reader expands
// Y to 0..255 as swscale does, and then agrees with OpenCV's gray within 2
// levels. swscale's fixed-point path truncates where the reader rounds, so
// OpenCV's gray is lower by about half a level on average (measured 0.52).
// The coded values relate to the expanded ones by (Y - 16) * 255/219.
TEST(VideoReader, LimitedRangeLumaIsExpandedAsOpenCVDoes) {
  auto d = scratch_dir("vr_h264");
  const auto v = make_video(d, "h264");
  const auto a = frames_of(v, VideoReader::Libav), b = frames_of(v, VideoReader::OpenCV);
  expect_same_accounting(a, b, 1.5e-3);
  ASSERT_EQ(a.images.size(), b.images.size());
  const Diff e = diff(a, b);
  EXPECT_LE(e.max_abs, 2.0);
  EXPECT_LT(std::abs(e.mean), 0.75);
  SuperpositionOptions o;
  o.window_s = 1.0 / 110.0;
  o.keep_repeated_frames = true;
  o.luma = LumaMapping::Coded;
  const auto c = superpose(v, o);
  // Coded Y: expanded = (Y - 16) * 255 / 219 within rounding, compared on
  // one-frame windows (the ms clock puts two frames in some; clipping does
  // not commute with their mean).
  ASSERT_EQ(c.images.size(), a.images.size());
  double worst = 0;
  for (std::size_t k = 0; k < c.images.size(); ++k)
    if (c.frame_count[k] == 1)
    for (std::size_t i = 0; i < c.images[k].pixels.size(); ++i) {
      const double y = c.images[k].pixels[i];
      const double expanded = std::clamp((y - 16) * 255.0 / 219.0, 0.0, 255.0);
      worst = std::max(worst, std::abs(expanded - a.images[k].pixels[i]));
    }
  EXPECT_LE(worst, 0.5 + 1e-9);
  fs::remove_all(d);
}

TEST(VideoReader, DecodedPlanesDoNotDependOnTheThreadCount) {
  auto d = scratch_dir("vr_threads");
  for (const char* fmt : {"mjpg", "h264"}) {
    const auto v = make_video(d, fmt);
    const auto one = frames_of(v, VideoReader::Libav, 1);
    EXPECT_NE(one.decoder.find("single thread"), std::string::npos) << one.decoder;
    for (int n : {2, 3, 5}) {
      const auto many = frames_of(v, VideoReader::Libav, n);
      EXPECT_EQ(many.frames_read, one.frames_read) << fmt << " " << n;
      EXPECT_TRUE(identical(one, many)) << fmt << " with " << n << " threads (" << many.decoder << ")";
    }
  }
  fs::remove_all(d);
}

// Bytes of the middle of the file overwritten: packets there fail to decode.
// The libav reader refuses the file (bad input); cv::VideoCapture skips them (it retries up to 512 packets) and the
// clock shows the gap.
TEST(VideoReader, CorruptMiddleIsRefusedByLibavAndAGapForOpenCV) {
  auto d = scratch_dir("vr_corrupt");
  const auto bad = damaged_mjpg(d, 45, 50, 7);
  const ReaderErrors e = reader_errors(bad);
  // Refused either as packets that do not decode or, when the decoder
  // resynchronises only later, as a stream that stops early: exit 2 both.
  EXPECT_TRUE(e.libav.find("do not decode") != std::string::npos ||
              e.libav.find("truncated") != std::string::npos)
      << e.libav;
  EXPECT_NE(e.libav.find("bad.avi"), std::string::npos) << e.libav;
  if (e.opencv.empty()) {
    SuperpositionOptions o;
    o.video_reader = VideoReader::OpenCV;
    EXPECT_LT(superpose(bad, o).frames_read, 220);  // the skipped packets are missing
  }
  fs::remove_all(d);
}

// The second half garbage: the stream ends early for both readers, and the
// accounting calls it truncation, the same InputError (exit 2) as before.
TEST(VideoReader, GarbageToTheEndIsTruncationForBothReaders) {
  auto d = scratch_dir("vr_garbage");
  const ReaderErrors e = reader_errors(damaged_mjpg(d, 50, 100, 3));
  EXPECT_NE(e.libav.find("truncated"), std::string::npos) << e.libav;
  EXPECT_EQ(e.libav, e.opencv);
  fs::remove_all(d);
}

TEST(VideoReader, UnreadableInputIsOneInputError) {
  auto d = scratch_dir("vr_text");
  const auto txt = (d / "text.avi").string();
  {
    std::ofstream f(txt);
    for (int i = 0; i < 100; ++i) f << "this is not a video\n";
  }
  SuperpositionOptions o;
  for (VideoReader r : {VideoReader::Auto, VideoReader::Libav, VideoReader::OpenCV}) {
    o.video_reader = r;
    const std::string e = input_error([&] { superpose(txt, o); });
    EXPECT_NE(e.find("cannot decode"), std::string::npos) << to_string(r) << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos);
  }
  fs::remove_all(d);
}

// An RGB codec (Cinepak decodes to rgb24) has no luma plane: Auto falls back
// to OpenCV, Libav refuses with the pixel format named.
TEST(VideoReader, RgbCodecFallsBackToOpenCV) {
  auto d = scratch_dir("vr_rgb");
  const auto v = (d / "cinepak.avi").string();
  const std::string cmd = "ffmpeg -hide_banner -loglevel error -y -f lavfi -i "
                          "testsrc=size=64x48:rate=25:duration=1 -c:v cinepak -pix_fmt rgb24 " + v;
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  SuperpositionOptions o;
  const auto s = superpose(v, o);
  EXPECT_EQ(s.video_reader, "opencv");
  EXPECT_EQ(s.frames_read, 25);
  o.video_reader = VideoReader::Libav;
  const std::string e = input_error([&] { superpose(v, o); });
  EXPECT_NE(e.find("rgb24"), std::string::npos) << e;
  EXPECT_NE(e.find("SuperpositionOptions.video_reader"), std::string::npos) << e;
  fs::remove_all(d);
}

// MJPEG frames that inherit Huffman tables from the frame before them: the
// DHT segment of every third frame after the first few is turned into an
// APP9 segment of the same length (the decoder skips it), so that frame
// decodes with the tables left in its decoder instance. Decoded on several
// instances the tables would be another frame's; the reader notices the
// missing DHT and decodes the stream again on one instance, so the planes
// equal the single-threaded decode's.
TEST(VideoReader, MjpegFramesInheritingTablesDecodeAsOnOneThread) {
  auto d = scratch_dir("vr_dht");
  const auto v = (d / "opt.avi").string(), doctored = (d / "inherit.avi").string();
  const std::string cmd = "ffmpeg -hide_banner -loglevel error -y -f lavfi -i "
                          "testsrc=size=64x48:rate=110:duration=1 -c:v mjpeg -huffman optimal " + v;
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::string data = file_bytes(v);
  int frame = -1, changed = 0;
  for (std::size_t i = 0; i + 1 < data.size(); ++i) {
    const auto b0 = static_cast<unsigned char>(data[i]), b1 = static_cast<unsigned char>(data[i + 1]);
    if (b0 != 0xFF) continue;
    if (b1 == 0xD8) ++frame;
    if (b1 == 0xC4 && frame >= 4 && frame % 3 == 0) {
      data[i + 1] = static_cast<char>(0xE9);
      ++changed;
    }
  }
  ASSERT_GT(changed, 5);
  std::ofstream(doctored, std::ios::binary) << data;
  const auto one = frames_of(doctored, VideoReader::Libav, 1);
  const auto three = frames_of(doctored, VideoReader::Libav, 3);
  EXPECT_NE(three.decoder.find("packet-parallel 3"), std::string::npos) << three.decoder;
  EXPECT_EQ(one.frames_read, three.frames_read);
  EXPECT_EQ(one.decode_errors, three.decode_errors);
  EXPECT_TRUE(identical(one, three));
  // The tables do differ: decoded on fresh instances (the unmodified file's
  // frames) the doctored frames would not all come out the same.
  const auto plain = frames_of(v, VideoReader::Libav, 1);
  EXPECT_FALSE(identical(plain, one));
  fs::remove_all(d);
}
