// The dem job (dem.hpp): config, fresh run or continuation, the run with its
// writers observing, the outputs.
#include "selfcharge/pipeline/dem.hpp"

#include <cstdio>

#include "output.hpp"
#include <cmath>

#include "selfcharge/analysis/stop_rule.hpp"
#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"
#include "selfcharge/core/interrupt.hpp"
#include "selfcharge/core/progress.hpp"
#include "selfcharge/dem/run.hpp"
#include "selfcharge/io/h5.hpp"

namespace selfcharge::pipeline {

bool DemOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (output.out_dir.empty()) return fail("{out_dir} is empty");
  if (threads < 0) return fail("{threads} must be >= 0 (0: the OpenMP default)");
  return true;
}

DemResult run_dem(const DemOptions& o, const JobContext& ctx) {
  std::string err;
  if (!o.IsValid(&err)) throw InputError(err);
  return run_dem(dem::load_dem_config(o.config), o, ctx);
}

namespace {
void log_start(const dem::DemRun& run, const dem::DemConfig& cfg) {
  const auto& sim = run.sim();
  std::fprintf(stderr,
               "dem: %zu grains, box %.4g x %.4g m (%s), dt = %.4g s (%.0f steps per shortest "
               "collision), V = %.4g m/s, %d threads\n",
               sim.state().size(), cfg.box.lx_m, cfg.box.ly_m, dem::to_string(cfg.box.reading),
               sim.dt_s(), sim.min_contact_duration_s() / sim.dt_s(), sim.kick_speed_m_s(),
               dem::thread_count());
}
}  // namespace

DemResult run_dem(const dem::DemConfig& config, const DemOptions& o, const JobContext& ctx) {
  namespace fs = std::filesystem;
  std::string err;
  if (!o.IsValid(&err)) throw InputError(err);
  dem::set_thread_count(o.threads);
  dem::DemConfig cfg = config;
  // An explicit thread count asks for the threaded loops whatever the bed size
  // (execution options never change results, so the checkpoint ignores them).
  if (o.threads > 1) cfg.execution.parallel_min_grains = 0;
  const fs::path dir = o.output.out_dir;
  const fs::path ckpt = dir / "checkpoint.h5";

  std::unique_ptr<OutputDir> out;
  std::unique_ptr<dem::DemRun> run;
  std::unique_ptr<DemOutput> writer;
  if (o.resume) {
    if (fs::exists(dir / "summary.json"))
      throw InputError("{out_dir} " + dir.string() + " holds a finished run (summary.json); nothing to {resume}");
    if (!fs::exists(ckpt))
      throw InputError("{resume}: " + ckpt.string() + " does not exist (run without {resume})");
    out = std::make_unique<OutputDir>(dir, true);
    // A failed run's note is about the attempt this one replaces.
    std::error_code ec;
    fs::remove(dir / "failure.txt", ec);
    StreamCounts counts;
    run = dem::DemRun::from_checkpoint(cfg, read_checkpoint(ckpt, cfg, &counts));
    writer = std::make_unique<DemOutput>(dir, cfg, run->sim().state().size(), &counts);
    if (!ctx.quiet)
      std::fprintf(stderr, "dem: resuming at step %llu (t = %.6g s)\n",
                   static_cast<unsigned long long>(run->sim().step()), run->sim().time_s());
  } else {
    out = std::make_unique<OutputDir>(dir, o.output.force);
    if (!o.settled_bed.empty()) run = dem::DemRun::from_settled(cfg, read_settled_bed(o.settled_bed));
    else run = std::make_unique<dem::DemRun>(cfg);
    writer = std::make_unique<DemOutput>(dir, cfg, run->sim().state().size(), nullptr);
    run->start(writer.get());
  }
  if (!ctx.quiet) log_start(*run, cfg);

  Progress progress("dem", run->total_steps(), "steps", ctx.quiet);
  progress.resume_from(run->sim().step());
  // SIGINT/SIGTERM (core/interrupt.hpp): stop between steps at a checkpoint.
  // stop_when = rate_known: the rule is judged at every stop_check_interval_s
  // of agitation (at the first check after each boundary: the same step in a
  // resumed run as in an uninterrupted one, on the same samples).
  const bool rule_on = cfg.run.stop_when == dem::StopWhen::kRateKnown && run->charging_on();
  analysis::RateKnownRule rule;
  rule.rate_rel = cfg.run.stop_rate_rel;
  rule.flat_s = cfg.run.stop_flat_s;
  rule.flat_decades = cfg.run.stop_flat_decades;
  rule.decay_decades = cfg.run.stop_decay_decades;
  std::string stopped_because;
  // Boundary k of step s: whole stop_check_interval_s of agitation since the
  // settling's end step, from step counts alone (the same in any run).
  auto boundary = [&](std::uint64_t s) {
    const std::uint64_t e = run->settle().end_step;
    return s < e ? std::int64_t{-1}
                 : static_cast<std::int64_t>(std::floor(static_cast<double>(s - e) * run->sim().dt_s() /
                                                        cfg.run.stop_check_interval_s));
  };
  // The checks run every 64 steps: a resumed run has had every check up to
  // the last multiple of 64 at or before its checkpoint.
  std::int64_t last_check = -1;
  if (o.resume && run->phase() == dem::Phase::kAgitation)
    last_check = boundary(run->sim().step() & ~std::uint64_t{63});
  run->set_stop_check([&] {
    if (interrupt_signal() != 0) return true;
    if (!rule_on || run->phase() != dem::Phase::kAgitation) return false;
    const std::int64_t k = boundary(run->sim().step());
    if (k <= last_check) return false;
    last_check = k;
    if (k < 1) return false;
    const analysis::StopDecision d = analysis::rate_known(writer->samples(), rule);
    if (d.stop) stopped_because = "rate_known: " + d.reason;
    return d.stop;
  });
  bool done = false;
  try {
    done = run->advance(o.max_steps, writer.get(), &progress);
    if (!done && !stopped_because.empty() && interrupt_signal() == 0) {
      run->end_now(writer.get());
      writer->set_stopped_because(stopped_because);
      done = true;
    }
  } catch (const RuntimeError& e) {
    progress.finish();
    // A runtime failure (the overlap guard, a diverging step) keeps the last
    // complete checkpoint — hours of charging are not thrown away with the
    // run — and the partial stream it covers; dem.h5 and summary.json are not
    // written, so nothing looks finished. failure.txt says what happened.
    // Without a checkpoint yet there is nothing to continue from: the
    // directory goes as before (OutputDir).
    writer.reset();  // the partial stream closed (kept) before anything is read
    if (!fs::exists(ckpt)) throw;
    double ckpt_t = 0;
    try {
      ckpt_t = io::H5Reader(ckpt).attr_double("/meta", "time_s");
    } catch (const std::exception&) {
      throw e;  // not a readable checkpoint: as if none
    }
    out->commit();
    char where[256];
    std::snprintf(where, sizeof where, "; the last checkpoint (t = %.6g s) is kept in %s: resuming the run "
                  "continues from it (a resume may change [run] overlap_guard_rel and t_end_s)",
                  ckpt_t, ckpt.string().c_str());
    const std::string msg = one_line(e.what()) + where;
    try {
      write_text_atomic(dir / "failure.txt", msg + "\n");
    } catch (const std::exception&) {
      // The error line below still says it; a full disk must not hide the failure.
    }
    throw RuntimeError(msg);
  }
  progress.finish();
  DemResult r;
  r.finished = done;
  r.step = run->sim().step();
  r.time_s = run->sim().time_s();
  if (!done && interrupt_signal() != 0) {
    // Interrupted: the checkpoint and the partial output stay for a resume.
    out->commit();
    throw RuntimeError("interrupted by " + interrupt_signal_name() + " at step " +
                       std::to_string(r.step) + " (t = " + std::to_string(r.time_s) + " s); the " +
                       "checkpoint is saved in " + dir.string() + ": resume the run to continue");
  }
  if (!done) {
    // Stopped on purpose (max_steps): the checkpoint is the result.
    out->commit();
    if (!ctx.quiet)
      std::fprintf(stderr, "dem: stopped at step %llu; continue with resume\n",
                   static_cast<unsigned long long>(r.step));
    return r;
  }
  r.summary = writer->finish(*run, ctx);
  out->commit();
  if (ctx.quiet) return r;
  if (cfg.run.settle)
    std::fprintf(stderr, "dem: settling ended at %.4g s (%s), bulk packing fraction %.3f\n",
                 run->settle().end_s, run->settle().reason.c_str(), run->settle().packing_fraction);
  std::fprintf(stderr, "dem: %llu steps, %.4g particle-steps/s; wrote %s\n",
               static_cast<unsigned long long>(r.step),
               static_cast<double>(run->sim().state().size() * r.step) / std::max(run->wall_s(), 1e-9),
               (dir / "summary.json").string().c_str());
  return r;
}

}  // namespace selfcharge::pipeline
