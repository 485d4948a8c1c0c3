#pragma once
// An 8-bit BGR image as PNG bytes, with libpng directly rather than through
// OpenCV's imgcodecs, which with videoio cost every run ~0.13 s of loading
// shared libraries (docs/analyze_speed.md). The settings are those cv::imencode(".png")
// uses without parameters (OpenCV 4.6, grfmt_png.cpp PngEncoder::write): the
// Sub filter, zlib level 1 (Z_BEST_SPEED), the Z_RLE strategy, BGR order; so
// the bytes are those imencode gives (tests/imaging/superpose_test.cpp
// compares them).
#include <opencv2/core.hpp>
#include <string>

namespace selfcharge::imaging::detail {

// Empty when libpng fails. `bgr8` must be CV_8UC3.
std::string encode_png_bgr8(const cv::Mat& bgr8);

}  // namespace selfcharge::imaging::detail
