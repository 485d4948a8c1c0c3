// PNG encoding with libpng (png_writer.hpp).
#include "png_writer.hpp"

#include <png.h>
#include <zlib.h>

#include <vector>

namespace selfcharge::imaging::detail {

namespace {

struct PngSink {
  std::string bytes;
  bool failed = false;
};
void png_sink_write(png_structp png, png_bytep data, png_size_t n) {
  auto* sink = static_cast<PngSink*>(png_get_io_ptr(png));
  try {
    sink->bytes.append(reinterpret_cast<const char*>(data), n);
  } catch (...) {
    sink->failed = true;
  }
  // libpng's own error path (a longjmp), outside the handler.
  if (sink->failed) png_error(png, "out of memory");
}
void png_sink_flush(png_structp) {}

// Returns false when libpng fails. No C++ object with a destructor lives
// across the setjmp below (libpng reports errors by longjmp).
bool png_encode_bgr8(const cv::Mat& img, PngSink* sink, png_bytep* rows) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  bool ok = false;
  if (info && setjmp(png_jmpbuf(png)) == 0) {
    png_set_write_fn(png, sink, png_sink_write, png_sink_flush);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
    png_set_compression_level(png, Z_BEST_SPEED);
    png_set_compression_strategy(png, Z_RLE);
    png_set_IHDR(png, info, static_cast<png_uint_32>(img.cols), static_cast<png_uint_32>(img.rows), 8,
                 PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    png_set_bgr(png);
    png_write_image(png, rows);
    png_write_end(png, info);
    ok = true;
  }
  png_destroy_write_struct(&png, info ? &info : nullptr);
  return ok && !sink->failed;
}

}  // namespace

std::string encode_png_bgr8(const cv::Mat& bgr8) {
  CV_Assert(bgr8.type() == CV_8UC3);
  std::vector<png_bytep> rows(static_cast<std::size_t>(bgr8.rows));
  for (int y = 0; y < bgr8.rows; ++y) rows[static_cast<std::size_t>(y)] = const_cast<png_bytep>(bgr8.ptr(y));
  PngSink sink;
  if (!png_encode_bgr8(bgr8, &sink, rows.data())) return {};
  return std::move(sink.bytes);
}

}  // namespace selfcharge::imaging::detail
