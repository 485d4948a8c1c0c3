// The sweep job (sweep.hpp): prepare DIR, run this process's share of the
// pending points, merge. Per-point work is the normal turing/dem job.
#include "selfcharge/pipeline/sweep.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "sweep_mpi.hpp"
#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"
#include "selfcharge/core/interrupt.hpp"
#include "selfcharge/core/progress.hpp"
#include "selfcharge/pipeline/dem.hpp"

namespace selfcharge::pipeline {

namespace fs = std::filesystem;

bool SweepOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (output.out_dir.empty()) return fail("{out_dir} is empty");
  if (shard_count < 1) return fail("{shard} count must be >= 1 (got " + std::to_string(shard_count) + ")");
  if (shard_index < 0 || shard_index >= shard_count)
    return fail("{shard} index must be in [0, " + std::to_string(shard_count) + ") (got " +
                std::to_string(shard_index) + ")");
  if (threads < 0) return fail("{threads} must be >= 0");
  if (merge_only && (max_points || point_max_steps))
    return fail("{merge_only} runs no point; it does not take {max_points} or {point_max_steps}");
  if (merge_only && !points_from.empty())
    return fail("{merge_only} merges the points already in {out_dir}; run without it to take {points_from}");
  if (!points_from.empty() && !std::filesystem::is_directory(points_from))
    return fail("{points_from} " + points_from.string() + " is not a directory");
  return true;
}

std::string sweep_point_name(std::size_t index) {
  char b[16];
  std::snprintf(b, sizeof b, "p%05zu", index);
  return b;
}

namespace {

std::string fingerprint(const SweepConfig& c) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const std::string& s) {
    for (unsigned char ch : s) {
      h ^= ch;
      h *= 1099511628211ull;
    }
  };
  mix(to_string(c.simulator));
  mix(c.canonical_text);
  // A referenced DEM config counts as written: its points' checkpoints are
  // keyed by its text.
  if (c.simulator == SweepSimulator::kDem) mix(c.dem.source_text);
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

fs::path point_dir(const fs::path& dir, std::size_t i) { return dir / "points" / sweep_point_name(i); }
bool point_done(const fs::path& dir, std::size_t i) { return fs::exists(point_dir(dir, i) / "summary.json"); }

std::uint64_t point_seed(const SweepConfig& c, std::size_t i) { return c.seed + c.seed_stride * i; }

fs::path shared_bed_path(const fs::path& dir) { return dir / "settled" / "bed.h5"; }

// Rank 0: the sweep's settled bed, made once (a rerun finds it). Its seed,
// settling and cost go to DIR/settled/settled.json.
void ensure_shared_bed(const SweepConfig& c, const SweepOptions& o) {
  const fs::path path = shared_bed_path(o.output.out_dir);
  if (fs::exists(path)) return;
  fs::create_directories(path.parent_path());
  dem::DemConfig cfg = c.dem;
  cfg.run.seed = c.seed;
  const auto t0 = std::chrono::steady_clock::now();
  const dem::RunCheckpoint cp = settle_bed(cfg, path);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  io::write_json(path.parent_path() / "settled.json",
                 io::Json{{"seed", c.seed},
                          {"grains", cp.grains.size()},
                          {"settle_end_s", cp.settle.end_s},
                          {"settle_end_step", cp.settle.end_step},
                          {"settle_reason", cp.settle.reason},
                          {"packing_fraction", cp.settle.packing_fraction},
                          {"wall_s", wall},
                          {"note", "every point starts kicking from this bed and draws its initial charges with "
                                   "its own seed (seed + seed_stride * point)"}});
}

// Rank 0: check DIR against this config, clear it with force, record the config.
void prepare_dir(const SweepConfig& c, const SweepOptions& o) {
  const fs::path dir = o.output.out_dir;
  const fs::path record = dir / "sweep.json";
  const std::string fp = fingerprint(c);
  std::error_code ec;
  if (fs::exists(record)) {
    const io::Json old = io::read_json(record);
    if (old.value("fingerprint", "") != fp) {
      if (!o.output.force)
        throw InputError("{out_dir} " + dir.string() +
                         " holds a sweep of another config; give a new {out_dir}, or {force} to discard it");
      for (const char* name : {"points", "rate_map.h5", "rate_map.png", "rate_map.gp", "summary.json"})
        fs::remove_all(dir / name, ec);
    }
  } else if (fs::exists(dir / "summary.json") && !o.output.force) {
    throw InputError("{out_dir} " + dir.string() + " holds another output (summary.json, no sweep.json); give a new {out_dir} or {force}");
  }
  fs::create_directories(dir / "points", ec);
  if (ec) throw InputError("{out_dir} " + dir.string() + " cannot be created: " + ec.message());
  remove_stale_temporaries(dir);  // of a sweep killed while it merged
  io::Json j;
  j["simulator"] = to_string(c.simulator);
  j["fingerprint"] = fp;
  j["points"] = c.points();
  j["parameters"] = {c.x.name, c.y.name};
  j[c.x.name] = c.x.values;
  j[c.y.name] = c.y.values;
  j["config"] = c.source_text;
  if (c.simulator == SweepSimulator::kDem) {
    j["dem_config_source"] = c.dem_source;
    j["dem_config"] = c.dem.source_text;
  }
  io::write_json(record, j);
}

}  // namespace

// The bed or model a map's rates come from, in words (the report quotes it).
std::string sweep_bed_text(const SweepConfig& c) {
  char b[768];
  if (c.simulator == SweepSimulator::kTuring) {
    std::snprintf(b, sizeof b,
                  "linear reaction-diffusion model (paper Eq. 4), Dp = %g, Dc = %g, grid %dx%dx%d, dx = %s, "
                  "exact solver, t_end = %g model time units",
                  c.turing.parameters.Dp, c.turing.parameters.Dc, c.turing.grid.nx, c.turing.grid.ny,
                  c.turing.grid.nz,
                  c.turing.grid.dx == 0
                      ? ("resolved (" + format_number(c.turing.cells_per_wavelength) +
                         " cells per fastest wavelength at every point)").c_str()
                      : format_number(c.turing.grid.dx).c_str(),
                  c.turing.run.t_end);
    return b;
  }
  const auto& d = c.dem;
  const double g = std::sqrt(d.run.gravity_m_s2.x * d.run.gravity_m_s2.x + d.run.gravity_m_s2.y * d.run.gravity_m_s2.y +
                             d.run.gravity_m_s2.z * d.run.gravity_m_s2.z);
  if (!d.grains.empty())
    std::snprintf(b, sizeof b, "DEM explicit scene of %zu grains, |g| = %g m/s^2, t_end = %g s (config %s)",
                  d.grains.size(), g, d.run.t_end_s, c.dem_source.c_str());
  else {
    const std::string kick = d.run.kick_speed_m_s > 0 ? format_number(d.run.kick_speed_m_s) + " m/s"
                                                      : format_number(d.run.kick_factor) + " sqrt(2 g R)";
    const std::string box = d.box.reading == dem::BoxReading::kExplicit
                                ? format_number(d.box.lx_m * 1e3) + " x " + format_number(d.box.ly_m * 1e3) + " mm"
                                : std::string("reading ") + dem::to_string(d.box.reading);
    const dem::ChargingOptions& ch = d.charging;
    const std::string touch =
        ch.first_touch == dem::FirstTouchRule::kGap
            ? "gap " + format_number(ch.separation_gap_rel) + " R"
            : ch.first_touch == dem::FirstTouchRule::kTimeApart
                  ? "time apart " + format_number(ch.separation_time_s) + " s"
                  : "once per encounter (" + format_number(ch.encounter_gap_D) + " D)";
    std::snprintf(b, sizeof b,
                  "DEM bed of %d grains, mean radius %g mm (sd %g%%), density %g kg/m^3, box %s, "
                  "|g| = %g m/s^2, kick %s, first touch %s, t_end = %g s (config %s)",
                  d.bed.grains, d.bed.radius_mean_m * 1e3, d.bed.radius_sd_rel * 100, d.bed.density_kg_m3,
                  box.c_str(), g, kick.c_str(), touch.c_str(), d.run.t_end_s, c.dem_source.c_str());
  }
  return b;
}

namespace {

void run_turing_point(const SweepConfig& c, std::size_t i, std::size_t ix, std::size_t iy, const fs::path& pdir) {
  TuringOptions o = c.turing;
  o.parameters.A = c.x.values[ix];
  o.parameters.B = c.x.values[ix] - c.y.values[iy];
  o.seed = point_seed(c, i);
  o.output = {pdir, true};
  o.map = false;
  o.scan_n = 0;  // no wavelength scan per point
  o.solver = TuringSolver::kExact;
  if (o.parameters.B < 0) {
    // Outside the model (B is a rate >= 0): a finished point without a rate,
    // as the turing --map file marks it.
    fs::create_directories(pdir);
    io::write_json(pdir / "summary.json",
                   io::Json{{"status", "outside the model: B = A - (A - B) < 0"},
                            {"parameters", {{"A", o.parameters.A}, {"B", o.parameters.B}}},
                            {"rate_fit_log10_per_unit", nullptr},
                            {"rate_dispersion_ln_per_unit", nullptr},
                            {"onset", nullptr}});
    return;
  }
  JobContext ctx;
  ctx.quiet = true;
  ctx.command_line = "selfcharge sweep turing (point " + sweep_point_name(i) + ")";
  run_turing(o, ctx);
}

// false: stopped by point_max_steps (its checkpoint continues it).
bool run_dem_point(const SweepConfig& c, const SweepOptions& so, std::size_t i, std::size_t ix, std::size_t iy,
                   const fs::path& pdir) {
  dem::DemConfig cfg = c.dem;
  cfg.charging.chi_e = c.x.values[ix];
  cfg.charging.eta = c.y.values[iy];
  cfg.run.seed = point_seed(c, i);
  // The checkpoint's fingerprint is of the text: make it the point's own.
  char tag[160];
  std::snprintf(tag, sizeof tag, "\n# selfcharge sweep point %s: chi_e = %.17g, eta = %.17g, seed = %llu\n",
                sweep_point_name(i).c_str(), cfg.charging.chi_e, cfg.charging.eta,
                static_cast<unsigned long long>(cfg.run.seed));
  cfg.source_text += tag;
  if (c.shared_bed()) {
    // The shared settled bed: the sweep's seed makes the bed (radii, drop)
    // as it settled; the point's seed draws its initial charges.
    cfg.run.seed = c.seed;
    cfg.charging.initial_charge_seed = point_seed(c, i);
  }
  if (cfg.charging.eta == 0.0) {
    // Neutralisation (Eq. 2, scaled by eta) is the only way a charge
    // changes: at eta = 0 q_bar keeps its value at the first kick exactly,
    // so the point's rate is 0 without a run (ChargeModel.EtaZeroChangesNoChargeInAKickedBed).
    fs::create_directories(pdir);
    io::write_json(pdir / "summary.json",
                   io::Json{{"status", "not run: at eta = 0 no charge can change, so q_bar is constant exactly"},
                            {"charging", {{"chi_e", cfg.charging.chi_e}, {"eta", cfg.charging.eta}}},
                            {"rate_log10_per_s", 0.0},
                            {"rate_log10_stderr_per_s", 0.0},
                            {"rate_ln_per_s", 0.0},
                            {"stopped_because", "eta = 0: not run"}});
    return true;
  }
  DemOptions d;
  d.output = {pdir, true};
  d.resume = dem_resumable(pdir);  // else (nothing, or a run killed while finishing) from the start
  d.max_steps = so.point_max_steps;
  d.threads = so.threads;
  if (c.shared_bed()) d.settled_bed = shared_bed_path(so.output.out_dir);
  JobContext ctx;
  ctx.quiet = true;
  ctx.command_line = "selfcharge sweep dem (point " + sweep_point_name(i) + ")";
  return run_dem(cfg, d, ctx).finished;
}

// Stage 1 (rank 0 decides, every rank learns): DIR checked and recorded,
// this shard's pending points listed. A failure on rank 0 is every rank's
// failure (its message is broadcast, so all ranks exit with the same code).
struct Plan {
  std::vector<std::uint64_t> pending;
  std::size_t skipped = 0;
  std::size_t taken = 0;  // of skipped: copied from points_from now
};

// Rank 0: the finished points of o.points_from (a sweep directory of the
// same config) that DIR lacks, copied in (summary.json, written atomically).
// Their results are taken as they are: a point's record is its summary.
std::size_t take_points(const SweepConfig& c, const SweepOptions& o) {
  const fs::path from = o.points_from;
  const fs::path record = from / "sweep.json";
  if (!fs::exists(record))
    throw InputError("{points_from} " + from.string() + " holds no sweep (no sweep.json)");
  if (io::read_json(record).value("fingerprint", "") != fingerprint(c))
    throw InputError("{points_from} " + from.string() +
                     " holds points of another sweep config (its sweep.json fingerprint differs)");
  std::size_t taken = 0;
  for (std::size_t i = 0; i < c.points(); ++i) {
    if (i % static_cast<std::size_t>(o.shard_count) != static_cast<std::size_t>(o.shard_index)) continue;
    const fs::path src = point_dir(from, i) / "summary.json";
    if (point_done(o.output.out_dir, i) || !fs::exists(src)) continue;
    const fs::path pdir = point_dir(o.output.out_dir, i);
    fs::create_directories(pdir);
    // A half-run point of this DIR is replaced by the finished one.
    remove_dem_continuation(pdir);
    io::write_json(pdir / "summary.json", io::read_json(src));
    ++taken;
  }
  return taken;
}

Plan plan_sweep(const SweepConfig& c, const SweepOptions& o, const SweepComm& comm) {
  const fs::path dir = o.output.out_dir;
  Plan plan;
  std::string failure;
  if (comm.rank() == 0) {
    try {
      if (o.merge_only) {
        if (!fs::exists(dir / "sweep.json"))
          throw InputError("{merge_only}: " + dir.string() + " holds no sweep (no sweep.json)");
        if (io::read_json(dir / "sweep.json").value("fingerprint", "") != fingerprint(c))
          throw InputError("{merge_only}: " + dir.string() + " holds a sweep of another config");
      } else {
        prepare_dir(c, o);
        if (!o.points_from.empty()) plan.taken = take_points(c, o);
        if (c.shared_bed()) ensure_shared_bed(c, o);
        for (std::size_t i = 0; i < c.points(); ++i)
          if (i % static_cast<std::size_t>(o.shard_count) == static_cast<std::size_t>(o.shard_index)) {
            if (point_done(dir, i)) ++plan.skipped;
            else plan.pending.push_back(i);
          }
      }
    } catch (const InputError& e) {
      failure = "I" + e.marked();
    } catch (const std::exception& e) {
      failure = "R" + std::string(e.what());
    }
  }
  comm.broadcast(failure);
  if (!failure.empty()) {
    if (failure[0] == 'I') throw InputError(failure.substr(1));
    throw RuntimeError(failure.substr(1));
  }
  comm.broadcast(plan.pending);
  std::vector<std::uint64_t> skipped{plan.skipped};
  comm.broadcast(skipped);
  plan.skipped = skipped[0];
  std::vector<std::uint64_t> taken{plan.taken};
  comm.broadcast(taken);
  plan.taken = taken[0];
  return plan;
}

// Stage 2: this rank's share of the pending points (pending[r], pending[r + R], …).
struct Tally {
  std::size_t computed = 0, errors = 0, interrupted = 0;
  std::string first_error;
};

Tally run_points(const SweepConfig& c, const SweepOptions& o, const Plan& plan, const SweepComm& comm, bool talk,
                 bool quiet) {
  const fs::path dir = o.output.out_dir;
  Tally t;
  // Whole-sweep progress on rank 0: points of this shard finished on disk.
  Progress progress("sweep", plan.pending.size(), "points", !talk, 5.0);
  auto update = [&] {
    if (!talk) return;
    std::size_t now = 0;
    for (std::size_t p : plan.pending) now += point_done(dir, p);
    progress.update(now);
  };
  std::uint64_t budget = o.max_points;
  for (std::size_t k = static_cast<std::size_t>(comm.rank()); k < plan.pending.size();
       k += static_cast<std::size_t>(comm.size())) {
    if (o.max_points && budget == 0) break;
    const std::size_t i = plan.pending[k];
    // SIGINT/SIGTERM (core/interrupt.hpp): finished points stay, the map is
    // not merged, a rerun continues with the missing ones.
    throw_if_interrupted("before point " + sweep_point_name(i) + "; finished points are kept in " +
                         (dir / "points").string() + ": run the sweep again to continue");
    const std::size_t ix = i % c.x.values.size(), iy = i / c.x.values.size();
    const fs::path pdir = point_dir(dir, i);
    const fs::path errfile = dir / "points" / (sweep_point_name(i) + ".error.txt");
    try {
      bool finished = true;
      if (c.simulator == SweepSimulator::kTuring) run_turing_point(c, i, ix, iy, pdir);
      else finished = run_dem_point(c, o, i, ix, iy, pdir);
      if (finished) {
        ++t.computed;
        std::error_code ec;
        fs::remove(errfile, ec);
      } else {
        ++t.interrupted;
      }
    } catch (const std::exception& e) {
      // An interrupted point is no failed point: it stops the sweep (a DEM
      // point keeps its checkpoint, a Turing point is redone on the rerun).
      throw_if_interrupted("during point " + sweep_point_name(i) + "; finished points are kept in " +
                           (dir / "points").string() + ": run the sweep again to continue");
      // A failed point does not stop the sweep; its message stays beside it
      // and a rerun retries it.
      ++t.errors;
      if (t.first_error.empty()) t.first_error = sweep_point_name(i) + ": " + e.what();
      write_text_atomic(errfile, std::string(e.what()) + "\n");
      if (!quiet)
        std::fprintf(stderr, "sweep: point %s (%s = %g, %s = %g) failed: %s\n", sweep_point_name(i).c_str(),
                     c.x.name.c_str(), c.x.values[ix], c.y.name.c_str(), c.y.values[iy], e.what());
    }
    if (budget) --budget;
    update();
  }
  update();
  if (talk) progress.finish();
  return t;
}

}  // namespace

SweepResult run_sweep(const SweepOptions& o, const JobContext& ctx) {
  std::string err;
  if (!o.IsValid(&err)) throw InputError(err);
  const SweepConfig c = load_sweep_config(o.config, o.simulator);
  const auto start = std::chrono::steady_clock::now();
  SweepComm comm;
  SweepResult r;
  r.rank = comm.rank();
  r.ranks = comm.size();
  r.points = c.points();
  const fs::path dir = o.output.out_dir;
  // A failed sweep that created DIR and finished no point leaves nothing (a
  // single process only: shards and ranks may be writing beside it).
  struct RemoveIfEmpty {
    fs::path dir;
    bool armed = false;
    ~RemoveIfEmpty() {
      if (!armed) return;
      std::error_code ec;
      for (fs::directory_iterator it(dir / "points", ec), end; !ec && it != end; it.increment(ec))
        if (fs::exists(it->path() / "summary.json") || fs::exists(it->path() / "checkpoint.h5")) return;
      fs::remove_all(dir, ec);
    }
  } cleanup{dir, !fs::exists(dir) && comm.size() == 1 && o.shard_count == 1};
  const Plan plan = plan_sweep(c, o, comm);
  r.skipped = plan.skipped;
  const bool talk = !ctx.quiet && comm.rank() == 0;
  if (talk && plan.taken > 0)
    std::fprintf(stderr, "sweep: %zu finished point%s taken from %s\n", plan.taken, plan.taken == 1 ? "" : "s",
                 o.points_from.string().c_str());
  if (talk && !o.merge_only)
    std::fprintf(stderr, "sweep %s: %zu points (%s x %s), shard %d/%d: %zu finished before, %zu to run on %d rank%s\n",
                 to_string(c.simulator), c.points(), c.x.name.c_str(), c.y.name.c_str(), o.shard_index, o.shard_count,
                 r.skipped, plan.pending.size(), comm.size(), comm.size() == 1 ? "" : "s");
  const Tally t = run_points(c, o, plan, comm, talk, ctx.quiet);
  const std::uint64_t total_errors = comm.sum(t.errors);
  r.computed = static_cast<std::size_t>(comm.sum(t.computed));
  comm.barrier();
  // Stage 3: rank 0 merges every finished point on disk.
  if (comm.rank() == 0) {
    r.summary = merge_sweep(c, dir, ctx);
    r.summary["computed_now"] = r.computed;
    r.summary["ranks"] = comm.size();
    r.summary["shard"] = {o.shard_index, o.shard_count};
    r.summary["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    io::write_json(dir / "summary.json", r.summary);
    r.points_done = r.summary["points_done"].get<std::size_t>();
    r.merged = true;
    if (talk)
      std::fprintf(stderr, "sweep: %zu of %zu points finished; wrote %s\n", r.points_done, r.points,
                   (dir / "rate_map.h5").string().c_str());
  }
  comm.barrier();
  cleanup.armed = cleanup.armed && total_errors > 0;  // a sweep that ran is kept
  if (total_errors > 0)
    throw RuntimeError("sweep: " + std::to_string(total_errors) + " point(s) failed (" +
                       (t.first_error.empty() ? "on another rank" : t.first_error) +
                       "); their messages are in DIR/points/*.error.txt and a rerun retries them");
  return r;
}

}  // namespace selfcharge::pipeline
