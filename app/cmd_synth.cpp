// selfcharge synth: a synthetic drop-tower video with a known decay rate.
#include <filesystem>

#include "cli_util.hpp"
#include "command.hpp"
#include "selfcharge/core/progress.hpp"
#include "selfcharge/imaging/synth.hpp"
#include "selfcharge/io/json.hpp"

namespace selfcharge::app {
namespace {

struct SynthArgs {
  std::string out;
  bool force = false;
  imaging::SynthOptions o;
};

void run_synth(const SynthArgs& a) {
  namespace fs = std::filesystem;
  std::string err;
  if (!a.o.IsValid(&err)) throw InputError(err);
  fs::path out(a.out);
  fs::path truth_path = out.string() + ".truth.json";
  if (fs::exists(out)) {
    if (!a.force) throw InputError(a.out + " already exists; use --force to overwrite");
    fs::remove_all(out);
    fs::remove(truth_path);
  }
  int frames = static_cast<int>(a.o.duration_s * a.o.fps);
  Progress prog("synth", static_cast<std::uint64_t>(frames), "frames", context().quiet);
  auto t = imaging::synthesize(a.out, a.o, [&](int n) { prog.update(static_cast<std::uint64_t>(n)); });
  prog.finish();
  io::Json j;
  j["a_per_s"] = a.o.a_per_s;
  j["scale_h0_px"] = a.o.h0_px;
  j["scale_h1_px"] = a.o.h1_px;
  j["model"] = "hop-height scale s(t) = h0 + h1*exp(-a t); a fixed gray level is crossed at "
               "c*s(t), so the measured bed height decays at the same a";
  j["format"] = t.format;
  j["frames"] = t.frames;
  j["fps"] = a.o.fps;
  j["width"] = t.width;
  j["height"] = t.height;
  j["bit_depth"] = t.bit_depth;
  j["plate_row"] = t.plate_row;
  j["seed"] = a.o.seed;
  j["noise_gray"] = a.o.noise_gray;
  j["outliers_per_frame"] = a.o.outliers_per_frame;
  try {
    io::write_json(truth_path, j);
  } catch (...) {
    // A video without its truth is no synth output: remove it too.
    std::error_code ec;
    fs::remove_all(out, ec);
    throw;
  }
  std::fprintf(stderr, "synth: wrote %s (%d frames, %s) and %s\n", a.out.c_str(), t.frames,
               t.format.c_str(), truth_path.c_str());
}

const RegisterCommand reg{"synth", 30, [](CLI::App& app) {
  auto args = std::make_shared<SynthArgs>();
  auto* sub = app.add_subcommand("synth", "write a synthetic drop-tower video with a known decay rate");
  sub->add_option("--out", args->out,
                  "output: FILE.avi (MJPG), FILE.mp4 (H.264) or DIR (frame sequence); "
                  "FILE.truth.json is written beside it")->required();
  sub->add_flag("--force", args->force, "overwrite an existing output");
  auto& o = args->o;
  sub->add_option("--format", o.format, "auto|mjpg|h264|png|tiff16")->capture_default_str();
  sub->add_option("--a-per-s", o.a_per_s, "true decay rate a [1/s]")->capture_default_str();
  sub->add_option("--h0-px", o.h0_px, "asymptotic hop-height scale [px]")->capture_default_str();
  sub->add_option("--h1-px", o.h1_px, "decaying part of the hop-height scale [px]")->capture_default_str();
  sub->add_option("--duration-s", o.duration_s, "video length [s]")->capture_default_str();
  sub->add_option("--fps", o.fps, "frame rate [1/s]")->capture_default_str();
  sub->add_option("--width", o.width, "frame width [px]")->capture_default_str();
  sub->add_option("--height", o.height, "frame height [px]")->capture_default_str();
  sub->add_option("--noise", o.noise_gray, "sensor noise sigma [8-bit gray]")->capture_default_str();
  sub->add_option("--outliers", o.outliers_per_frame, "high-flying outliers per frame")->capture_default_str();
  sub->add_option("--hoppers", o.hoppers_per_100px, "hopping grains per 100 px of width at t=0")->capture_default_str();
  sub->add_option("--grain-radius-px", o.grain_radius_px, "grain radius [px]")->capture_default_str();
  sub->add_option("--mjpg-quality", o.mjpg_quality, "MJPG quality 1..100")->capture_default_str();
  sub->add_option("--seed", o.seed, "random seed")->capture_default_str();
  sub->add_option("--prelaunch-s", o.prelaunch_s,
                  "a rising, pre-launch phase of this length before the decay starts [s]")->capture_default_str();
  sub->add_option("--arc-frames", o.arc_frames,
                  "grains fly on ballistic arcs lasting this many frames (frames correlated in time; 0: independent)")
      ->capture_default_str();
  static const FlagNames flags = {
      {"SynthOptions.format", "--format"}, {"SynthOptions.a_per_s", "--a-per-s"},
      {"SynthOptions.h0_px", "--h0-px"}, {"SynthOptions.h1_px", "--h1-px"},
      {"SynthOptions.duration_s", "--duration-s"}, {"SynthOptions.fps", "--fps"},
      {"SynthOptions.width", "--width"}, {"SynthOptions.noise_gray", "--noise"},
      {"SynthOptions.outliers_per_frame", "--outliers"}, {"SynthOptions.grain_radius_px", "--grain-radius-px"},
      {"SynthOptions.prelaunch_s", "--prelaunch-s"}, {"SynthOptions.arc_frames", "--arc-frames"},
      {"SynthOptions.plate_top_frac", "plate position"}};
  sub->callback([args] { with_flag_names(flags, [&] { run_synth(*args); }); });
}};

}  // namespace
}  // namespace selfcharge::app
