#pragma once
// Video frames straight from FFmpeg's libav API (libavformat + libavcodec),
// private to imaging. It hands out the luma plane of each decoded frame as
// the gray image: for YUV/YUVJ pixel formats the Y plane is the gray image,
// so the BGR round trip of cv::VideoCapture (YUV -> BGR24 -> gray, two full
// passes per frame) is not needed. libav types stay in libav_reader.cpp.
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "selfcharge/imaging/imaging.hpp"

namespace selfcharge::imaging::detail {

struct LibavReaderOptions {
  int threads = 0;  // decoding threads, 0: one per core
  LumaMapping luma = LumaMapping::ExpandLimited;
};

class LibavReader {
 public:
  // Opens `path`. Throws InputError when FFmpeg cannot open it or it has no
  // video stream. `supported()` says whether the stream's pixel format has
  // an 8-bit luma plane (YUV/YUVJ/gray); the caller falls back otherwise.
  LibavReader(const std::string& path, const LibavReaderOptions& options);
  ~LibavReader();
  LibavReader(const LibavReader&) = delete;
  LibavReader& operator=(const LibavReader&) = delete;

  bool supported() const;
  std::string pixel_format() const;  // FFmpeg's name of the stream's pixel format
  std::string codec() const;
  // How frames are decoded: "packet-parallel N" (intra-only codecs, N
  // decoder instances), "libavcodec threads N", or "single thread".
  std::string threading() const;

  // The container's rate (av_guess_frame_rate) and announced frame count
  // (nb_frames, else duration * rate), as cv::VideoCapture reports them.
  double container_fps() const;
  double announced_frames() const;

  // Next decoded frame's gray plane (CV_8U, owned); false at the end of the
  // stream. `pos_ms` receives its presentation time, ms from the stream's
  // start (NaN when the frame has none). Packets that fail to decode are
  // skipped and counted (decode_errors()): the frame accounting then sees a
  // gap in the timestamps, as with cv::VideoCapture, which skips them too.
  bool next(cv::Mat* gray, double* pos_ms);
  int decode_errors() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace selfcharge::imaging::detail
