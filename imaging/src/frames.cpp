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
#include <cstring>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgproc.hpp>

#include "selfcharge/core/error.hpp"
#include "selfcharge/imaging/imaging.hpp"
#include "libav_reader.hpp"
#include "opencv_io.hpp"

namespace fs = std::filesystem;

namespace selfcharge::imaging {

Combine parse_combine(const std::string& s) {
  if (s == "mean") return Combine::Mean;
  if (s == "max") return Combine::Max;
  if (s == "sum") return Combine::Sum;
  throw InputError("{SuperpositionOptions.combine} must be mean, max or sum (got '" + s + "')");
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
  if (!std::isfinite(window_s) || window_s <= 0) return bad("{SuperpositionOptions.window_s} must be > 0");
  if (!std::isfinite(t0_s) || t0_s < 0) return bad("{SuperpositionOptions.t0_s} must be >= 0");
  if (!std::isfinite(fps) || fps < 0)
    return bad("{SuperpositionOptions.fps} must be > 0 (or 0: the container's clock)");
  if (rotate_deg != 0 && rotate_deg != 90 && rotate_deg != 180 && rotate_deg != 270)
    return bad("{SuperpositionOptions.rotate_deg} must be 0, 90, 180 or 270 (got " +
               std::to_string(rotate_deg) + ")");
  if (roi_x < 0 || roi_w < 0) return bad("{SuperpositionOptions.roi_x} and roi_w must be >= 0");
  if (decode_threads < 0 || decode_threads > 256)
    return bad("{SuperpositionOptions.decode_threads} must be 0 (one per core) .. 256 (got " +
               std::to_string(decode_threads) + ")");
  return true;
}

VideoReader parse_video_reader(const std::string& s) {
  if (s == "auto") return VideoReader::Auto;
  if (s == "libav") return VideoReader::Libav;
  if (s == "opencv") return VideoReader::OpenCV;
  throw InputError("{SuperpositionOptions.video_reader} must be auto, libav or opencv (got '" + s + "')");
}

const char* to_string(VideoReader r) {
  switch (r) {
    case VideoReader::Auto: return "auto";
    case VideoReader::Libav: return "libav";
    case VideoReader::OpenCV: return "opencv";
  }
  return "?";
}

LumaMapping parse_luma_mapping(const std::string& s) {
  if (s == "expand") return LumaMapping::ExpandLimited;
  if (s == "coded") return LumaMapping::Coded;
  throw InputError("{SuperpositionOptions.luma} must be expand or coded (got '" + s + "')");
}

const char* to_string(LumaMapping m) {
  switch (m) {
    case LumaMapping::ExpandLimited: return "expand";
    case LumaMapping::Coded: return "coded";
  }
  return "?";
}

Flip parse_flip(const std::string& s) {
  if (s == "none" || s.empty()) return Flip::None;
  if (s == "h" || s == "horizontal") return Flip::Horizontal;
  if (s == "v" || s == "vertical") return Flip::Vertical;
  throw InputError("{SuperpositionOptions.flip} must be none, horizontal or vertical (got '" + s + "')");
}

const char* to_string(Flip f) {
  switch (f) {
    case Flip::None: return "none";
    case Flip::Horizontal: return "horizontal";
    case Flip::Vertical: return "vertical";
  }
  return "?";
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
  FrameReader(const std::string& input, const SuperpositionOptions& opt)
      : rotate_deg_(opt.rotate_deg), flip_(opt.flip) {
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
      cvio_ = &detail::opencv_io();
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
      cvio_ = &detail::opencv_io();
      return;
    }
    kind_ = "video";
    if (opt.video_reader != VideoReader::OpenCV) {
      auto r = std::make_unique<detail::LibavReader>(
          input, detail::LibavReaderOptions{opt.decode_threads, opt.luma});
      if (r->supported()) {
        libav_ = std::move(r);
        reader_ = "libav";
        decoder_ = libav_->codec() + " " + libav_->pixel_format() + ", " + libav_->threading();
        announced_frames_ = libav_->announced_frames();
        container_fps_ = libav_->container_fps();
        return;
      }
      if (opt.video_reader == VideoReader::Libav)
        throw InputError("video " + input + " has pixel format " + r->pixel_format() +
                         ", which has no 8-bit luma plane for the libav reader; set "
                         "{SuperpositionOptions.video_reader} to opencv or auto");
    }
    reader_ = "opencv";
    decoder_ = "cv::VideoCapture (FFmpeg backend, BGR24 then gray)";
    cap_ = detail::opencv_io().open_capture(input);
    if (!cap_)
      throw InputError("cannot decode " + input +
                       ": not a video file FFmpeg can read (corrupt, or wrong extension?)");
    announced_frames_ = cap_->frame_count();
    container_fps_ = cap_->fps();
  }

  const std::string& kind() const { return kind_; }
  const std::string& reader() const { return reader_; }
  const std::string& decoder() const { return decoder_; }
  int decode_errors() const { return libav_ ? libav_->decode_errors() : 0; }
  double container_fps() const { return container_fps_; }
  double announced_frames() const { return announced_frames_; }

  // Next frame as a single-channel image of depth CV_8U or CV_16U; empty at the end.
  // `pos_ms` receives the container timestamp (videos) or NaN.
  cv::Mat next(double* pos_ms) {
    *pos_ms = std::nan("");
    cv::Mat raw;
    if (libav_) {
      if (!libav_->next(&raw, pos_ms)) return {};
    } else if (kind_ == "video") {
      if (!cap_->read(raw) || raw.empty()) return {};
      *pos_ms = cap_->pos_msec();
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
      // IMREAD_UNCHANGED keeps 16-bit depth (docs/design.md §3).
      raw = cvio_->imread(path, detail::kImreadUnchanged);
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
    return orient(gray);
  }

 private:
  std::string kind_, pattern_, reader_, decoder_;
  std::unique_ptr<detail::LibavReader> libav_;
  int pattern_start_ = 0;
  std::vector<fs::path> files_;
  std::size_t index_ = 0;
  const detail::OpenCvIo* cvio_ = nullptr;  // image sequences: imread
  std::unique_ptr<detail::CvCapture> cap_;
  double announced_frames_ = 0, container_fps_ = 0;
  int rotate_deg_ = 0;
  Flip flip_ = Flip::None;

  // SuperpositionOptions::rotate_deg (clockwise) then flip. Runs on the
  // prefetch thread, so it overlaps the window arithmetic.
  cv::Mat orient(const cv::Mat& m) const {
    cv::Mat r;
    switch (rotate_deg_) {
      case 90: cv::rotate(m, r, cv::ROTATE_90_CLOCKWISE); break;
      case 180: cv::rotate(m, r, cv::ROTATE_180); break;
      case 270: cv::rotate(m, r, cv::ROTATE_90_COUNTERCLOCKWISE); break;
      default: r = m;
    }
    if (flip_ == Flip::None) return r;
    cv::Mat f;
    cv::flip(r, f, flip_ == Flip::Horizontal ? 1 : 0);  // OpenCV: 1 mirrors columns, 0 rows
    return f;
  }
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

// Stage 1 of superpose(): the time of each frame. Nominal (i / fps over the
// frames kept) or the container's presentation time, repairing the zeros
// FFmpeg reports for the frames flushed from an H.264 decoder at the end of a
// stream. The container's timestamps are also kept when the nominal clock is
// used: the stream accounting (gaps, truncation) always rests on them.
class FrameClock {
 public:
  FrameClock(bool nominal, double fps, const std::string& input)
      : nominal_(nominal), fps_(fps), input_(input) {}

  // Container time of the frame just decoded (NaN if none), after repair.
  double container_time(double pos_ms) {
    double t = pos_ms / 1000.0;
    const bool bad = !std::isfinite(t) || (have_last_ && t <= last_container_);
    if (bad && have_last_ && container_ok_ && fps_ > 0) {
      t = last_container_ + 1.0 / fps_;
      ++repaired_;
    } else if (bad) {
      container_ok_ = false;
    }
    if (container_ok_) {
      if (!have_first_) first_container_ = t;
      have_first_ = true;
      if (have_last_) container_dt_.push_back(t - last_container_);
      last_container_ = t;
    }
    have_last_ = true;
    return container_ok_ ? t : std::nan("");
  }

  // Time used for the windows of the `index`-th kept frame.
  double window_time(double container_t, int index) const {
    if (nominal_ || !container_ok_) {
      if (!(fps_ > 0))
        throw InputError("video " + input_ +
                         " has no usable timestamps or frame rate: set {SuperpositionOptions.fps}");
      return index / fps_;
    }
    return container_t;
  }

  // More than 5% repaired: the clock is not the container's.
  void finish(int frames) {
    if (container_ok_ && repaired_ > frames / 20) container_ok_ = false;
  }

  bool nominal_ = false;
  double fps_ = 0;
  std::string input_;
  bool container_ok_ = true, have_last_ = false, have_first_ = false;
  int repaired_ = 0;
  double first_container_ = 0, last_container_ = 0;
  std::vector<double> container_dt_;
};

// dst[x] += src[x] over a row, and the integer sum of src over [rx, rx + rw)
// (exact: the row mean is what cv::reduce gave). Once per row of every frame,
// so compiled for AVX-512 and AVX2 as well, picked at load time by the CPU:
// 33 ms instead of ~90 ms per 1100 640x480 frames (the baseline x86-64 build
// has SSE2 only). The same numbers on every path: vector lanes are
// elements, so each element gets the same float adds in the same order.
template <class T>
std::uint64_t add_row_sum_impl(const T* src, float* dst, int cols, int rx, int rw) {
  for (int x = 0; x < cols; ++x) dst[x] += static_cast<float>(src[x]);
  std::uint64_t sum = 0;
  for (int x = rx; x < rx + rw; ++x) sum += src[x];
  return sum;
}
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SELFCHARGE_ROW_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define SELFCHARGE_ROW_CLONES
#endif
SELFCHARGE_ROW_CLONES std::uint64_t add_row_sum(const std::uint8_t* src, float* dst, int cols, int rx, int rw) {
  return add_row_sum_impl(src, dst, cols, rx, rw);
}
SELFCHARGE_ROW_CLONES std::uint64_t add_row_sum(const std::uint16_t* src, float* dst, int cols, int rx, int rw) {
  return add_row_sum_impl(src, dst, cols, rx, rw);
}

// Stage 2: one window's running sums (the combined image, the per-frame row
// means over the ROI columns and their squares) and its flush into the set.
class WindowAccumulator {
 public:
  WindowAccumulator(const SuperpositionOptions& o, SuperpositionSet& out) : o_(o), out_(out) {}

  void start(long k, cv::Size size) {
    current_ = k;
    // One buffer for every window: a fresh 1.2 MB allocation per window is
    // mmap'ed memory whose first touch page-faults (~5 % of superpose's CPU
    // with three of them per window, perf).
    acc_.create(size, CV_32F);
    acc_.setTo(0);
    rsum_.assign(static_cast<std::size_t>(size.height), 0.0);
    rsum2_.assign(static_cast<std::size_t>(size.height), 0.0);
    frows_.clear();
    n_ = 0;
    tsum_ = 0;
  }

  void add(const cv::Mat& f, double t) {
    if (o_.combine != Combine::Max) {
      const int rx = o_.roi_w > 0 ? o_.roi_x : 0, rw = o_.roi_w > 0 ? o_.roi_w : f.cols;
      if (rx + rw > f.cols)
        throw InputError("{SuperpositionOptions.roi_x}/roi_w reach outside the " +
                         std::to_string(f.cols) + " px wide frame");
      // One pass per row: the window sum and the row mean over the ROI
      // columns together (cv::accumulate + cv::reduce read each frame twice).
      for (int y = 0; y < f.rows; ++y) {
        const double v = f.depth() == CV_8U ? add_row<std::uint8_t>(f, y, rx, rw)
                                            : add_row<std::uint16_t>(f, y, rx, rw);
        rsum_[static_cast<std::size_t>(y)] += v;
        rsum2_[static_cast<std::size_t>(y)] += v * v;
        if (o_.combine == Combine::Mean) frows_.push_back(static_cast<float>(v));
      }
    } else {
      cv::Mat f32;
      f.convertTo(f32, CV_32F);
      cv::max(acc_, f32, acc_);
    }
    tsum_ += t;
    ++n_;
  }

  // Adds row y of f to the window sum; returns its mean over [rx, rx + rw).
  template <class T>
  double add_row(const cv::Mat& f, int y, int rx, int rw) {
    const std::uint64_t sum = add_row_sum(f.ptr<T>(y), acc_.ptr<float>(y), f.cols, rx, rw);
    return static_cast<double>(sum) / rw;
  }

  long current() const { return current_; }
  int count() const { return n_; }
  void discard() { n_ = 0; frows_.clear(); }

  void flush() {
    if (n_ == 0) return;
    // The window's image straight into the set's storage (no cv::Mat in between).
    Image img;
    img.width = acc_.cols;
    img.height = acc_.rows;
    img.pixels.resize(acc_.total());
    cv::Mat dst(acc_.rows, acc_.cols, CV_32F, img.pixels.data());
    acc_.convertTo(dst, CV_32F, o_.combine == Combine::Mean ? 1.0 / n_ : 1.0);
    out_.images.push_back(std::move(img));
    out_.t_start_s.push_back(o_.t0_s + static_cast<double>(current_) * o_.window_s);
    out_.t_mid_s.push_back(tsum_ / n_);
    out_.frame_count.push_back(n_);
    out_.frames_used += n_;
    if (o_.combine != Combine::Max) {
      std::vector<double> se(rsum_.size());
      const double n = n_;
      for (std::size_t y = 0; y < se.size(); ++y) {
        const double mean = rsum_[y] / n;
        const double var = n > 1 ? std::max(0.0, (rsum2_[y] - n * mean * mean) / (n - 1)) : 0.0;
        se[y] = std::sqrt(var / n) * (o_.combine == Combine::Sum ? n : 1.0);
      }
      out_.row_stderr.push_back(std::move(se));
    }
    if (o_.combine == Combine::Mean) out_.frame_rows.push_back(std::move(frows_));
    frows_.clear();
    n_ = 0;
    tsum_ = 0;
  }

 private:
  const SuperpositionOptions& o_;
  SuperpositionSet& out_;
  cv::Mat acc_;
  std::vector<double> rsum_, rsum2_;
  std::vector<float> frows_;
  long current_ = -1;
  int n_ = 0;
  double tsum_ = 0;
};

// Stage 3: which bits of a 16-bit file carry data (SuperpositionSet::
// effective_bit_depth). The maximum bounds low-aligned data; the OR of all
// samples shows low bits that are never set (high-aligned data).
struct BitUsage {
  unsigned max = 0, any = 0;
  void add(const cv::Mat& f) {
    if (f.depth() != CV_16U) return;
    for (int y = 0; y < f.rows; ++y) {
      const std::uint16_t* p = f.ptr<std::uint16_t>(y);
      unsigned m = max, a = any;
      for (int x = 0; x < f.cols; ++x) {
        m = std::max<unsigned>(m, p[x]);
        a |= p[x];
      }
      max = m;
      any = a;
    }
  }
  void report(SuperpositionSet& out) const {
    if (out.bit_depth != 16) {
      out.effective_bit_depth = out.bit_depth;
      return;
    }
    int top = 0, low_zero = 0;
    while (top < 16 && (max >> top) != 0) ++top;
    while (low_zero < 16 && any != 0 && ((any >> low_zero) & 1u) == 0) ++low_zero;
    // Camera depths come in even sizes (10, 12, 14 bits): round up to one.
    auto camera_bits = [](int b) { return std::min(16, std::max(8, b + (b & 1))); };
    if (low_zero >= 2 && top == 16) {
      out.effective_bit_depth = camera_bits(16 - low_zero);
      out.bit_alignment = "high";
      out.gray_max = 65535.0;
    } else if (top <= 14 && top > 0) {
      out.effective_bit_depth = camera_bits(top);
      out.bit_alignment = "low";
      out.gray_max = std::ldexp(1.0, out.effective_bit_depth) - 1.0;
    } else {
      out.effective_bit_depth = 16;
    }
    if (out.effective_bit_depth < 16)
      out.notes.push_back("16-bit frames carry " + std::to_string(out.effective_bit_depth) +
                          "-bit data (" + (out.bit_alignment == "low" ? "in the low bits, max " +
                          std::to_string(max) : std::string("in the high bits")) +
                          "); gray levels stay in the file's units");
  }
};

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  if (a.empty() || b.empty() || a.size() != b.size() || a.type() != b.type()) return false;
  const std::size_t row = static_cast<std::size_t>(a.cols) * a.elemSize();
  for (int y = 0; y < a.rows; ++y)
    if (std::memcmp(a.ptr(y), b.ptr(y), row) != 0) return false;
  return true;
}

// Stage 4: the stream's frame accounting from the container's timestamps —
// gaps, the frame interval, truncation — and the notes that explain them.
// Returns the frame interval of the clock used for the windows.
double account_stream(const FrameReader& reader, const FrameClock& clock, const std::string& input,
                      const SuperpositionOptions& opt, int decoded, SuperpositionSet& out) {
  double fps = clock.fps_;
  const bool video = reader.kind() == "video";
  const bool stamps = video && clock.container_ok_ && !clock.container_dt_.empty();
  // The interval of the container's slots: its nominal rate when the decoded
  // frames are never closer than that (drop-frame AVIs code only some slots,
  // so their median spacing is a multiple of it), else the median spacing.
  double dt_med = fps > 0 ? 1.0 / fps : 0.0;
  if (stamps) {
    std::vector<double> d = clock.container_dt_;
    std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
    dt_med = d[d.size() / 2];
  }
  double slot = dt_med;
  if (stamps && reader.container_fps() > 0) {
    const double c = 1.0 / reader.container_fps();
    if (dt_med >= 0.9 * c) slot = c;
  }
  if (stamps && slot > 0) {
    for (double d : clock.container_dt_)
      if (d > 1.5 * slot) {
        ++out.timestamp_gaps;
        out.frames_missing += static_cast<int>(std::lround(d / slot)) - 1;
      }
  }
  if (out.frames_missing > 0)
    out.notes.push_back(std::to_string(out.frames_missing) + " frame slot(s) of " +
                        std::to_string(slot) + " s have no coded frame (" +
                        std::to_string(out.timestamp_gaps) +
                        " gap(s) in the timestamps: dropped frames, null chunks of a drop-frame AVI)");
  if (out.frames_repeated > 0)
    out.notes.push_back(std::to_string(out.frames_repeated) +
                        " decoded frame(s) repeat the previous one exactly" +
                        (opt.keep_repeated_frames ? std::string(" (kept)") :
                         std::string(" and are left out of the windows")));
  if (clock.container_ok_ && clock.repaired_ > 0)
    out.notes.push_back(std::to_string(clock.repaired_) +
                        " frame(s) had no increasing container timestamp; their time continues the "
                        "clock by 1/fps");

  out.frames_announced = video ? static_cast<int>(std::lround(reader.announced_frames())) : 0;
  if (video && reader.announced_frames() > 0 && reader.container_fps() > 0)
    out.duration_s = reader.announced_frames() / reader.container_fps();
  std::string truncation;
  if (stamps && out.duration_s > 0) {
    // Judged from the stream: does the last timestamp reach the duration?
    out.stream_end_s = clock.last_container_ + slot;
    const double covered = out.stream_end_s - std::min(clock.first_container_, 0.0);
    if (covered < out.duration_s - 1.5 * slot) {
      char buf[300];
      std::snprintf(buf, sizeof buf,
                    "video %s stops at %.3f s of the %.3f s its container announces (%d frames "
                    "decoded; truncated or corrupt file?)",
                    input.c_str(), out.stream_end_s, out.duration_s, decoded);
      truncation = buf;
    }
  } else if (video && reader.announced_frames() > 0 &&
             decoded + out.frames_missing < reader.announced_frames() - 1) {
    // No usable timestamps: only the count is left to judge by.
    truncation = "video " + input + " ended after " + std::to_string(decoded) + " of the " +
                 std::to_string(out.frames_announced) +
                 " frames its container announces (truncated or corrupt file?)";
  }
  if (!truncation.empty()) {
    if (!opt.allow_truncated)
      throw InputError(truncation + "; set {SuperpositionOptions.allow_truncated} to analyse the decoded frames");
    out.truncated = true;
    out.notes.push_back(truncation);
  }
  if (!clock.container_ok_ && video && !clock.nominal_) {
    out.time_source = "nominal";
    out.notes.push_back("container timestamps missing or not increasing; used the container's "
                        "frame rate " + std::to_string(fps) + " fps");
  }
  const bool window_clock_is_container = video && !clock.nominal_ && clock.container_ok_;
  double dt = window_clock_is_container && slot > 0 ? slot : (fps > 0 ? 1.0 / fps : dt_med);
  if (!(dt > 0)) dt = dt_med;
  out.fps = clock.nominal_ ? fps : 1.0 / dt;
  if (out.stream_end_s == 0) out.stream_end_s = clock.last_container_ + dt;
  return dt;
}

// Stage 5: the window holding the last frame is complete only if the stream
// reaches its end: `reach` (last frame + one interval, or the container's
// duration when the stream reaches it) >= window end. Else it is dropped.
void close_last_window(WindowAccumulator& win, const SuperpositionOptions& opt, double dt,
                       double reach, SuperpositionSet& out) {
  if (win.count() == 0) return;
  const double end = opt.t0_s + static_cast<double>(win.current() + 1) * opt.window_s;
  if (reach >= end - 1e-6 * dt) {
    win.flush();
    return;
  }
  ++out.dropped_partial_windows;
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "dropped the partial last window (%d frames of the %.0f a full window holds)",
                win.count(), opt.window_s / dt);
  out.notes.push_back(buf);
  win.discard();
}

}  // namespace

SuperpositionSet superpose(const std::string& input, const SuperpositionOptions& opt,
                           const std::function<void(int)>& on_frame) {
  std::string err;
  if (!opt.IsValid(&err)) throw InputError(err);
  FrameReader reader(input, opt);
  SuperpositionSet out;
  out.input_kind = reader.kind();
  out.video_reader = reader.reader();
  out.decoder = reader.decoder();

  // Clock: SuperpositionOptions::fps (nominal) if given; else container timestamps for videos.
  const bool nominal = opt.fps > 0;
  double fps = opt.fps;
  if (!nominal) {
    if (reader.kind() != "video")
      throw InputError("{SuperpositionOptions.fps} must be > 0 for an image sequence: frames carry "
                       "no timestamps (the paper's camera ran at 110)");
    fps = reader.container_fps();
  }
  out.time_source = nominal ? "nominal" : "container";
  const double W = opt.window_s;
  if (fps > 0 && W * fps < 1.0 - 1e-9)
    throw InputError("{SuperpositionOptions.window_s} " + std::to_string(W) +
                     " is shorter than one frame (1/fps = " + std::to_string(1.0 / fps) + " s)");

  FrameClock clock(nominal, fps, input);
  WindowAccumulator win(opt, out);
  BitUsage bits;
  cv::Mat prev;
  int decoded = 0, type = -1;
  double last_t = -1;
  cv::Size size;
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
      throw InputError("frame " + std::to_string(decoded) + " of " + input +
                       " differs in size or bit depth from the first frame");
    }
    const double tc = reader.kind() == "video" ? clock.container_time(pos_ms) : std::nan("");
    ++decoded;
    if (on_frame) on_frame(decoded);
    // A repeat still occupies its slot: on the nominal clock, and as the
    // stream's last frame when the window end is judged.
    const double t = clock.window_time(tc, decoded - 1);
    last_t = t;
    const bool repeat = same_pixels(f, prev);
    prev = f;
    if (repeat) {
      ++out.frames_repeated;
      if (!opt.keep_repeated_frames) continue;
    }
    bits.add(f);
    if (t + 1e-9 < opt.t0_s) continue;
    const long k = static_cast<long>(std::floor((t - opt.t0_s) / W + 1e-9));
    if (k != win.current()) {
      win.flush();
      win.start(k, size);
    }
    win.add(f, t);
  }
  out.frames_read = decoded;
  out.decode_errors = reader.decode_errors();
  if (decoded == 0) throw InputError("no frame could be decoded from " + input);
  clock.finish(decoded);
  bits.report(out);
  const double dt = account_stream(reader, clock, input, opt, decoded, out);
  // A packet that does not decode is data lost from the measurement: a
  // corrupt file is bad input (exit 2), as a truncated one is (that check
  // comes first, above, so that both readers give the same answer to a cut
  // file); allow_truncated accepts the loss, as it accepts a short stream.
  if (out.decode_errors > 0 && !opt.allow_truncated)
    throw InputError(input + ": " + std::to_string(out.decode_errors) +
                     " packet(s) of the video do not decode (corrupt data); re-encode or cut the file, or set "
                     "{SuperpositionOptions.allow_truncated} to analyse the frames that decode");
  if (out.decode_errors > 0)
    out.notes.push_back(std::to_string(out.decode_errors) +
                        " packet(s) of the video did not decode (corrupt data) and were skipped");

  if (W < dt * (1.0 - 1e-6))
    throw InputError("{SuperpositionOptions.window_s} " + std::to_string(W) +
                     " is shorter than one frame (" + std::to_string(dt) + " s)");
  double reach = last_t + dt;
  if (!nominal && clock.container_ok_ && !out.truncated && out.duration_s > 0)
    reach = std::max(reach, out.duration_s);
  close_last_window(win, opt, dt, reach, out);
  if (out.images.empty())
    throw InputError("no complete " + std::to_string(W) + " s window in " + input +
                     " after {SuperpositionOptions.t0_s} " + std::to_string(opt.t0_s) + " (" +
                     std::to_string(decoded) + " frames)");
  return out;
}

}  // namespace selfcharge::imaging
