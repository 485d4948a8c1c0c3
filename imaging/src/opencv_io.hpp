#pragma once
// OpenCV's image codecs and video I/O (libopencv_imgcodecs, libopencv_videoio)
// behind a module loaded with dlopen on first use, private to imaging.
//
// Why: those two libraries brought 81 of the 265 shared libraries the CLI
// loaded at start that nothing else needs (GDAL, GStreamer, …; their whole
// closures are 140 and 244 libraries): ~0.13 s of dynamic linking per
// process (`selfcharge --version` 0.22 -> 0.09 s; ldd, LD_DEBUG=statistics,
// perf; docs/analyze_speed.md), while a video read by the libav reader needs
// neither of them.
// They are used only for image-sequence frames (imread), the OpenCV video
// reader (`video_reader` opencv, or the fallback for pixel formats without a
// luma plane) and synth's writers, so only those paths load the module.
//
// The module (selfcharge_opencv_io.so, built from opencv_io/module.cpp with
// the same compiler and the same OpenCV) is looked up beside the executable
// first (<exe dir>/<SELFCHARGE_OPENCV_IO_RELDIR>, the layout of both the
// build tree and an install), then in the build tree and the install prefix.
#include <memory>
#include <opencv2/core.hpp>
#include <string>

namespace selfcharge::imaging::detail {

// A cv::VideoCapture on the FFmpeg backend.
class CvCapture {
 public:
  virtual ~CvCapture() = default;
  virtual bool read(cv::Mat& frame) = 0;  // false (or an empty frame) at the end
  virtual double pos_msec() const = 0;    // CAP_PROP_POS_MSEC of the frame just read
  virtual double frame_count() const = 0;  // CAP_PROP_FRAME_COUNT
  virtual double fps() const = 0;          // CAP_PROP_FPS
};

// A cv::VideoWriter on the FFmpeg backend.
class CvWriter {
 public:
  virtual ~CvWriter() = default;
  virtual void write(const cv::Mat& frame) = 0;
  virtual void set_quality(double q) = 0;  // VIDEOWRITER_PROP_QUALITY
  virtual void release() = 0;
};

// The module's entry points. Bumped whenever this struct changes, so a stale
// module is refused instead of called wrongly.
inline constexpr int kOpenCvIoAbi = 1;
struct OpenCvIo {
  int abi = 0;
  cv::Mat (*imread)(const std::string& path, int flags) = nullptr;  // cv::imread
  bool (*imwrite)(const std::string& path, const cv::Mat& image) = nullptr;  // cv::imwrite
  // Null when OpenCV cannot open the file.
  std::unique_ptr<CvCapture> (*open_capture)(const std::string& path) = nullptr;
  // `fourcc` as cv::VideoWriter::fourcc; null when the writer does not open.
  std::unique_ptr<CvWriter> (*open_writer)(const std::string& path, int fourcc, double fps,
                                           cv::Size size, bool color) = nullptr;
};

// The loaded module (loaded once, thread-safe). Throws RuntimeError (exit 1)
// naming the paths tried when it cannot be found or loaded.
const OpenCvIo& opencv_io();

// cv::VideoWriter::fourcc without videoio.
constexpr int fourcc(char c1, char c2, char c3, char c4) {
  return (c1 & 255) + ((c2 & 255) << 8) + ((c3 & 255) << 16) + ((c4 & 255) << 24);
}

// cv::IMREAD_UNCHANGED (imgcodecs.hpp), without the header.
inline constexpr int kImreadUnchanged = -1;

}  // namespace selfcharge::imaging::detail
