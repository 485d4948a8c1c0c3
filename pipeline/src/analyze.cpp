// The analyze job (analyze.hpp): the stages of the paper's Fig. 7 in order,
// then the outputs.
#include "selfcharge/pipeline/analyze.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <exception>
#include <functional>
#include <future>

#include "analyze_plots.hpp"
#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"
#include "selfcharge/core/interrupt.hpp"
#include "selfcharge/core/progress.hpp"
#include "selfcharge/imaging/tiff_stack.hpp"
#include "selfcharge/io/h5.hpp"
#include "selfcharge/io/plot.hpp"
#include "selfcharge/io/table.hpp"
#include "selfcharge/pipeline/fit_json.hpp"

namespace selfcharge::pipeline {

namespace {
bool fail(std::string* error, const std::string& m) {
  if (error) *error = m;
  return false;
}
}  // namespace

bool AnalyzeOptions::IsValid(std::string* error) const {
  if (input.empty()) return fail(error, "{input} is empty: give a video, a frame directory or a pattern");
  if (output.out_dir.empty()) return fail(error, "{out_dir} is empty");
  std::string e;
  if (!superposition.IsValid(&e)) return fail(error, e);
  if (!(std::isfinite(px_per_mm) && px_per_mm >= 0))
    return fail(error, "{px_per_mm} must be > 0 (got " + format_number(px_per_mm) + ")");
  if (!std::isnan(plate_row) && !(std::isfinite(plate_row) && plate_row > 0))
    return fail(error, "{plate_row} must be > 0 (got " + format_number(plate_row) + ")");
  if (level && !std::isfinite(*level))
    return fail(error, "{level} must be 'auto' or a finite gray value");
  if (!(std::isfinite(level_options.noise_k) && level_options.noise_k > 0))
    return fail(error, "{noise_k} must be > 0 (got " + format_number(level_options.noise_k) + ")");
  if (roi.x < 0 || roi.y < 0 || roi.w < 0 || roi.h < 0)
    return fail(error, "{roi} needs x,y >= 0 and w,h >= 0");
  if (!fit.IsValid(&e)) return fail(error, e);
  return true;
}

namespace {

struct Stages {
  imaging::SuperpositionSet set;
  imaging::Roi roi;
  double plate_row = 0;
  std::string plate_mode;
  imaging::RowProfiles profiles;
  imaging::LevelChoice level;
  std::vector<imaging::CrossingHeight> crossings;
  double to_unit = 1.0;
  std::string unit;
  std::vector<double> t, h, herr;
  imaging::DecayStart decay_start;
  std::size_t fit_from = 0;
  fit::ExpDecayResult fit;
  bool have_sensitivity = false;
  imaging::LevelSensitivity sensitivity;
};

// The fit of h0 + h1 exp(-a t) on heights [from, end).
fit::ExpDecayResult fit_from(const AnalyzeOptions& o, const Stages& s, std::size_t from) {
  auto tail = [&](const std::vector<double>& v) {
    return std::span<const double>(v).subspan(from);
  };
  return fit::fit_exp_decay(tail(s.t), tail(s.h), tail(s.herr), o.fit);
}

// The start of the decay (t0 auto): the fit starts at its fit_from window.
void decay_start_stage(const AnalyzeOptions& o, Stages& s) {
  if (!o.t0_auto) return;
  s.decay_start = imaging::find_decay_start(s.set.t_start_s, s.h, s.herr);
  if (!s.decay_start.found)
    throw InputError("{t0_s} auto: no start of the decay found in the heights; give {t0_s} as a time");
  s.fit_from = s.decay_start.fit_from;
  if (s.h.size() - s.fit_from < 4)
    throw InputError("{t0_s} auto: the decay starts at window " + std::to_string(s.fit_from) +
                     ", leaving fewer than 4 heights to fit; give {t0_s} as a time");
}

// a as a function of the gray level, over the range the automatic rule
// considered (the level is chosen from the same data that is fitted).
void sensitivity_stage(const AnalyzeOptions& o, Stages& s) {
  if (!o.level_sensitivity) return;
  imaging::RowProfiles p = s.profiles;
  auto drop = [&](auto& v) {
    if (v.size() > s.fit_from) v.erase(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(s.fit_from));
  };
  drop(p.profile);
  drop(p.stderr_);
  drop(p.frames);
  const std::vector<double> t(s.t.begin() + static_cast<std::ptrdiff_t>(s.fit_from), s.t.end());
  const fit::ExpDecayOptions fo = o.fit;
  s.sensitivity = imaging::level_sensitivity(
      p, t, s.level,
      [&fo](std::span<const double> tt, std::span<const double> h, std::span<const double> e) {
        throw_if_interrupted("while fitting a at each gray level; nothing was written");
        // Heights in px here: a does not depend on the height unit.
        const auto r = fit::fit_exp_decay(tt, h, e, fo);
        imaging::RateEstimate est;
        est.ok = r.converged;
        est.a_per_s = r.a_per_s;
        est.a_stderr = r.a_stderr;
        est.a_ci95 = r.a_ci95;
        return est;
      },
      o.level_sensitivity_options);
  s.have_sensitivity = true;
}

// 1. Superpositions (paper Fig. 7a).
void superpose_stage(const AnalyzeOptions& o, const JobContext& ctx, Stages& s) {
  imaging::SuperpositionOptions sp = o.superposition;
  sp.roi_x = o.roi.x;
  sp.roi_w = o.roi.w;
  Progress prog("analyze", 0, "frames", ctx.quiet);
  s.set = imaging::superpose(o.input, sp, [&](int n) {
    prog.update(static_cast<std::uint64_t>(n));
    // SIGINT/SIGTERM (core/interrupt.hpp): stop between frames; the decoder
    // thread is joined on the way out and OutputDir removes what it created.
    if (interrupt_signal() != 0)
      throw_if_interrupted("while reading frame " + std::to_string(n) + " of " + o.input +
                           "; nothing was written");
  });
  prog.finish();
  const auto& first = s.set.images.front();
  s.roi = imaging::resolve_roi(o.roi, first.width, first.height);
}

// 2. Plate row: given, or the strongest horizontal edge of the mean image.
void plate_stage(const AnalyzeOptions& o, Stages& s) {
  const auto& first = s.set.images.front();
  if (std::isnan(o.plate_row)) {
    s.plate_row = imaging::detect_plate_row(imaging::mean_image(s.set), s.roi);
    s.plate_mode = "detected";
  } else {
    if (o.plate_row >= first.height)
      throw InputError("{plate_row} " + format_number(o.plate_row) +
                       " is below the frame (height " + std::to_string(first.height) + ")");
    s.plate_row = o.plate_row;
    s.plate_mode = "manual";
  }
}

// 3–4. Row profiles (Fig. 7b), the gray level, the heights (Fig. 7c).
void height_stage(const AnalyzeOptions& o, Stages& s) {
  s.profiles = imaging::row_profiles(s.set, s.roi, s.plate_row);
  s.level = o.level ? imaging::manual_level(s.profiles, *o.level)
                    : imaging::choose_level(s.profiles, o.level_options);
  s.crossings = imaging::crossing_heights(s.profiles, s.level.value);
  std::string missing;
  for (std::size_t k = 0; k < s.crossings.size(); ++k)
    if (!s.crossings[k].found) missing += (missing.empty() ? "" : ",") + std::to_string(k);
  if (!missing.empty())
    throw InputError("gray level " + format_number(s.level.value) +
                     " is not crossed above the bed in superposition(s) " + missing +
                     "; choose another {level} (profiles span " +
                     format_number(s.level.background) + ".." +
                     format_number(s.level.upper_limit) + ")");
  const bool mm = o.px_per_mm > 0;
  s.to_unit = mm ? 1.0 / o.px_per_mm : 1.0;
  s.unit = mm ? "mm" : "px";
  s.t = s.set.t_mid_s;
  for (const auto& c : s.crossings) {
    s.h.push_back(c.height_px * s.to_unit);
    s.herr.push_back(c.stderr_px * s.to_unit);
  }
  if (s.h.size() < 4)
    throw InputError("only " + std::to_string(s.h.size()) + " complete " +
                     format_number(o.superposition.window_s) +
                     " s superposition(s); the fit of h0 + h1*exp(-a t) needs at least 4: use a "
                     "longer video or a shorter {window_s}");
}

io::Json config_json(const AnalyzeOptions& o, const Stages& s) {
  io::Json cfg;
  cfg["input"] = o.input;
  cfg["fps"] = o.superposition.fps;
  cfg["window_s"] = o.superposition.window_s;
  cfg["t0_s"] = o.superposition.t0_s;
  cfg["combine"] = imaging::to_string(o.superposition.combine);
  cfg["roi"] = {s.roi.x, s.roi.y, s.roi.w, s.roi.h};
  cfg["plate_row"] = std::isnan(o.plate_row) ? io::Json("detect") : io::Json(o.plate_row);
  cfg["px_per_mm"] = o.px_per_mm;
  cfg["level"] = o.level ? io::Json(*o.level) : io::Json("auto");
  cfg["noise_k"] = o.level_options.noise_k;
  cfg["allow_truncated"] = o.superposition.allow_truncated;
  cfg["video_reader"] = imaging::to_string(o.superposition.video_reader);
  cfg["decode_threads"] = o.superposition.decode_threads;
  cfg["luma"] = imaging::to_string(o.superposition.luma);
  cfg["compress_cube"] = o.compress_cube;
  cfg["loss"] = fit::to_string(o.fit.loss.kind);
  cfg["loss_scale"] = o.fit.loss.scale;
  cfg["bootstrap"] = o.fit.bootstrap.enabled;
  cfg["bootstrap_replicates"] = o.fit.bootstrap.replicates;
  cfg["block_length"] = o.fit.bootstrap.block_length;
  cfg["seed"] = o.fit.bootstrap.seed;
  return cfg;
}

io::Json summary_json(const AnalyzeOptions& o, const Stages& s) {
  const auto& set = s.set;
  const auto& level = s.level;
  io::Json j;
  j["frames"] = set.frames_read;
  j["fps"] = set.fps;
  j["window_s"] = o.superposition.window_s;
  j["plate_row"] = s.plate_row;
  j["level"] = {{"value", level.value}, {"mode", level.mode}, {"background", level.background},
                {"noise_floor", level.noise_floor}, {"upper_limit", level.upper_limit},
                {"score", level.score}};
  j["heights"] = {{"t_s", s.t}, {"h", s.h}, {"h_stderr", s.herr}, {"unit", s.unit}};
  j["fit"] = fit_to_json(s.fit);
  j["superpositions"] = static_cast<int>(set.images.size());
  j["frames_used"] = set.frames_used;
  j["time_source"] = set.time_source;
  j["input_kind"] = set.input_kind;
  if (!set.video_reader.empty()) {
    j["video_reader"] = set.video_reader;
    j["decoder"] = set.decoder;
    j["decode_errors"] = set.decode_errors;
  }
  j["bit_depth"] = set.bit_depth;
  j["combine"] = imaging::to_string(o.superposition.combine);
  j["plate_mode"] = s.plate_mode;
  j["roi"] = {s.roi.x, s.roi.y, s.roi.w, s.roi.h};
  j["t_convention"] = "t_s is the mean timestamp of the frames in each window (window mid-time)";
  j["dropped_partial_windows"] = set.dropped_partial_windows;
  j["frames_announced"] = set.frames_announced;
  j["frames_repeated"] = set.frames_repeated;
  j["frames_missing"] = set.frames_missing;
  j["timestamp_gaps"] = set.timestamp_gaps;
  j["truncated"] = set.truncated;
  j["duration_s"] = set.duration_s;
  j["effective_bit_depth"] = set.effective_bit_depth;
  j["bit_alignment"] = set.bit_alignment;
  j["rotate_deg"] = o.superposition.rotate_deg;
  j["flip"] = imaging::to_string(o.superposition.flip);
  j["fit_from"] = s.fit_from;
  if (o.t0_auto)
    j["t0_auto"] = {{"index", s.decay_start.index}, {"t_s", s.decay_start.t_s},
                    {"fit_from", s.decay_start.fit_from}, {"skipped", s.decay_start.skipped},
                    {"peak_height", s.decay_start.peak_height * s.to_unit}};
  if (s.have_sensitivity) {
    const auto& v = s.sensitivity;
    auto arr = [](const std::vector<double>& x) {
      io::Json a = io::Json::array();
      for (double d : x) a.push_back(std::isfinite(d) ? io::Json(d) : io::Json(nullptr));
      return a;
    };
    j["level_sensitivity"] = {{"levels", arr(v.level)},
                              {"a_per_s", arr(v.a_per_s)},
                              {"a_stderr", arr(v.a_stderr)},
                              {"points", v.points},
                              {"a_min", v.a_min},
                              {"a_max", v.a_max},
                              {"max_shift_sigma", v.max_shift_sigma},
                              {"chi2", v.chi2},
                              {"chi2_dof", v.chi2_dof},
                              {"consistent", !v.sensitive},
                              {"verdict", v.verdict}};
  }
  j["notes"] = set.notes;
  j["config"] = config_json(o, s);
  j["version"] = version_text();
  return j;
}

std::string gray_units(const imaging::SuperpositionSet& set) {
  return set.bit_depth == 16 ? "gray (16-bit)" : "gray (8-bit)";
}

// The superposition cube, the largest output (61 MB of float32 for 10 s of
// 640x480 at 0.2 s windows; uncompressed unless compress_cube: shuffle +
// deflate cost ~0.6 s of CPU). It depends on the superpositions only, so
// run_analyze writes it on a task of its own while the plate, the level, the
// fit and the level sensitivity are computed (none of which touches HDF5:
// one thread at a time uses the library, as its non-thread-safe build
// requires).
void write_cube(io::H5Writer& w, const AnalyzeOptions& o, const imaging::SuperpositionSet& set) {
  w.set_deflate(o.compress_cube);
  const auto& first = set.images.front();
  // The stack of superpositions is the long write: a signal stops it between images.
  w.set_between_chunks([] { throw_if_interrupted("while writing analysis.h5; summary.json was not written"); });
  const std::size_t K = set.images.size(), H = static_cast<std::size_t>(first.height),
                    Wd = static_cast<std::size_t>(first.width);
  // Image by image from the superpositions themselves: joining them first
  // was a 61 MB copy into fresh memory (~0.1 s of page faults and copying).
  w.write_rows("superpositions/images", [&](std::size_t k) { return set.images[k].pixels.data(); },
               {K, H, Wd},
               {gray_units(set), std::string(imaging::to_string(o.superposition.combine)) +
                                     " of the frames in each window"});
  w.set_deflate(true);
}

// Everything else in analysis.h5, after write_cube (run_analyze closes it).
void write_analysis_h5(io::H5Writer& w, const Stages& s, const io::Json& cfg, const JobContext& ctx) {
  const auto& set = s.set;
  const auto& first = set.images.front();
  const std::size_t K = set.images.size(), H = static_cast<std::size_t>(first.height),
                    Wd = static_cast<std::size_t>(first.width);
  const std::string gray = gray_units(set);
  w.write("superpositions/t_start", std::span<const double>(set.t_start_s), {K}, {"s", "window start"});
  w.write("superpositions/t_mid", std::span<const double>(set.t_mid_s), {K},
          {"s", "mean frame time in window"});
  const std::vector<std::int32_t> fc(set.frame_count.begin(), set.frame_count.end());
  w.write("superpositions/frames", std::span<const std::int32_t>(fc), {K}, {"1", "frames in window"});
  std::vector<double> height(s.profiles.height_px);
  for (auto& v : height) v *= s.to_unit;
  std::vector<double> pm;
  for (const auto& p : s.profiles.profile) pm.insert(pm.end(), p.begin(), p.end());
  w.write("profiles/gray", std::span<const double>(pm), {K, height.size()},
          {gray, "row profile: mean over ROI columns (time x height)"});
  w.write("profiles/height", std::span<const double>(height), {height.size()},
          {s.unit, "height above the plate"});
  w.write("profiles/t", std::span<const double>(s.t), {K}, {"s", "window mid-time"});
  w.write("level/candidates", std::span<const double>(s.level.candidates), {s.level.candidates.size()},
          {gray, "gray levels tried by the automatic level choice"});
  w.write("level/scores", std::span<const double>(s.level.scores), {s.level.scores.size()},
          {"1", "height discrimination / uncertainty"});
  w.set_attr("level", "value", s.level.value);
  w.set_attr("level", "mode", s.level.mode);
  w.set_attr("level", "noise_floor", s.level.noise_floor);
  w.write("heights/t", std::span<const double>(s.t), {K}, {"s", "window mid-time"});
  w.write("heights/h", std::span<const double>(s.h), {K}, {s.unit, "bed height at the gray level"});
  w.write("heights/h_stderr", std::span<const double>(s.herr), {K},
          {s.unit, "height uncertainty (1 sigma)"});
  std::vector<double> tm, hm, hsd;
  for (int i = 0; i <= 200; ++i) {
    const double tt = s.t.front() + (s.t.back() - s.t.front()) * i / 200.0;
    tm.push_back(tt);
    hm.push_back(s.fit.model(tt));  // over the whole range (t0 auto: the fit covers [fit_from, end))
    hsd.push_back(s.fit.model_stderr(tt));
  }
  w.write("fit/model_t", std::span<const double>(tm), {tm.size()}, {"s", "time"});
  w.write("fit/model_h", std::span<const double>(hm), {hm.size()}, {s.unit, "h0 + h1 exp(-a t)"});
  w.write("fit/model_h_stderr", std::span<const double>(hsd), {hsd.size()},
          {s.unit, "1-sigma band of the model"});
  w.write("fit/residuals", std::span<const double>(s.fit.residuals), {s.fit.residuals.size()},
          {s.unit, "h - model"});
  const std::vector<double> fit_t(s.t.begin() + static_cast<std::ptrdiff_t>(s.fit_from), s.t.end());
  w.write("fit/t", std::span<const double>(fit_t), {fit_t.size()}, {"s", "window mid-time of the fitted heights"});
  // Dimension scales: xarray/netCDF readers get named dimensions and
  // coordinates (ds.gray.sel(t=1.0, method="nearest")).
  std::vector<std::int32_t> rows(H), cols(Wd);
  for (std::size_t i = 0; i < H; ++i) rows[i] = static_cast<std::int32_t>(i);
  for (std::size_t i = 0; i < Wd; ++i) cols[i] = static_cast<std::int32_t>(i);
  w.write("superpositions/row", std::span<const std::int32_t>(rows), {H}, {"px", "image row (0 = top)"});
  w.write("superpositions/column", std::span<const std::int32_t>(cols), {Wd}, {"px", "image column"});
  w.attach_scale("superpositions/images", 0, "superpositions/t_mid");
  w.attach_scale("superpositions/images", 1, "superpositions/row");
  w.attach_scale("superpositions/images", 2, "superpositions/column");
  for (const char* d : {"superpositions/t_start", "superpositions/frames"})
    w.attach_scale(d, 0, "superpositions/t_mid");
  w.attach_scale("profiles/gray", 0, "profiles/t");
  w.attach_scale("profiles/gray", 1, "profiles/height");
  w.attach_scale("level/scores", 0, "level/candidates");
  for (const char* d : {"heights/h", "heights/h_stderr"}) w.attach_scale(d, 0, "heights/t");
  for (const char* d : {"fit/model_h", "fit/model_h_stderr"}) w.attach_scale(d, 0, "fit/model_t");
  w.attach_scale("fit/residuals", 0, "fit/t");
  if (s.have_sensitivity) {
    const auto& v = s.sensitivity;
    const std::size_t L = v.level.size();
    w.write("level_sensitivity/level", std::span<const double>(v.level), {L}, {gray, "gray level"});
    w.write("level_sensitivity/a_per_s", std::span<const double>(v.a_per_s), {L}, {"1/s", "fitted a at the level"});
    w.write("level_sensitivity/a_stderr", std::span<const double>(v.a_stderr), {L}, {"1/s", "its standard error"});
    w.write("level_sensitivity/a_ci95_lo", std::span<const double>(v.a_ci95_lo), {L}, {"1/s", "95% interval, low"});
    w.write("level_sensitivity/a_ci95_hi", std::span<const double>(v.a_ci95_hi), {L}, {"1/s", "95% interval, high"});
    const std::vector<std::int32_t> pts(v.points.begin(), v.points.end());
    w.write("level_sensitivity/points", std::span<const std::int32_t>(pts), {L}, {"1", "superpositions crossed"});
    for (const char* d : {"level_sensitivity/a_per_s", "level_sensitivity/a_stderr", "level_sensitivity/a_ci95_lo",
                          "level_sensitivity/a_ci95_hi", "level_sensitivity/points"})
      w.attach_scale(d, 0, "level_sensitivity/level");
    w.set_attr("level_sensitivity", "verdict", v.verdict);
  }
  w.set_attr("fit", "json", fit_to_json(s.fit).dump());
  w.set_attr("fit", "a_per_s", s.fit.a_per_s);
  w.set_attr("fit", "a_stderr", s.fit.a_stderr);
  w.set_attr("/", "config", cfg.dump());
  w.set_attr("/", "versions", version_text());
  w.set_attr("/", "command_line", ctx.command_line);
  w.set_attr("/", "time_source", set.time_source);
  w.set_attr("/", "height_unit", s.unit);
}

// Work beside the main line of run_analyze, one thread per task. Every task
// is joined before the destructor returns (tasks refer to the stages and the
// output directory); get_all() waits for all and rethrows the first failure
// in the order the tasks were started.
class Tasks {
 public:
  Tasks() = default;
  Tasks(const Tasks&) = delete;
  Tasks& operator=(const Tasks&) = delete;
  ~Tasks() {
    for (auto& f : tasks_)
      if (f.valid()) f.wait();
  }
  std::size_t start(std::function<void()> task) {
    tasks_.push_back(std::async(std::launch::async, std::move(task)));
    return tasks_.size() - 1;
  }
  void get(std::size_t i) { tasks_[i].get(); }
  void get_all() {
    std::exception_ptr first;
    for (auto& f : tasks_) {
      if (!f.valid()) continue;
      try {
        f.get();
      } catch (...) {
        if (!first) first = std::current_exception();
      }
    }
    if (first) std::rethrow_exception(first);
  }

 private:
  std::vector<std::future<void>> tasks_;
};

// Missing or unreadable inputs are bad input (exit 2), told before any
// output exists; a pattern's frames are checked by the reader.
void check_input_readable(const std::string& input) {
  namespace fs = std::filesystem;
  if (input.find('%') != std::string::npos) return;
  std::error_code ec;
  if (!fs::exists(input, ec)) throw InputError("{input} " + input + " does not exist");
  const bool dir = fs::is_directory(input, ec);
  if (access(input.c_str(), dir ? (R_OK | X_OK) : R_OK) != 0)
    throw InputError("{input} " + input + " cannot be read (" + std::strerror(errno) + "); check its permissions");
}

}  // namespace

AnalyzeResult run_analyze(const AnalyzeOptions& o, const JobContext& ctx) {
  std::string err;
  if (!o.IsValid(&err)) throw InputError(err);
  check_input_readable(o.input);
  OutputDir out(o.output.out_dir, o.output.force);

  Stages s;
  const std::string unwritten = "; nothing was written";
  superpose_stage(o, ctx, s);
  throw_if_interrupted("after reading " + o.input + unwritten);
  // Each output is written by a task as soon as what it shows is computed,
  // beside the stages that follow (docs/analyze_speed.md: start-up,
  // decoding, then these on every core). The files stay under temporary
  // names until every stage and task has succeeded; then they are renamed
  // and summary.json, written last, marks the output complete. A failure or
  // a signal before the renames leaves nothing of this run. The tasks only read stage
  // results that are final when they start; one thread at a time uses HDF5
  // (the cube's task, then write_analysis_h5 after it), as its
  // non-thread-safe build requires.
  io::H5Writer h5(out.file("analysis.h5"));
  std::vector<AtomicFile> tif_file, strip_file, figures;
  // One gnuplot for the three figures, started now: its start-up runs beside
  // the plate and the level, and each figure is drawn as soon as it is known
  // (a gnuplot per figure cost ~0.05 s of CPU more each).
  io::FigureQueue figure_queue;
  Tasks tasks;  // joined before the files above and h5, s and out go away
  const auto cube = tasks.start([&] { write_cube(h5, o, s.set); });
  tasks.start([&] {
    AtomicFile f(out.file("superpositions.tif"));
    imaging::write_tiff_stack(s.set, f, {o.superposition.window_s, o.px_per_mm});
    tif_file.push_back(std::move(f));
  });
  plate_stage(o, s);
  height_stage(o, s);
  throw_if_interrupted("after the heights" + unwritten);
  figure_queue.add({profiles_script(s.profiles, s.level, s.to_unit, s.unit, s.t), out.file("profiles.png")});
  tasks.start([&] {
    AtomicFile f(out.file("superpositions.png"));
    const std::string png = imaging::superposition_strip_png(s.set, s.plate_row, s.crossings);
    if (png.empty()) throw RuntimeError("cannot encode " + f.final_path().string());
    write_text_atomic(f.tmp_path(), png);
    strip_file.push_back(std::move(f));
  });
  decay_start_stage(o, s);
  s.fit = fit_from(o, s, s.fit_from);  // 5. the fit
  throw_if_interrupted("after the fit" + unwritten);
  figure_queue.add({height_fit_script(s.t, s.h, s.herr, s.fit, s.unit), out.file("height_fit.png")});
  sensitivity_stage(o, s);
  throw_if_interrupted("before writing the outputs" + unwritten);
  if (s.have_sensitivity) {
    std::string sens = level_sensitivity_script(s.sensitivity);
    if (!sens.empty()) figure_queue.add({std::move(sens), out.file("level_sensitivity.png")});
  }

  AnalyzeResult r;
  r.summary = summary_json(o, s);
  const std::string writing = "while writing the outputs; summary.json was not written";
  tasks.get(cube);  // rethrows a failure (or an interruption) of the cube's write
  write_analysis_h5(h5, s, r.summary["config"], ctx);
  throw_if_interrupted(writing);
  AtomicFile csv(out.file("heights.csv"));
  io::write_csv(csv.tmp_path(), io::Table{{"t", "h", "h_stderr"}, {s.t, s.h, s.herr}});
  figure_queue.finish(figures);
  tasks.get_all();  // rethrows the first failure, in the order the tasks started
  // The last moment to stop: then every file takes its name (analysis.h5
  // first: its close is the one that writes) and summary.json marks the
  // output complete. (Over an earlier output, --force, each rename frees the
  // replaced file's blocks: ~4 ms a file and ~45 ms for the 61 MB stack or
  // cube on the ext4 measured, with the directory locked, so running them at
  // once did not help.)
  throw_if_interrupted(writing);
  h5.close();
  csv.commit();
  for (auto* files : {&tif_file, &strip_file, &figures})
    for (auto& f : *files) f.commit();
  io::write_json(out.file("summary.json"), r.summary);
  out.commit();

  r.frames = s.set.frames_read;
  r.superpositions = static_cast<int>(s.set.images.size());
  r.plate_row = s.plate_row;
  r.level = s.level;
  r.t_s = s.t;
  r.h = s.h;
  r.h_stderr = s.herr;
  r.unit = s.unit;
  r.profile_height = s.profiles.height_px;
  for (auto& v : r.profile_height) v *= s.to_unit;
  r.profiles = std::move(s.profiles.profile);
  r.fit = s.fit;
  r.fit_from = s.fit_from;
  r.notes = s.set.notes;
  if (s.have_sensitivity && s.sensitivity.sensitive)
    r.notes.push_back("a depends on the gray level beyond its noise: " + s.sensitivity.verdict);
  return r;
}

}  // namespace selfcharge::pipeline
