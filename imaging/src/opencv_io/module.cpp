// The OpenCV I/O module (../opencv_io.hpp): cv::imread/imwrite,
// cv::VideoCapture and cv::VideoWriter on the FFmpeg backend. Built as a
// shared module that imaging loads with dlopen only when one of these is
// needed; the only code that links libopencv_imgcodecs and libopencv_videoio.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "../opencv_io.hpp"

namespace selfcharge::imaging::detail {
namespace {

class Capture final : public CvCapture {
 public:
  bool open(const std::string& path) { return cap_.open(path, cv::CAP_FFMPEG) && cap_.isOpened(); }
  bool read(cv::Mat& frame) override { return cap_.read(frame); }
  double pos_msec() const override { return cap_.get(cv::CAP_PROP_POS_MSEC); }
  double frame_count() const override { return cap_.get(cv::CAP_PROP_FRAME_COUNT); }
  double fps() const override { return cap_.get(cv::CAP_PROP_FPS); }

 private:
  mutable cv::VideoCapture cap_;
};

class Writer final : public CvWriter {
 public:
  bool open(const std::string& path, int fourcc, double fps, cv::Size size, bool color) {
    return w_.open(path, cv::CAP_FFMPEG, fourcc, fps, size, color);
  }
  void write(const cv::Mat& frame) override { w_.write(frame); }
  void set_quality(double q) override { w_.set(cv::VIDEOWRITER_PROP_QUALITY, q); }
  void release() override { w_.release(); }

 private:
  cv::VideoWriter w_;
};

cv::Mat imread(const std::string& path, int flags) { return cv::imread(path, flags); }
bool imwrite(const std::string& path, const cv::Mat& image) { return cv::imwrite(path, image); }

std::unique_ptr<CvCapture> open_capture(const std::string& path) {
  auto c = std::make_unique<Capture>();
  if (!c->open(path)) return nullptr;
  return c;
}

std::unique_ptr<CvWriter> open_writer(const std::string& path, int fourcc, double fps, cv::Size size,
                                      bool color) {
  auto w = std::make_unique<Writer>();
  if (!w->open(path, fourcc, fps, size, color)) return nullptr;
  return w;
}

static_assert(fourcc('M', 'J', 'P', 'G') == 0x47504A4D, "fourcc as cv::VideoWriter::fourcc");
static_assert(kImreadUnchanged == cv::IMREAD_UNCHANGED, "IMREAD_UNCHANGED");

const OpenCvIo kIo{kOpenCvIoAbi, &imread, &imwrite, &open_capture, &open_writer};

}  // namespace
}  // namespace selfcharge::imaging::detail

extern "C" __attribute__((visibility("default"))) const selfcharge::imaging::detail::OpenCvIo*
selfcharge_opencv_io() {
  return &selfcharge::imaging::detail::kIo;
}
