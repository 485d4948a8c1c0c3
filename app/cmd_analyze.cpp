// selfcharge analyze: video -> superpositions -> row profiles -> h(t) -> fit
// (DESIGN.md §1 items 1-4, paper Fig. 7).
#include <cmath>
#include <filesystem>
#include <future>
#include <optional>
#include <sstream>

#include "analyze_plots.hpp"
#include "cli_util.hpp"
#include "command.hpp"
#include "fit_json.hpp"
#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/progress.hpp"
#include "selfcharge/fit/exp_decay.hpp"
#include "selfcharge/imaging/imaging.hpp"
#include "selfcharge/io/h5.hpp"
#include "selfcharge/io/json.hpp"
#include "selfcharge/io/table.hpp"

namespace selfcharge::app {
namespace {

struct AnalyzeArgs {
  std::string input;
  OutOptions out;
  imaging::SuperpositionOptions sp;
  std::string combine = "mean";
  std::string roi;
  double plate_row = std::nan("");
  double px_per_mm = 0;
  std::string level = "auto";
  double noise_k = imaging::LevelOptions{}.noise_k;
  std::optional<double> fps_arg;  // unset: the container's clock
  // Fit options (the fit engine's; see docs/fit.md).
  std::string loss = "squared";
  double loss_scale = 1.0;
  bool bootstrap = false;
  int replicates = 400;
  int block_length = 0;
  std::uint64_t seed = 1;
};

void run_analyze(const AnalyzeArgs& a) {
  std::string err;
  if (a.fps_arg) require_positive("--fps", *a.fps_arg);
  if (!a.sp.IsValid(&err)) throw InputError(err);
  if (a.px_per_mm != 0) require_positive("--px-per-mm", a.px_per_mm);
  if (!std::isnan(a.plate_row)) require_positive("--plate-row", a.plate_row);
  require_positive("--noise-k", a.noise_k);
  imaging::SuperpositionOptions sp = a.sp;
  if (a.fps_arg) sp.fps = *a.fps_arg;
  sp.combine = imaging::parse_combine(a.combine);
  imaging::Roi roi = a.roi.empty() ? imaging::Roi{} : imaging::parse_roi(a.roi);
  sp.roi_x = roi.x;
  sp.roi_w = roi.w;
  double level_value = 0;
  bool level_auto = a.level == "auto";
  if (!level_auto) {
    std::istringstream is(a.level);
    if (!(is >> level_value) || !is.eof() || !std::isfinite(level_value))
      throw InputError("--level must be 'auto' or a gray value (got '" + a.level + "')");
  }
  if (!std::filesystem::exists(a.input) && a.input.find('%') == std::string::npos)
    throw InputError("input " + a.input + " does not exist");

  OutputDir out(a.out.out, a.out.force);

  // 1. Superpositions (paper Fig. 7a).
  Progress prog("analyze", 0, "frames", false);
  auto set = imaging::superpose(a.input, sp, [&](int n) { prog.update(static_cast<std::uint64_t>(n)); });
  prog.finish();
  const auto& first = set.images.front();
  roi = imaging::resolve_roi(roi, first.width, first.height);

  // 2. Plate row: given, or the strongest horizontal edge of the mean image.
  double plate_row = a.plate_row;
  std::string plate_mode = "manual";
  if (std::isnan(plate_row)) {
    imaging::Image mean = first;
    for (std::size_t k = 1; k < set.images.size(); ++k)
      for (std::size_t i = 0; i < mean.pixels.size(); ++i) mean.pixels[i] += set.images[k].pixels[i];
    for (auto& v : mean.pixels) v /= static_cast<float>(set.images.size());
    plate_row = imaging::detect_plate_row(mean, roi);
    plate_mode = "detected";
  } else if (plate_row >= first.height) {
    throw InputError("--plate-row " + std::to_string(plate_row) + " is below the frame (height " +
                     std::to_string(first.height) + ")");
  }

  // 3. Row profiles (Fig. 7b) and the gray level.
  auto prof = imaging::row_profiles(set, roi, plate_row);
  imaging::LevelOptions lo;
  lo.noise_k = a.noise_k;
  auto level = level_auto ? imaging::choose_level(prof, lo) : imaging::manual_level(prof, level_value);

  // 4. Heights (Fig. 7c), px -> mm when calibrated.
  auto hs = imaging::crossing_heights(prof, level.value);
  std::string missing;
  for (std::size_t k = 0; k < hs.size(); ++k)
    if (!hs[k].found) missing += (missing.empty() ? "" : ",") + std::to_string(k);
  if (!missing.empty())
    throw InputError("gray level " + std::to_string(level.value) +
                     " is not crossed above the bed in superposition(s) " + missing +
                     "; choose another --level (profiles span " + std::to_string(level.background) +
                     ".." + std::to_string(level.upper_limit) + ")");
  const bool mm = a.px_per_mm > 0;
  const double to_unit = mm ? 1.0 / a.px_per_mm : 1.0;
  const std::string unit = mm ? "mm" : "px";
  std::vector<double> t = set.t_mid_s, h, herr;
  for (auto& c : hs) {
    h.push_back(c.height_px * to_unit);
    herr.push_back(c.stderr_px * to_unit);
  }
  if (h.size() < 4)
    throw InputError("only " + std::to_string(h.size()) + " complete " + std::to_string(sp.window_s) +
                     " s superposition(s); the fit of h0 + h1*exp(-a t) needs at least 4: use a longer "
                     "video or a shorter --window-s");

  // 5. Fit.
  fit::ExpDecayOptions fo;
  fo.loss.kind = a.loss == "huber" ? fit::Loss::kHuber
                 : a.loss == "cauchy" ? fit::Loss::kCauchy
                                      : fit::Loss::kSquared;
  fo.loss.scale = a.loss_scale;
  fo.bootstrap.enabled = a.bootstrap;
  fo.bootstrap.replicates = a.replicates;
  fo.bootstrap.block_length = a.block_length;
  fo.bootstrap.seed = a.seed;
  if (!fo.IsValid(&err)) throw InputError(err);
  auto fr = fit::fit_exp_decay(t, h, herr, fo);

  // Outputs: summary.json, analysis.h5, heights.csv, plots.
  io::Json cfg;
  cfg["input"] = a.input;
  cfg["fps"] = sp.fps;
  cfg["window_s"] = sp.window_s;
  cfg["t0_s"] = sp.t0_s;
  cfg["combine"] = a.combine;
  cfg["roi"] = {roi.x, roi.y, roi.w, roi.h};
  cfg["plate_row"] = std::isnan(a.plate_row) ? io::Json("detect") : io::Json(a.plate_row);
  cfg["px_per_mm"] = a.px_per_mm;
  cfg["level"] = a.level;
  cfg["noise_k"] = a.noise_k;
  cfg["allow_truncated"] = sp.allow_truncated;
  cfg["loss"] = a.loss;
  cfg["loss_scale"] = a.loss_scale;
  cfg["bootstrap"] = a.bootstrap;
  cfg["bootstrap_replicates"] = a.replicates;
  cfg["block_length"] = a.block_length;
  cfg["seed"] = a.seed;

  io::Json s;
  s["frames"] = set.frames_read;
  s["fps"] = set.fps;
  s["window_s"] = sp.window_s;
  s["plate_row"] = plate_row;
  s["level"] = {{"value", level.value}, {"mode", level.mode}, {"background", level.background},
                {"noise_floor", level.noise_floor}, {"upper_limit", level.upper_limit},
                {"score", level.score}};
  s["heights"] = {{"t_s", t}, {"h", h}, {"h_stderr", herr}, {"unit", unit}};
  s["fit"] = fit_to_json(fr);
  s["superpositions"] = static_cast<int>(set.images.size());
  s["frames_used"] = set.frames_used;
  s["time_source"] = set.time_source;
  s["input_kind"] = set.input_kind;
  s["bit_depth"] = set.bit_depth;
  s["combine"] = a.combine;
  s["plate_mode"] = plate_mode;
  s["roi"] = {roi.x, roi.y, roi.w, roi.h};
  s["t_convention"] = "t_s is the mean timestamp of the frames in each window (window mid-time)";
  s["dropped_partial_windows"] = set.dropped_partial_windows;
  s["notes"] = set.notes;
  s["config"] = cfg;
  s["version"] = version_text();

  // The figures (gnuplot processes, PNG encoding) run beside the HDF5 write;
  // they only read what is computed above.
  auto plots = std::async(std::launch::async, [&] {
    imaging::write_superposition_strip(set, plate_row, hs, out.file("superpositions.png").string());
    plot_profiles(out.file("profiles.png"), prof, level, to_unit, unit, t);
    plot_height_fit(out.file("height_fit.png"), t, h, herr, fr, unit);
  });
  {
    io::H5Writer w(out.file("analysis.h5"));
    std::size_t K = set.images.size(), H = static_cast<std::size_t>(first.height),
                Wd = static_cast<std::size_t>(first.width);
    std::vector<float> cube;
    cube.reserve(K * H * Wd);
    for (auto& im : set.images) cube.insert(cube.end(), im.pixels.begin(), im.pixels.end());
    std::string gray = set.bit_depth == 16 ? "gray (16-bit)" : "gray (8-bit)";
    w.write("superpositions/images", std::span<const float>(cube), {K, H, Wd},
            {gray, std::string(imaging::to_string(sp.combine)) + " of the frames in each window"});
    w.write("superpositions/t_start", std::span<const double>(set.t_start_s), {K}, {"s", "window start"});
    w.write("superpositions/t_mid", std::span<const double>(set.t_mid_s), {K}, {"s", "mean frame time in window"});
    std::vector<std::int32_t> fc(set.frame_count.begin(), set.frame_count.end());
    w.write("superpositions/frames", std::span<const std::int32_t>(fc), {K}, {"1", "frames in window"});
    std::vector<double> height(prof.height_px);
    for (auto& v : height) v *= to_unit;
    std::vector<double> pm;
    for (auto& p : prof.profile) pm.insert(pm.end(), p.begin(), p.end());
    w.write("profiles/gray", std::span<const double>(pm), {K, height.size()},
            {gray, "row profile: mean over ROI columns (time x height)"});
    w.write("profiles/height", std::span<const double>(height), {height.size()},
            {unit, "height above the plate"});
    w.write("profiles/t", std::span<const double>(t), {K}, {"s", "window mid-time"});
    w.write("level/candidates", std::span<const double>(level.candidates), {level.candidates.size()},
            {gray, "gray levels tried by --level auto"});
    w.write("level/scores", std::span<const double>(level.scores), {level.scores.size()},
            {"1", "height discrimination / uncertainty"});
    w.set_attr("level", "value", level.value);
    w.set_attr("level", "mode", level.mode);
    w.set_attr("level", "noise_floor", level.noise_floor);
    w.write("heights/t", std::span<const double>(t), {K}, {"s", "window mid-time"});
    w.write("heights/h", std::span<const double>(h), {K}, {unit, "bed height at the gray level"});
    w.write("heights/h_stderr", std::span<const double>(herr), {K}, {unit, "height uncertainty (1 sigma)"});
    std::vector<double> tm, hm, hsd;
    for (int i = 0; i <= 200; ++i) {
      double tt = t.front() + (t.back() - t.front()) * i / 200.0;
      tm.push_back(tt);
      hm.push_back(fr.model(tt));
      hsd.push_back(fr.model_stderr(tt));
    }
    w.write("fit/model_t", std::span<const double>(tm), {tm.size()}, {"s", "time"});
    w.write("fit/model_h", std::span<const double>(hm), {hm.size()}, {unit, "h0 + h1 exp(-a t)"});
    w.write("fit/model_h_stderr", std::span<const double>(hsd), {hsd.size()}, {unit, "1-sigma band of the model"});
    w.write("fit/residuals", std::span<const double>(fr.residuals), {fr.residuals.size()}, {unit, "h - model"});
    w.set_attr("fit", "json", fit_to_json(fr).dump());
    w.set_attr("fit", "a_per_s", fr.a_per_s);
    w.set_attr("fit", "a_stderr", fr.a_stderr);
    w.set_attr("/", "config", cfg.dump());
    w.set_attr("/", "versions", version_text());
    w.set_attr("/", "command_line", invocation());
    w.set_attr("/", "time_source", set.time_source);
    w.set_attr("/", "height_unit", unit);
    w.close();
  }
  io::write_csv(out.file("heights.csv"), io::Table{{"t", "h", "h_stderr"}, {t, h, herr}});
  plots.get();  // rethrows a failure of the figure thread
  io::write_json(out.file("summary.json"), s);
  out.commit();
  // Logs only once the run has succeeded: a failed run prints its one error line alone.
  if (Progress::global_quiet()) return;
  for (auto& n : set.notes) std::fprintf(stderr, "analyze: note: %s\n", n.c_str());
  for (auto& w : fr.warnings) std::fprintf(stderr, "analyze: fit warning: %s\n", w.c_str());
  std::fprintf(stderr, "analyze: a = %.4g +- %.2g 1/s (95%% CI %.4g..%.4g), r2 = %.4f, %zu heights -> %s\n",
               fr.a_per_s, fr.a_stderr, fr.a_ci95[0], fr.a_ci95[1], fr.r2, h.size(),
               out.path().c_str());
}

const RegisterCommand reg{"analyze", 10, [](CLI::App& app) {
  auto a = std::make_shared<AnalyzeArgs>();
  auto* sub = app.add_subcommand("analyze", "video -> superpositions -> row profiles -> h(t) -> fit of a");
  sub->add_option("INPUT", a->input, "video file, directory of frames, or printf pattern (img_%05d.png)")->required();
  add_out_options(sub, a->out);
  sub->add_option("--fps", a->fps_arg, "nominal frame rate; required for image sequences, overrides a video's clock");
  sub->add_option("--window-s", a->sp.window_s, "superposition window [s]")->capture_default_str();
  sub->add_option("--t0-s", a->sp.t0_s, "start of the first window [s]")->capture_default_str();
  sub->add_option("--combine", a->combine, "mean|max|sum over each window")->capture_default_str();
  sub->add_option("--roi", a->roi, "region of interest x,y,w,h [px] (default: whole frame)");
  sub->add_option("--plate-row", a->plate_row, "image row of the plate surface [px] (default: detected)");
  sub->add_option("--px-per-mm", a->px_per_mm, "calibration; heights in mm when given, px otherwise");
  sub->add_option("--level", a->level, "gray level for the height: auto or a value")->capture_default_str();
  sub->add_option("--noise-k", a->noise_k, "auto level: noisy region below background + k*sigma")->capture_default_str();
  sub->add_flag("--allow-truncated", a->sp.allow_truncated, "analyse the decodable part of a truncated video");
  sub->add_option("--loss", a->loss, "fit loss: squared | huber | cauchy")
      ->check(CLI::IsMember({"squared", "huber", "cauchy"}))->capture_default_str();
  sub->add_option("--loss-scale", a->loss_scale, "robust loss scale (in height stderr units)")->capture_default_str();
  sub->add_flag("--bootstrap", a->bootstrap,
                "residual block bootstrap interval for a (consecutive superpositions share noise)");
  sub->add_option("--bootstrap-replicates", a->replicates, "bootstrap refits")->capture_default_str();
  sub->add_option("--block-length", a->block_length, "bootstrap block length in points, 0 = auto")->capture_default_str();
  sub->add_option("--seed", a->seed, "bootstrap seed")->capture_default_str();
  sub->callback([a] { run_analyze(*a); });
}};

}  // namespace
}  // namespace selfcharge::app
