// Frame reading and superposition. The only place frames are decoded.
#include <algorithm>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "selfcharge/core/error.hpp"
#include "selfcharge/imaging/imaging.hpp"

namespace fs = std::filesystem;

namespace selfcharge::imaging {

Combine parse_combine(const std::string& s) {
  if (s == "mean") return Combine::Mean;
  if (s == "max") return Combine::Max;
  if (s == "sum") return Combine::Sum;
  throw InputError("--combine must be mean, max or sum (got '" + s + "')");
}

const char* to_string(Combine c) {
  switch (c) {
    case Combine::Mean: return "mean";
    case Combine::Max: return "max";
    case Combine::Sum: return "sum";
  }
  return "?";
}

bool SuperpositionOptions::IsValid(std::string* error) const {
  auto bad = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!std::isfinite(window_s) || window_s <= 0) return bad("--window-s must be > 0");
  if (!std::isfinite(t0_s) || t0_s < 0) return bad("--t0-s must be >= 0");
  if (!std::isfinite(fps) || fps < 0) return bad("--fps must be > 0");
  return true;
}

namespace {

bool is_image_file(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e == ".png" || e == ".tif" || e == ".tiff" || e == ".bmp" || e == ".jpg" ||
         e == ".jpeg" || e == ".pgm" || e == ".ppm";
}

// Sequential frame source over the three input kinds.
class FrameReader {
 public:
  explicit FrameReader(const std::string& input) {
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
    // FFmpeg's own log (e.g. "[mjpeg] overread" on a truncated file) would break
    // the one-line error contract; OpenCV passes this level to av_log_set_level.
    setenv("OPENCV_FFMPEG_LOGLEVEL", "-8", 0);
    std::error_code ec;
    if (input.find('%') != std::string::npos) {
      kind_ = "pattern";
      pattern_ = input;
      char buf[4096];
      std::snprintf(buf, sizeof buf, pattern_.c_str(), 0);
      std::string f0 = buf;
      std::snprintf(buf, sizeof buf, pattern_.c_str(), 1);
      if (!fs::exists(f0) && fs::exists(buf)) pattern_start_ = 1;
      std::snprintf(buf, sizeof buf, pattern_.c_str(), pattern_start_);
      if (!fs::exists(buf))
        throw InputError("no frame matches the pattern " + input + " (tried " + buf + ")");
      return;
    }
    if (!fs::exists(input, ec)) throw InputError("input " + input + " does not exist");
    if (fs::is_directory(input, ec)) {
      kind_ = "directory";
      for (auto& e : fs::directory_iterator(input))
        if (e.is_regular_file() && is_image_file(e.path())) files_.push_back(e.path());
      std::sort(files_.begin(), files_.end());
      if (files_.empty())
        throw InputError("directory " + input +
                         " holds no image frames (.png, .tif, .tiff, .bmp, .jpg, .pgm)");
      return;
    }
    kind_ = "video";
    if (!cap_.open(input, cv::CAP_FFMPEG) || !cap_.isOpened())
      throw InputError("cannot decode " + input +
                       ": not a video file FFmpeg can read (corrupt, or wrong extension?)");
    announced_frames_ = cap_.get(cv::CAP_PROP_FRAME_COUNT);
    container_fps_ = cap_.get(cv::CAP_PROP_FPS);
  }

  const std::string& kind() const { return kind_; }
  double container_fps() const { return container_fps_; }
  double announced_frames() const { return announced_frames_; }

  // Next frame as a single-channel image of depth CV_8U or CV_16U; empty at the end.
  // `pos_ms` receives the container timestamp (videos) or NaN.
  cv::Mat next(double* pos_ms) {
    *pos_ms = std::nan("");
    cv::Mat raw;
    if (kind_ == "video") {
      if (!cap_.read(raw) || raw.empty()) return {};
      *pos_ms = cap_.get(cv::CAP_PROP_POS_MSEC);
    } else {
      std::string path;
      if (kind_ == "directory") {
        if (index_ >= files_.size()) return {};
        path = files_[index_].string();
      } else {
        char buf[4096];
        std::snprintf(buf, sizeof buf, pattern_.c_str(), static_cast<int>(index_) + pattern_start_);
        path = buf;
        if (!fs::exists(path)) return {};
      }
      ++index_;
      // IMREAD_UNCHANGED keeps 16-bit depth (DESIGN.md §3).
      raw = cv::imread(path, cv::IMREAD_UNCHANGED);
      if (raw.empty()) throw InputError("cannot decode frame " + path + " (corrupt image?)");
    }
    cv::Mat gray;
    if (raw.channels() == 3)
      cv::cvtColor(raw, gray, cv::COLOR_BGR2GRAY);
    else if (raw.channels() == 4)
      cv::cvtColor(raw, gray, cv::COLOR_BGRA2GRAY);
    else
      gray = raw;
    if (gray.depth() != CV_8U && gray.depth() != CV_16U)
      throw InputError("frame depth not supported (8- or 16-bit grayscale/colour expected)");
    return gray;
  }

 private:
  std::string kind_, pattern_;
  int pattern_start_ = 0;
  std::vector<fs::path> files_;
  std::size_t index_ = 0;
  cv::VideoCapture cap_;
  double announced_frames_ = 0, container_fps_ = 0;
};

// Decodes ahead on a second thread: decoding (FFmpeg/imread + gray) and the
// window arithmetic then overlap, which lifts analyze from ~60% to near the
// throughput of decoding alone on two cores (bench/analyze). Frames still
// arrive strictly in order; an exception in the decoder reaches the caller
// after the frames decoded before it.
class Prefetcher {
 public:
  explicit Prefetcher(FrameReader& r, std::size_t depth = 8) : r_(r), depth_(depth) {
    th_ = std::thread([this] { run(); });
  }
  ~Prefetcher() {
    {
      std::lock_guard<std::mutex> l(m_);
      stop_ = true;
    }
    cv_.notify_all();
    th_.join();
  }
  Prefetcher(const Prefetcher&) = delete;
  Prefetcher& operator=(const Prefetcher&) = delete;

  cv::Mat next(double* pos_ms) {
    std::unique_lock<std::mutex> l(m_);
    cv_.wait(l, [&] { return !q_.empty() || done_; });
    if (q_.empty()) {
      if (err_) std::rethrow_exception(err_);
      return {};
    }
    auto item = std::move(q_.front());
    q_.pop_front();
    cv_.notify_all();
    *pos_ms = item.second;
    return item.first;
  }

 private:
  void run() {
    try {
      for (;;) {
        double p;
        cv::Mat m = r_.next(&p);
        std::unique_lock<std::mutex> l(m_);
        cv_.wait(l, [&] { return q_.size() < depth_ || stop_; });
        if (stop_) return;
        if (m.empty()) {
          done_ = true;
          cv_.notify_all();
          return;
        }
        q_.emplace_back(std::move(m), p);
        cv_.notify_all();
      }
    } catch (...) {
      std::lock_guard<std::mutex> l(m_);
      err_ = std::current_exception();
      done_ = true;
      cv_.notify_all();
    }
  }
  FrameReader& r_;
  std::size_t depth_;
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<std::pair<cv::Mat, double>> q_;
  bool done_ = false, stop_ = false;
  std::exception_ptr err_;
  std::thread th_;
};

Image to_image(const cv::Mat& m32) {
  Image img;
  img.width = m32.cols;
  img.height = m32.rows;
  img.pixels.assign(m32.ptr<float>(0), m32.ptr<float>(0) + m32.total());
  return img;
}

}  // namespace

SuperpositionSet superpose(const std::string& input, const SuperpositionOptions& opt,
                           const std::function<void(int)>& on_frame) {
  std::string err;
  if (!opt.IsValid(&err)) throw InputError(err);
  FrameReader reader(input);
  SuperpositionSet out;
  out.input_kind = reader.kind();

  // Clock: --fps (nominal) if given; else container timestamps for videos.
  bool nominal = opt.fps > 0;
  double fps = opt.fps;
  if (!nominal) {
    if (reader.kind() != "video")
      throw InputError("image sequences carry no timestamps: pass --fps (the paper's camera ran at 110)");
    fps = reader.container_fps();
  }
  out.time_source = nominal ? "nominal" : "container";

  const double W = opt.window_s;
  if (fps > 0 && W * fps < 1.0 - 1e-9)
    throw InputError("--window-s " + std::to_string(W) + " is shorter than one frame (1/fps = " +
                     std::to_string(1.0 / fps) + " s)");

  cv::Mat acc;
  // Per-frame row means over the ROI columns: sums and sums of squares per window.
  std::vector<double> rsum, rsum2;
  std::vector<float> frows;
  cv::Mat rowmean;
  int in_window = 0;
  long current = -1;  // window index being accumulated
  double tsum = 0;
  double last_t = -1;
  std::vector<double> frame_dt;
  int frames = 0;
  int type = -1;
  cv::Size size;

  auto flush = [&](long k) {
    if (in_window == 0) return;
    cv::Mat img;
    if (opt.combine == Combine::Mean)
      acc.convertTo(img, CV_32F, 1.0 / in_window);
    else
      acc.convertTo(img, CV_32F);
    out.images.push_back(to_image(img));
    out.t_start_s.push_back(opt.t0_s + static_cast<double>(k) * W);
    out.t_mid_s.push_back(tsum / in_window);
    out.frame_count.push_back(in_window);
    out.frames_used += in_window;
    if (opt.combine != Combine::Max) {
      std::vector<double> se(rsum.size());
      double n = in_window;
      for (std::size_t y = 0; y < se.size(); ++y) {
        double mean = rsum[y] / n;
        double var = n > 1 ? std::max(0.0, (rsum2[y] - n * mean * mean) / (n - 1)) : 0.0;
        se[y] = std::sqrt(var / n) * (opt.combine == Combine::Sum ? n : 1.0);
      }
      out.row_stderr.push_back(std::move(se));
    }
    if (opt.combine == Combine::Mean) out.frame_rows.push_back(std::move(frows));
    frows.clear();
    in_window = 0;
    tsum = 0;
  };

  bool container_clock_ok = true;
  int repaired_timestamps = 0;
  Prefetcher prefetch(reader);
  for (;;) {
    double pos_ms = std::nan("");
    cv::Mat f = prefetch.next(&pos_ms);
    if (f.empty()) break;
    if (type < 0) {
      type = f.type();
      size = f.size();
      out.bit_depth = f.depth() == CV_16U ? 16 : 8;
      out.gray_max = f.depth() == CV_16U ? 65535.0 : 255.0;
    } else if (f.type() != type || f.size() != size) {
      throw InputError("frame " + std::to_string(frames) + " of " + input +
                       " differs in size or bit depth from the first frame");
    }
    double t;
    if (nominal) {
      t = frames / fps;
    } else {
      // The container's presentation time of this frame. OpenCV reports the
      // position after read(); for FFmpeg that is the pts of the frame read.
      t = pos_ms / 1000.0;
      bool bad = !std::isfinite(t) || (frames > 0 && t <= last_t);
      if (bad && frames > 0 && container_clock_ok && fps > 0) {
        // FFmpeg reports 0 for the frames flushed from an H.264 decoder at the
        // end of a stream: continue the clock by one nominal interval and say so.
        t = last_t + 1.0 / fps;
        ++repaired_timestamps;
      } else if (bad) {
        container_clock_ok = false;
      }
      if (!container_clock_ok) {
        if (!(fps > 0))
          throw InputError("video " + input + " has no usable timestamps or frame rate: pass --fps");
        t = frames / fps;
      }
    }
    if (frames > 0) frame_dt.push_back(t - last_t);
    last_t = t;
    ++frames;
    if (on_frame) on_frame(frames);
    if (t + 1e-9 < opt.t0_s) continue;
    long k = static_cast<long>(std::floor((t - opt.t0_s) / W + 1e-9));
    if (k != current) {
      flush(current);
      current = k;
      acc = cv::Mat::zeros(size, CV_32F);
      rsum.assign(static_cast<std::size_t>(size.height), 0.0);
      rsum2.assign(static_cast<std::size_t>(size.height), 0.0);
    }
    if (opt.combine != Combine::Max) {
      int rx = opt.roi_w > 0 ? opt.roi_x : 0, rw = opt.roi_w > 0 ? opt.roi_w : size.width;
      if (rx + rw > size.width) throw InputError("--roi reaches outside the frame");
      cv::reduce(f.colRange(rx, rx + rw), rowmean, 1, cv::REDUCE_AVG, CV_64F);
      for (int y = 0; y < size.height; ++y) {
        double v = rowmean.at<double>(y, 0);
        rsum[static_cast<std::size_t>(y)] += v;
        rsum2[static_cast<std::size_t>(y)] += v * v;
        if (opt.combine == Combine::Mean) frows.push_back(static_cast<float>(v));
      }
    }
    if (opt.combine == Combine::Max) {
      cv::Mat f32;
      f.convertTo(f32, CV_32F);
      cv::max(acc, f32, acc);
    } else {
      cv::accumulate(f, acc);
    }
    tsum += t;
    ++in_window;
  }
  out.frames_read = frames;
  if (frames == 0) throw InputError("no frame could be decoded from " + input);
  if (container_clock_ok && repaired_timestamps > 0)
    out.notes.push_back(std::to_string(repaired_timestamps) +
                        " frame(s) had no increasing container timestamp; their time continues the "
                        "clock by 1/fps");
  if (container_clock_ok && repaired_timestamps > frames / 20) {
    container_clock_ok = false;  // more than 5% repaired: the clock is not the container's
  }
  if (!container_clock_ok) {
    out.time_source = "nominal";
    out.notes.push_back("container timestamps missing or not increasing; used the container's "
                        "frame rate " + std::to_string(fps) + " fps");
  }
  if (reader.kind() == "video" && reader.announced_frames() > 0 &&
      frames < reader.announced_frames() - 1) {
    std::string msg = "video " + input + " ended after " + std::to_string(frames) + " of the " +
                      std::to_string(static_cast<long>(reader.announced_frames())) +
                      " frames its container announces (truncated or corrupt file?)";
    if (!opt.allow_truncated) throw InputError(msg + "; pass --allow-truncated to analyse the decoded frames");
    out.notes.push_back(msg);
  }
  // Frame interval from the clock actually used: the median spacing.
  double dt = 1.0 / fps;
  if (!frame_dt.empty()) {
    std::vector<double> d = frame_dt;
    std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
    dt = d[d.size() / 2];
  }
  if (!(fps > 0)) fps = 1.0 / dt;
  out.fps = nominal ? fps : 1.0 / dt;
  if (W < dt * (1.0 - 1e-6))
    throw InputError("--window-s " + std::to_string(W) + " is shorter than one frame (" +
                     std::to_string(dt) + " s)");
  // The window holding the last frame is complete only if the stream reaches
  // its end: last frame time + one frame interval >= window end.
  if (in_window > 0) {
    double end = opt.t0_s + static_cast<double>(current + 1) * W;
    if (last_t + dt >= end - 1e-6 * dt) {
      flush(current);
    } else {
      frows.clear();
      ++out.dropped_partial_windows;
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "dropped the partial last window (%d frames of the %.0f a full window holds)",
                    in_window, W / dt);
      out.notes.push_back(buf);
      in_window = 0;
    }
  }
  if (out.images.empty())
    throw InputError("no complete " + std::to_string(W) + " s window in " + input + " after --t0-s " +
                     std::to_string(opt.t0_s) + " (" + std::to_string(frames) + " frames)");
  return out;
}

}  // namespace selfcharge::imaging
