// `selfcharge dem --config FILE --out DIR [--resume]` (CONTRACT.md): the DEM
// bed of the paper's Methods. Library: sim/dem; this file only wires the CLI.
#include <omp.h>

#include <cstdio>
#include <filesystem>

#include "cli_util.hpp"
#include "command.hpp"
#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/progress.hpp"
#include "selfcharge/dem/run.hpp"

namespace selfcharge::app {
namespace {

struct DemCliOptions {
  std::string config;
  OutOptions out;
  bool resume = false;
  int threads = 0;
  std::uint64_t max_steps = 0;
};

void run_dem(const DemCliOptions& o) {
  namespace fs = std::filesystem;
  if (o.threads < 0) throw InputError("--threads must be >= 0 (0: OpenMP default)");
  if (o.threads > 0) omp_set_num_threads(o.threads);
  dem::DemConfig cfg = dem::load_dem_config(o.config);
  // An explicit thread count asks for the threaded loops whatever the bed size
  // (execution options never change results, so the checkpoint hash ignores them).
  if (o.threads > 1) cfg.execution.parallel_min_grains = 0;
  const fs::path dir(o.out.out);
  const fs::path ckpt = dir / "checkpoint.h5";
  std::unique_ptr<dem::DemRun> run;
  std::unique_ptr<OutputDir> out;
  if (o.resume) {
    if (fs::exists(dir / "summary.json"))
      throw InputError(dir.string() + " holds a finished run (summary.json); nothing to resume");
    if (!fs::exists(ckpt))
      throw InputError("--resume: " + ckpt.string() + " does not exist (run without --resume)");
    out = std::make_unique<OutputDir>(dir, true);
    run = dem::DemRun::from_checkpoint(cfg, ckpt);
    if (!Progress::global_quiet())
      std::fprintf(stderr, "dem: resuming at step %llu (t = %.6g s)\n",
                 static_cast<unsigned long long>(run->sim().step()), run->sim().time_s());
  } else {
    out = std::make_unique<OutputDir>(dir, o.out.force);
    run = std::make_unique<dem::DemRun>(cfg);
  }
  const auto& sim = run->sim();
  const bool quiet = Progress::global_quiet();
  if (!quiet)
    std::fprintf(stderr,
               "dem: %zu grains, box %.4g x %.4g m (%s), dt = %.4g s (%.0f steps per shortest "
               "collision), V = %.4g m/s, %d threads\n",
               sim.state().size(), cfg.box.lx_m, cfg.box.ly_m, dem::to_string(cfg.box.reading),
               sim.dt_s(), sim.min_contact_duration_s() / sim.dt_s(), sim.kick_speed_m_s(),
               omp_get_max_threads());
  Progress progress("dem", run->total_steps(), "steps", Progress::global_quiet());
  const bool done = run->advance(o.max_steps, ckpt, &progress);
  progress.finish();
  if (!done) {
    // --max-steps: stopped on purpose; the checkpoint is the result.
    out->commit();
    if (!quiet)
      std::fprintf(stderr, "dem: stopped at step %llu; continue with --resume\n",
                 static_cast<unsigned long long>(run->sim().step()));
    return;
  }
  run->write_outputs(dir);
  out->commit();
  if (quiet) return;
  if (cfg.run.settle)
    std::fprintf(stderr, "dem: settling ended at %.4g s (%s), bulk packing fraction %.3f\n",
                 run->settle_end_s(), run->summary()["settle"]["reason"].get<std::string>().c_str(),
                 run->packing_fraction_settled());
  std::fprintf(stderr, "dem: %llu steps, %.4g particle-steps/s; wrote %s\n",
               static_cast<unsigned long long>(run->sim().step()),
               static_cast<double>(run->sim().state().size() * run->sim().step()) /
                   std::max(run->wall_s(), 1e-9),
               (dir / "summary.json").string().c_str());
}

const RegisterCommand reg{"dem", 60, [](CLI::App& app) {
  auto opts = std::make_shared<DemCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "dem",
      "DEM of the agitated bed (paper Methods): settle, then kick from the bottom wall; writes "
      "summary.json, dem.h5 (time series + H5MD), dem.xdmf (ParaView), plots, checkpoint.h5");
  sub->add_option("--config", opts->config, "TOML config (docs/dem.md lists every key)")
      ->required();
  add_out_options(sub, opts->out);
  sub->add_flag("--resume", opts->resume, "continue a killed run from DIR/checkpoint.h5");
  sub->add_option("--threads", opts->threads,
                  "OpenMP threads (0: default; > 1 forces the threaded loops, which by default start "
                  "at [execution] parallel_min_grains); results do not depend on it");
  sub->add_option("--max-steps", opts->max_steps,
                  "stop after this many steps of this invocation, leaving a checkpoint (0: run to the end)");
  sub->callback([opts] { run_dem(*opts); });
}};

}  // namespace
}  // namespace selfcharge::app
