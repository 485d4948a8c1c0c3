// `selfcharge analyze INPUT --out DIR` (CONTRACT.md): flags -> AnalyzeOptions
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
};

const FlagNames kFlags = {
    {"input", "INPUT"}, {"window_s", "--window-s"}, {"t0_s", "--t0-s"}, {"fps", "--fps"},
    {"combine", "--combine"}, {"roi", "--roi"}, {"plate_row", "--plate-row"},
    {"px_per_mm", "--px-per-mm"}, {"level", "--level"}, {"noise_k", "--noise-k"},
    {"allow_truncated", "--allow-truncated"}, {"loss", "--loss"}, {"loss_scale", "--loss-scale"},
    {"bootstrap", "--bootstrap"}, {"replicates", "--bootstrap-replicates"},
    {"block_length", "--block-length"}, {"seed", "--seed"}};

void run(AnalyzeArgs& a) {
  pipeline::AnalyzeOptions& o = a.o;
  o.output = {a.out.out, a.out.force};
  if (a.fps) {
    require_positive("{fps}", *a.fps);
    o.superposition.fps = *a.fps;
  }
  o.superposition.combine = imaging::parse_combine(a.combine);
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
  sub->add_option("--t0-s", o.superposition.t0_s, "start of the first window [s]")->capture_default_str();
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
