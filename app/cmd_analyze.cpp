// `selfcharge analyze INPUT --out DIR` (docs/contract.md): flags -> AnalyzeOptions
// -> pipeline::run_analyze.
#include <cmath>
#include <optional>
#include <sstream>

#include "cli_util.hpp"
#include "command.hpp"
#include "selfcharge/pipeline/analyze.hpp"

namespace selfcharge::app {
namespace {

struct AnalyzeArgs {
  pipeline::AnalyzeOptions o;
  OutOptions out;
  std::optional<double> fps;  // unset: the container's clock
  std::string combine = "mean";
  std::string roi;
  std::string level = "auto";
  std::string loss = "squared";
  std::string t0 = "0";
  std::string flip = "none";
  std::string video_reader = "auto";
  std::string luma = "expand";
  bool no_sensitivity = false;
};

const FlagNames kFlags = {
    {"input", "INPUT"}, {"window_s", "--window-s"}, {"t0_s", "--t0-s"}, {"fps", "--fps"},
    {"combine", "--combine"}, {"roi", "--roi"}, {"plate_row", "--plate-row"},
    {"px_per_mm", "--px-per-mm"}, {"level", "--level"}, {"noise_k", "--noise-k"},
    {"allow_truncated", "--allow-truncated"}, {"loss", "--loss"}, {"loss_scale", "--loss-scale"},
    {"bootstrap", "--bootstrap"}, {"replicates", "--bootstrap-replicates"},
    {"block_length", "--block-length"}, {"seed", "--seed"},
    {"SuperpositionOptions.window_s", "--window-s"}, {"SuperpositionOptions.t0_s", "--t0-s"},
    {"SuperpositionOptions.fps", "--fps"}, {"SuperpositionOptions.combine", "--combine"},
    {"SuperpositionOptions.rotate_deg", "--rotate"}, {"SuperpositionOptions.flip", "--flip"},
    {"SuperpositionOptions.roi_x", "--roi"}, {"SuperpositionOptions.allow_truncated", "--allow-truncated"},
    {"rotate_deg", "--rotate"}, {"flip", "--flip"},
    {"SuperpositionOptions.video_reader", "--video-reader"},
    {"SuperpositionOptions.decode_threads", "--decode-threads"}, {"SuperpositionOptions.luma", "--luma"},
    {"compress_cube", "--compress-cube"}};

void run(AnalyzeArgs& a) {
  pipeline::AnalyzeOptions& o = a.o;
  o.output = {a.out.out, a.out.force};
  if (a.fps) {
    require_positive("{fps}", *a.fps);
    o.superposition.fps = *a.fps;
  }
  o.superposition.combine = imaging::parse_combine(a.combine);
  o.superposition.flip = imaging::parse_flip(a.flip);
  o.superposition.video_reader = imaging::parse_video_reader(a.video_reader);
  o.superposition.luma = imaging::parse_luma_mapping(a.luma);
  o.level_sensitivity = !a.no_sensitivity;
  if (a.t0 == "auto") {
    o.t0_auto = true;
    o.superposition.t0_s = 0;
  } else {
    std::istringstream is(a.t0);
    double v = 0;
    if (!(is >> v) || !is.eof() || !std::isfinite(v))
      throw InputError("{t0_s} must be 'auto' or a time in s (got '" + a.t0 + "')");
    o.superposition.t0_s = v;
  }
  if (!a.roi.empty()) o.roi = imaging::parse_roi(a.roi);
  if (a.level != "auto") {
    std::istringstream is(a.level);
    double v = 0;
    if (!(is >> v) || !is.eof() || !std::isfinite(v))
      throw InputError("{level} must be 'auto' or a gray value (got '" + a.level + "')");
    o.level = v;
  }
  o.fit.loss.kind = fit::loss_from_string(a.loss);
  const auto r = pipeline::run_analyze(o, context());
  if (context().quiet) return;
  for (const auto& n : r.notes) std::fprintf(stderr, "analyze: note: %s\n", n.c_str());
  for (const auto& w : r.fit.warnings) std::fprintf(stderr, "analyze: fit warning: %s\n", w.c_str());
  if (o.t0_auto)
    std::fprintf(stderr, "analyze: the decay starts at t = %.4g s; the fit starts at window %zu\n",
                 r.summary["t0_auto"]["t_s"].get<double>(), r.fit_from);
  std::fprintf(stderr, "analyze: a = %.4g +- %.2g 1/s (95%% CI %.4g..%.4g), r2 = %.4f, %zu heights -> %s\n",
               r.fit.a_per_s, r.fit.a_stderr, r.fit.a_ci95[0], r.fit.a_ci95[1], r.fit.r2, r.h.size(),
               a.out.out.c_str());
}

const RegisterCommand reg{"analyze", 10, [](CLI::App& app) {
  auto a = std::make_shared<AnalyzeArgs>();
  auto& o = a->o;
  a->o.fit.bootstrap.replicates = 400;
  auto* sub = app.add_subcommand("analyze", "video -> superpositions -> row profiles -> h(t) -> fit of a");
  sub->add_option("INPUT", o.input, "video file, directory of frames, or printf pattern (img_%05d.png)")->required();
  add_out_options(sub, a->out);
  sub->add_option("--fps", a->fps, "nominal frame rate; required for image sequences, overrides a video's clock");
  sub->add_option("--window-s", o.superposition.window_s, "superposition window [s]")->capture_default_str();
  sub->add_option("--t0-s", a->t0,
                  "start of the first window [s], or auto: the fit starts where the bed's decay starts")
      ->capture_default_str();
  sub->add_option("--rotate", o.superposition.rotate_deg,
                  "rotate frames clockwise by 0|90|180|270 degrees so the plate is at the bottom")
      ->capture_default_str();
  sub->add_option("--flip", a->flip, "mirror frames: none|horizontal|vertical")->capture_default_str();
  sub->add_flag("--no-level-sensitivity", a->no_sensitivity,
                "skip the fit of a at every gray level the automatic rule considered");
  sub->add_option("--video-reader", a->video_reader,
                  "auto|libav|opencv: libav hands out the luma plane on several threads; opencv "
                  "(cv::VideoCapture, BGR then gray) takes any format; auto: libav for 8-bit YUV/gray")
      ->capture_default_str();
  sub->add_option("--decode-threads", o.superposition.decode_threads,
                  "video decoding threads of the libav reader, 0 = one per core (results do not depend on it)")
      ->capture_default_str();
  sub->add_option("--luma", a->luma,
                  "libav reader, limited-range video: expand (Y-16)*255/219 as OpenCV's gray, or coded")
      ->capture_default_str();
  sub->add_flag("--compress-cube", o.compress_cube,
                "deflate the superposition cube in analysis.h5 (~2.5x smaller, ~0.6 s CPU per 10 s of 640x480)");
  sub->add_option("--combine", a->combine, "mean|max|sum over each window")->capture_default_str();
  sub->add_option("--roi", a->roi, "region of interest x,y,w,h [px] (default: whole frame)");
  sub->add_option("--plate-row", o.plate_row, "image row of the plate surface [px] (default: detected)");
  sub->add_option("--px-per-mm", o.px_per_mm, "calibration; heights in mm when given, px otherwise");
  sub->add_option("--level", a->level, "gray level for the height: auto or a value")->capture_default_str();
  sub->add_option("--noise-k", o.level_options.noise_k, "auto level: noisy region below background + k*sigma")->capture_default_str();
  sub->add_flag("--allow-truncated", o.superposition.allow_truncated, "analyse the decodable part of a truncated video");
  sub->add_option("--loss", a->loss, "fit loss: squared | huber | cauchy")
      ->check(CLI::IsMember({"squared", "huber", "cauchy"}))->capture_default_str();
  sub->add_option("--loss-scale", o.fit.loss.scale, "robust loss scale (in height stderr units)")->capture_default_str();
  sub->add_flag("--bootstrap", o.fit.bootstrap.enabled,
                "residual block bootstrap interval for a (consecutive superpositions share noise)");
  sub->add_option("--bootstrap-replicates", o.fit.bootstrap.replicates, "bootstrap refits")->capture_default_str();
  sub->add_option("--block-length", o.fit.bootstrap.block_length, "bootstrap block length in points, 0 = auto")->capture_default_str();
  sub->add_option("--seed", o.fit.bootstrap.seed, "bootstrap seed")->capture_default_str();
  sub->callback([a] { with_flag_names(kFlags, [&] { run(*a); }); });
}};

}  // namespace
}  // namespace selfcharge::app
