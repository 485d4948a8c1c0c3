// How fast the near_far far cache goes stale in a charged bed, and why
// (docs/charging.md, "The stale far cache"): the RMS relative force error
// against the direct sum of the near zone evaluated every step over a far
// cache refreshed once at step 0, as a function of the cache's age.
//
//   far_staleness CONFIG.toml CHECKPOINT.h5 OUT.json [steps] [variants]
//
// CONFIG and CHECKPOINT are a charging run's (`selfcharge dem` with
// checkpoint_interval_s; the checkpoint must lie before the config's t_end_s).
// From the checkpoint the run's own dynamics (its electrostatics as
// configured) advance `steps` steps (default 256); the states are recorded and
// replayed through separate near_far terms, one per variant:
//   as_run         the states as they are (charges change by neutralisation);
//   frozen_q       every state's charges replaced by the first state's: the
//                  cache ages by motion and by the induced dipoles only;
//   frozen_q_chi0  frozen charges and χe = 0 (no induced dipoles; the direct
//                  sum with χe = 0 too): the cache ages by motion only;
//   frozen_q_rate, frozen_q_chi0_rate
//                  frozen_q, frozen_q_chi0 with far_rate;
//   rate           as_run with electrostatics.far_rate on (the far cache's
//                  first-order time derivative, electrostatics.hpp);
//   held           as_run with far_rate, the near zone too evaluated at step 0
//                  only: the held forces as they age (with the charge and
//                  dipole corrections the term applies between evaluations);
//   held_inner_X   the same with electrostatics.near_inner_rel = X (D̄);
//   every_N        as_run with far_rate, the near zone evaluated every N steps
//                  (held in between);
//   every_N_rate   the same with electrostatics.near_rate (the held forces
//                  applied with their rate from the configuration predicted
//                  N/2 steps ahead).
// Every variant but as_run, frozen_q and frozen_q_chi0 has far_rate on.
// `variants` is a comma list of these (default as_run, frozen_q,
// frozen_q_chi0, rate). Each term refreshes its far cache at step 0 only (far
// interval and displacement limit out of reach, no error checks) and
// evaluates its near zone every step (held and every_N: as named); the error
// is measured at ages 0 (right after the refresh), 8, 16, ..., steps.
// Not a ctest: a direct sum per measurement (~0.7 s).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "../study_clock.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/dem/electrostatics.hpp"
#include "selfcharge/dem/run.hpp"
#include "selfcharge/io/json.hpp"
#include "selfcharge/pipeline/dem.hpp"

using namespace selfcharge;
using namespace selfcharge::dem;
using selfcharge::studies::cpu_s;

namespace {

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string w; std::getline(in, w, ',');) out.push_back(w);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: far_staleness CONFIG.toml CHECKPOINT.h5 OUT.json [steps] [variants]\n");
    return 2;
  }
  try {
    const DemConfig cfg = load_dem_config(argv[1]);
    const RunCheckpoint cp = pipeline::read_checkpoint(argv[2], cfg);
    const int steps = argc > 4 ? std::atoi(argv[4]) : 256;
    if (steps < 8) throw InputError("steps must be >= 8");
    const std::vector<std::string> variants =
        split(argc > 5 ? argv[5] : "as_run,frozen_q,frozen_q_chi0,rate");
    auto run = DemRun::from_checkpoint(cfg, cp);
    std::vector<GrainState> states;
    const std::uint64_t step0 = cp.step;
    const double t0 = cp.time_s, dt = run->sim().dt_s();
    double c0 = cpu_s();
    for (int k = 0; k <= steps; ++k) {
      states.push_back(run->sim().state());
      if (k < steps) run->advance(1, nullptr, nullptr);
    }
    std::fprintf(stderr, "far_staleness: %d steps recorded in %.1f s CPU\n", steps, cpu_s() - c0);
    const double rbar = run->sim().radius_mean_m();
    io::Json out;
    out["config"] = std::string(argv[1]);
    out["checkpoint_time_s"] = t0;
    out["dt_s"] = dt;
    io::Json res = io::Json::object();
    for (const std::string& v : variants) {
      const bool held = v == "held" || v.rfind("held_inner_", 0) == 0;
      const bool every = v.rfind("every_", 0) == 0;
      const int every_n = every ? std::atoi(v.c_str() + 6) : 0;
      if (every && every_n < 2) throw InputError("variant '" + v + "': N must be >= 2");
      // frozen_q[_chi0][_rate]
      const bool frozen = v.rfind("frozen_q", 0) == 0;
      const std::string fsuffix = frozen ? v.substr(8) : "";
      const bool chi0 = fsuffix.rfind("_chi0", 0) == 0;
      const bool frozen_rate = fsuffix == "_rate" || fsuffix == "_chi0_rate";
      if (frozen && !(fsuffix.empty() || fsuffix == "_chi0" || frozen_rate))
        throw InputError("unknown variant '" + v + "'");
      if (v != "as_run" && v != "rate" && !frozen && !held && !every)
        throw InputError("unknown variant '" + v + "'");
      DemConfig c = cfg;
      ElectrostaticsOptions& e = c.electrostatics;
      e.method = ElectrostaticsMethod::kNearFar;
      e.far_interval_steps = e.max_far_interval_steps = 1 << 30;
      e.near_interval_steps = held ? 1 << 30 : (every ? every_n : 1);
      e.near_rate = every && v.size() > 5 && v.compare(v.size() - 5, 5, "_rate") == 0;
      e.near_inner_rel = v.rfind("held_inner_", 0) == 0 ? std::atof(v.c_str() + 11) : 0.0;
      e.far_max_displacement_rel = 1e9;
      e.error_check_interval_s = 1e9;
      e.error_check_charge_factor = 0;
      e.far_rate = v == "rate" || frozen_rate || held || every;
      if (chi0) c.charging.chi_e = 0;
      const ElectrostaticsModel model = make_electrostatics_model(c, states.front(), rbar);
      ElectrostaticsTerm term(c, model, rbar, dt);
      io::Json age = io::Json::array(), err = io::Json::array();
      c0 = cpu_s();
      double term_cpu = 0;
      for (int k = 0; k <= steps; ++k) {
        GrainState s = states[static_cast<std::size_t>(k)];
        if (frozen) s.charges_C = states.front().charges_C;
        std::vector<Vec3> f(s.size()), t(s.size());
        const double a = cpu_s();
        term.add_forces_at_step(s, step0 + static_cast<std::uint64_t>(k), t0 + k * dt, f, t);
        term_cpu += cpu_s() - a;
        if (k % 8 == 0) {
          const ElectrostaticsResult ref = evaluate_direct(s, model);
          age.push_back(k);
          err.push_back(rms_relative_error(f, ref.force_N));
          std::fprintf(stderr, "  %-14s age %4d  error %.3e\n", v.c_str(), k, err.back().get<double>());
        }
      }
      io::Json r;
      r["age_steps"] = age;
      r["rms_rel_force_error"] = err;
      r["term_cpu_s"] = term_cpu;
      r["refreshes"] = term.refreshes();
      res[v] = r;
    }
    out["variants"] = res;
    io::write_json(argv[3], out);
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "far_staleness: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "far_staleness: %s\n", e.what());
    return 1;
  }
}
