// A window of a charging run continued from its checkpoint with other
// electrostatics options, for side-by-side cost and error of those options
// on the same saturated bed (docs/charging.md, "The stale far cache").
//
//   charging_window CONFIG.toml CHECKPOINT.h5 OUT.json STEPS [key=value ...]
//
// CONFIG and CHECKPOINT are a charging run's (the checkpoint must lie before
// the config's t_end_s). keys: the [electrostatics] options far_rate (0/1),
// far_interval_steps, near_interval_steps, max_far_interval_steps,
// far_max_displacement_rel, tolerance, error_check_interval_s,
// adapt_intervals_apart (0/1), far_widen_rel, far_rate_theta_rel,
// far_dipole_theta_rel, far_theta, far_image_flips (0/1), near_inner_rel, near_extrapolate (0/1),
// near_rate (0/1), near_cutoff_rel (from the next
// refresh on); reset_intervals=1 (start from the options' intervals instead of the
// checkpoint's adapted ones) and no_checks=1 (no error measurements in the
// window: fixed intervals, for the cost alone); zero_charges=1 (every charge
// set to zero: the mechanics and the charge model's bookkeeping without the
// electrostatics, the floor under any of its options); check_now=1 (an error
// measurement at the window's first refresh, then as the run schedules
// them); parallel_min_grains
// ([execution]: 0 runs the mechanics' loops on the threads too). The run's own adaptation and error
// measurements go on as in `selfcharge dem`; reported: CPU and wall time of
// the window, steps, refreshes, the term's measurements in the window
// (every row of its check history) and q̄ at both ends. Unlike a resume of
// `selfcharge dem` (which must keep the config), the options may differ from
// the checkpoint's run: the window is a measurement, not a continuation.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "../study_clock.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/dem/electrostatics.hpp"
#include "selfcharge/dem/run.hpp"
#include "selfcharge/io/json.hpp"
#include "selfcharge/pipeline/dem.hpp"

using namespace selfcharge;
using namespace selfcharge::dem;
using selfcharge::studies::cpu_s;
using selfcharge::studies::wall_s;

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: charging_window CONFIG.toml CHECKPOINT.h5 OUT.json STEPS [key=value ...]\n");
    return 2;
  }
  try {
    const DemConfig base = load_dem_config(argv[1]);
    RunCheckpoint cp = pipeline::read_checkpoint(argv[2], base);
    const long steps = std::atol(argv[4]);
    if (steps < 1) throw InputError("STEPS must be >= 1");
    DemConfig cfg = base;
    ElectrostaticsOptions& e = cfg.electrostatics;
    bool reset = false, no_checks = false, zero_charges = false, check_now = false;
    io::Json opts = io::Json::object();
    for (int a = 5; a < argc; ++a) {
      const std::string kv = argv[a];
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw InputError("expected key=value, got '" + kv + "'");
      const std::string k = kv.substr(0, eq);
      const double v = std::atof(kv.c_str() + eq + 1);
      opts[k] = v;
      if (k == "far_rate") e.far_rate = v != 0;
      else if (k == "far_interval_steps") e.far_interval_steps = static_cast<int>(v);
      else if (k == "near_interval_steps") e.near_interval_steps = static_cast<int>(v);
      else if (k == "max_far_interval_steps") e.max_far_interval_steps = static_cast<int>(v);
      else if (k == "far_max_displacement_rel") e.far_max_displacement_rel = v;
      else if (k == "tolerance") e.tolerance = v;
      else if (k == "error_check_interval_s") e.error_check_interval_s = v;
      else if (k == "adapt_intervals_apart") e.adapt_intervals_apart = v != 0;
      else if (k == "far_widen_rel") e.far_widen_rel = v;
      else if (k == "far_rate_theta_rel") e.far_rate_theta_rel = v;
      else if (k == "far_dipole_theta_rel") e.far_dipole_theta_rel = v;
      else if (k == "near_inner_rel") e.near_inner_rel = v;
      else if (k == "far_theta") e.far_theta = v;
      else if (k == "far_image_flips") e.far_image_flips = v != 0;
      else if (k == "near_extrapolate") e.near_extrapolate = v != 0;
      else if (k == "near_rate") e.near_rate = v != 0;
      else if (k == "near_cutoff_rel") e.near_cutoff_rel = v;
      else if (k == "reset_intervals") reset = v != 0;
      else if (k == "no_checks") no_checks = v != 0;
      else if (k == "zero_charges") zero_charges = v != 0;
      else if (k == "check_now") check_now = v != 0;
      else if (k == "parallel_min_grains") cfg.execution.parallel_min_grains = static_cast<int>(v);
      else throw InputError("unknown key '" + k + "'");
    }
    std::string why;
    if (!cfg.IsValid(&why)) throw InputError(why);
    ElectrostaticsState& es = cp.charge_state.electrostatics;
    if (opts.contains("near_cutoff_rel"))  // the next refresh rebuilds the near list with it
      es.near_cutoff_m *= e.near_cutoff_rel / base.electrostatics.near_cutoff_rel;
    if (reset) {
      es.interval_steps = e.far_interval_steps;
      es.near_interval_steps = std::min(e.near_interval_steps, e.far_interval_steps);
    }
    if (no_checks) {
      // Fixed intervals, no direct sums in the window: for the cost alone.
      es.next_check_step = ~std::uint64_t{0};
      e.error_check_charge_factor = 0;
    }
    if (check_now) es.next_check_step = cp.step;  // measure at the window's first refresh
    if (zero_charges) {  // the mechanics and the charge model's bookkeeping alone (the term skips a chargeless scene)
      for (auto& q : cp.grains.charges_C) q.fill(0.0);
      // and no induced dipoles left over to make induced charges at first touches
      std::fill(es.dipole_Cm.begin(), es.dipole_Cm.end(), 0.0);
    }
    const std::size_t rows0 = es.checks.size() / kCheckColumns;
    auto run = DemRun::from_checkpoint(cfg, cp);
    const double q0 = run->current_sample().q_bar_C;
    const double c0 = cpu_s(), w0 = wall_s();
    const std::int64_t r0 = run->charging().electrostatics->refreshes();
    const auto tm0 = run->charging().electrostatics->timings();
    run->advance(static_cast<std::uint64_t>(steps), nullptr, nullptr);
    const double cpu = cpu_s() - c0, wall = wall_s() - w0;
    const ElectrostaticsTerm& term = *run->charging().electrostatics;
    io::Json out;
    out["config"] = std::string(argv[1]);
    out["checkpoint_time_s"] = cp.time_s;
    out["options"] = opts;
    out["threads"] = omp_get_max_threads();
    out["steps"] = steps;
    out["cpu_s"] = cpu;
    out["wall_s"] = wall;
    out["wall_ms_per_step"] = 1e3 * wall / static_cast<double>(steps);
    out["refreshes"] = term.refreshes() - r0;
    {
      const auto& tm = term.timings();
      out["time_s"] = {{"refresh", tm.refresh_s - tm0.refresh_s}, {"check", tm.check_s - tm0.check_s},
                       {"near", tm.near_s - tm0.near_s}, {"charge_updates", tm.charge_updates_s - tm0.charge_updates_s},
                       {"apply", tm.apply_s - tm0.apply_s},
                       {"image_flips", tm.image_flips_s - tm0.image_flips_s}};
      out["near_evaluations"] = tm.near_evaluations - tm0.near_evaluations;
      out["charge_update_calls"] = tm.charge_update_calls - tm0.charge_update_calls;
    }
    out["q_bar_start_pC"] = 1e12 * q0;
    out["q_bar_end_pC"] = 1e12 * run->current_sample().q_bar_C;
    out["max_overlap_rel_end"] = run->current_sample().max_overlap_rel;
    io::Json rows = io::Json::array();
    const auto h = term.check_history();
    for (std::size_t r = rows0; r < h.size() / kCheckColumns; ++r) {
      const double* c = &h[r * kCheckColumns];
      rows.push_back({{"t_s", c[kCheckTime]}, {"before", c[kCheckBefore]}, {"after", c[kCheckAfter]},
                      {"before_fresh_near", c[kCheckBeforeFreshNear]}, {"before_held", c[kCheckBeforeHeld]},
                      {"far_interval", c[kCheckFarInterval]}, {"near_interval", c[kCheckNearInterval]}});
      std::fprintf(stderr, "  t %.4f s  before %.2e (far %.2e, held %.2e)  after %.2e  -> %g / %g\n", c[kCheckTime],
                   c[kCheckBefore], c[kCheckBeforeFreshNear], c[kCheckBeforeHeld], c[kCheckAfter],
                   c[kCheckFarInterval], c[kCheckNearInterval]);
    }
    out["checks"] = rows;
    std::fprintf(stderr, "charging_window: %ld steps, %.1f s wall (%.2f ms/step), %.1f s CPU, %lld refreshes\n",
                 steps, wall, 1e3 * wall / static_cast<double>(steps), cpu,
                 static_cast<long long>(term.refreshes() - r0));
    io::write_json(argv[3], out);
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "charging_window: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "charging_window: %s\n", e.what());
    return 1;
  }
}
