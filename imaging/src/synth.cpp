#include "selfcharge/imaging/synth.hpp"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "opencv_io.hpp"
#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"

namespace fs = std::filesystem;

namespace selfcharge::imaging {

bool SynthOptions::IsValid(std::string* error) const {
  auto bad = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  if (!std::isfinite(a_per_s) || a_per_s < 0) return bad("{SynthOptions.a_per_s} must be >= 0");
  if (!pos(h0_px) || !std::isfinite(h1_px) || h1_px < 0) return bad("{SynthOptions.h0_px} must be > 0 and {SynthOptions.h1_px} >= 0");
  if (!pos(duration_s)) return bad("{SynthOptions.duration_s} must be > 0");
  if (!pos(fps)) return bad("{SynthOptions.fps} must be > 0");
  if (width < 32 || height < 32 || width > 8192 || height > 8192)
    return bad("{SynthOptions.width} and height must be in 32..8192");
  if (!(plate_top_frac > 0.3 && plate_top_frac < 0.98)) return bad("{SynthOptions.plate_top_frac} must be in (0.3, 0.98)");
  if (!pos(grain_radius_px) || !std::isfinite(noise_gray) || noise_gray < 0)
    return bad("{SynthOptions.grain_radius_px} must be > 0 and {SynthOptions.noise_gray} >= 0");
  if (outliers_per_frame < 0 || !(hoppers_per_100px >= 0)) return bad("{SynthOptions.outliers_per_frame} and hoppers_per_100px must be >= 0");
  if (format != "auto" && format != "mjpg" && format != "h264" && format != "png" && format != "tiff16")
    return bad("{SynthOptions.format} must be auto, mjpg, h264, png or tiff16 (got '" + format + "')");
  if (!std::isfinite(prelaunch_s) || prelaunch_s < 0 || prelaunch_s >= duration_s)
    return bad("{SynthOptions.prelaunch_s} must be >= 0 and shorter than duration_s");
  if (!std::isfinite(arc_frames) || arc_frames < 0) return bad("{SynthOptions.arc_frames} must be >= 0");
  return true;
}

namespace {
std::string resolve_format(const std::string& path, const std::string& f) {
  if (f != "auto") return f;
  std::string e = fs::path(path).extension().string();
  if (e == ".avi") return "mjpg";
  if (e == ".mp4" || e == ".mkv") return "h264";
  if (e.empty()) return "png";
  throw InputError("cannot tell the format from '" + path + "': use .avi, .mp4, a directory name, or set {SynthOptions.format}");
}

// Anti-aliased disk of value v (max blend) on a float canvas: coverage by
// 4x4 supersampling, so sub-pixel heights show in the profiles.
void disk(cv::Mat& img, double cx, double cy, double r, float v) {
  int x0 = std::max(0, static_cast<int>(std::floor(cx - r))),
      x1 = std::min(img.cols - 1, static_cast<int>(std::ceil(cx + r)));
  int y0 = std::max(0, static_cast<int>(std::floor(cy - r))),
      y1 = std::min(img.rows - 1, static_cast<int>(std::ceil(cy + r)));
  for (int y = y0; y <= y1; ++y) {
    float* row = img.ptr<float>(y);
    for (int x = x0; x <= x1; ++x) {
      int hits = 0;
      for (int sy = 0; sy < 4; ++sy)
        for (int sx = 0; sx < 4; ++sx) {
          double dx = x + (sx + 0.5) / 4 - 0.5 - cx, dy = y + (sy + 0.5) / 4 - 0.5 - cy;
          hits += dx * dx + dy * dy <= r * r;
        }
      float c = v * static_cast<float>(hits) / 16.0f;
      if (c > row[x]) row[x] = c;
    }
  }
}
// Scale of the height distribution at time t (synth.hpp).
double synth_scale(const SynthOptions& o, double t) {
  if (t < o.prelaunch_s) return o.h0_px + o.h1_px * t / o.prelaunch_s;
  return o.h0_px + o.h1_px * std::exp(-o.a_per_s * (t - o.prelaunch_s));
}

// The hopping grains of each frame as (x, z) pairs, z above the resting
// layer: redrawn every frame (arc_frames = 0), or on ballistic arcs.
class Hoppers {
 public:
  Hoppers(const SynthOptions& o, std::mt19937_64& rng) : o_(o), rng_(rng) {
    s0_ = o.h0_px + o.h1_px;
    n_per_s_ = o.hoppers_per_100px * o.width / 100.0 / s0_;  // grains in the air per px of scale
    if (o.arc_frames > 0) g_ = 8.0 * s0_ * o.fps * o.fps / (o.arc_frames * o.arc_frames);
  }

  const std::vector<double>& positions(double t, double s) {
    xz_.clear();
    if (o_.arc_frames > 0) return ballistic(t, s);
    std::poisson_distribution<int> P(n_per_s_ * s);
    const int n = P(rng_);
    for (int k = 0; k < n; ++k) {
      const double z = s * E_(rng_);  // drawn before x: the stream of earlier versions
      xz_.push_back(U_(rng_) * o_.width);
      xz_.push_back(z);
    }
    return xz_;
  }

 private:
  struct Grain {
    double x, t_launch, apex, flight;
  };
  double flight_time(double apex) const { return 2.0 * std::sqrt(2.0 * apex / g_); }

  const std::vector<double>& ballistic(double t, double s) {
    if (!started_) {
      // Steady state at t = 0: Gamma(3/2, s) apexes, uniform phase (synth.hpp).
      std::poisson_distribution<int> P(n_per_s_ * s);
      std::gamma_distribution<double> G(1.5, s);
      for (int k = 0, n = P(rng_); k < n; ++k) {
        const double apex = G(rng_), T = flight_time(apex);
        grains_.push_back({U_(rng_) * o_.width, t - U_(rng_) * T, apex, T});
      }
      started_ = true;
    } else {
      // Launch rate R = N(s) / E[T] with E[T] = 2 sqrt(2 s / g) Γ(3/2) for
      // exponential apexes: by Little's law N(s) grains are then in the air.
      const double dt = 1.0 / o_.fps;
      const double mean_T = 2.0 * std::sqrt(2.0 * s / g_) * 0.886226925452758;
      std::poisson_distribution<int> P(n_per_s_ * s / mean_T * dt);
      for (int k = 0, n = P(rng_); k < n; ++k) {
        const double apex = s * E_(rng_);
        grains_.push_back({U_(rng_) * o_.width, t - U_(rng_) * dt, apex, flight_time(apex)});
      }
    }
    std::erase_if(grains_, [&](const Grain& q) { return t > q.t_launch + q.flight; });
    for (const Grain& q : grains_) {
      const double u = 2.0 * (t - q.t_launch) / q.flight - 1.0;  // -1 at launch, +1 at landing
      xz_.push_back(q.x);
      xz_.push_back(q.apex * (1.0 - u * u));
    }
    return xz_;
  }

  const SynthOptions& o_;
  std::mt19937_64& rng_;
  std::uniform_real_distribution<double> U_{0.0, 1.0};
  std::exponential_distribution<double> E_{1.0};
  double s0_ = 0, n_per_s_ = 0, g_ = 0;
  bool started_ = false;
  std::vector<Grain> grains_;
  std::vector<double> xz_;
};
}  // namespace

SynthTruth synthesize(const std::string& out_path, const SynthOptions& o,
                      const std::function<void(int)>& on_frame) {
  std::string err;
  if (!o.IsValid(&err)) throw InputError(err);
  SynthTruth truth;
  truth.format = resolve_format(out_path, o.format);
  truth.width = o.width;
  truth.height = o.height;
  truth.bit_depth = truth.format == "tiff16" ? 16 : 8;
  const int plate_top = static_cast<int>(std::lround(o.plate_top_frac * o.height));
  truth.plate_row = plate_top - 0.5;  // edge between row plate_top-1 (bed) and plate_top (plate)
  const double bed_surface = plate_top - o.bed_px;  // image y of the top of the resting layer
  const int frames = static_cast<int>(std::floor(o.duration_s * o.fps + 1e-9));
  const double bg = 0.05, plate = 0.20, grain = 1.0;

  fs::path final_path(out_path);
  if (final_path.has_parent_path() && !fs::exists(final_path.parent_path()))
    throw InputError("directory of " + out_path + " does not exist");
  if (fs::exists(final_path))
    throw InputError(out_path + " already exists; remove it or choose another name");
  const fs::path parent = final_path.has_parent_path() ? final_path.parent_path() : fs::path(".");
  if (access(parent.c_str(), W_OK | X_OK) != 0)
    throw InputError("cannot write " + out_path + ": its directory " + parent.string() +
                     " is not writable; choose another output");
  const detail::OpenCvIo& cvio = detail::opencv_io();
  AtomicFile tmp(final_path);
  std::unique_ptr<detail::CvWriter> writer;
  // FFmpeg picks the container from the extension, so the video's temporary
  // keeps it; this guard removes it when anything below throws.
  const std::string video_tmp = tmp.tmp_path().string() + final_path.extension().string();
  struct RemoveOnExit {
    std::string path;
    ~RemoveOnExit() {
      std::error_code ec;
      fs::remove(path, ec);
    }
  } guard{video_tmp};
  bool video = truth.format == "mjpg" || truth.format == "h264";
  if (video) {
    int fourcc = truth.format == "mjpg" ? detail::fourcc('M', 'J', 'P', 'G')
                                        : detail::fourcc('a', 'v', 'c', '1');
    writer = cvio.open_writer(video_tmp, fourcc, o.fps, cv::Size(o.width, o.height), false);
    if (!writer)
      throw RuntimeError("cannot open a " + truth.format + " video writer for " + out_path +
                         " (codec missing from OpenCV's FFmpeg?)");
    if (truth.format == "mjpg") writer->set_quality(o.mjpg_quality);
  } else {
    fs::create_directories(tmp.tmp_path());
  }

  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  cv::RNG cvrng(o.seed * 2654435761ULL + 1);
  // Fixed texture of the resting layer and plate (same every frame).
  cv::Mat base(o.height, o.width, CV_32F, cv::Scalar(bg));
  base.rowRange(plate_top, o.height).setTo(plate);
  for (int k = 0; k < o.width * o.bed_px / 3; ++k)
    disk(base, U(rng) * o.width, bed_surface + U(rng) * o.bed_px, o.grain_radius_px, 0.9f);
  base.rowRange(plate_top, o.height).setTo(plate);  // grains do not hang over the plate edge

  cv::Mat img, noise(o.height, o.width, CV_32F), out8, out16;
  Hoppers hoppers(o, rng);
  for (int i = 0; i < frames; ++i) {
    const double t = i / o.fps;
    const double s = synth_scale(o, t);
    base.copyTo(img);
    const auto& grains = hoppers.positions(t, s);
    for (std::size_t k = 0; k + 1 < grains.size(); k += 2)
      disk(img, grains[k], bed_surface - grains[k + 1], o.grain_radius_px, static_cast<float>(grain));
    for (int k = 0; k < o.outliers_per_frame; ++k) {
      double z = 3 * s + U(rng) * std::max(1.0, bed_surface - 3 * s);
      disk(img, U(rng) * o.width, bed_surface - z, o.grain_radius_px, static_cast<float>(grain));
    }
    img.rowRange(plate_top, o.height).setTo(plate);
    if (o.noise_gray > 0) {
      cvrng.fill(noise, cv::RNG::NORMAL, 0.0, o.noise_gray / 255.0);
      img += noise;
    }
    if (truth.bit_depth == 16) {
      img.convertTo(out16, CV_16U, 65535.0);
      if (!cvio.imwrite((tmp.tmp_path() / cv::format("frame_%05d.tif", i)).string(), out16))
        throw RuntimeError("cannot write frame " + std::to_string(i) + " under " + out_path);
    } else {
      img.convertTo(out8, CV_8U, 255.0);
      if (video)
        writer->write(out8);
      else if (!cvio.imwrite((tmp.tmp_path() / cv::format("frame_%05d.png", i)).string(), out8))
        throw RuntimeError("cannot write frame " + std::to_string(i) + " under " + out_path);
    }
    if (on_frame) on_frame(i + 1);
  }
  truth.frames = frames;
  if (video) {
    writer->release();
    std::error_code ec;
    fs::rename(video_tmp, tmp.tmp_path(), ec);
    if (ec) throw RuntimeError("cannot finish " + out_path + ": " + ec.message());
    if (!fs::exists(tmp.tmp_path()) || fs::file_size(tmp.tmp_path()) == 0)
      throw RuntimeError("video writer produced no data for " + out_path);
  }
  tmp.commit();
  return truth;
}

}  // namespace selfcharge::imaging
