// The overlap tail of a DEM run over every step: how close the largest
// overlap comes to run.overlap_guard_rel, and how often (docs/dem.md, "The
// overlap guard in the charged bed").
//
//   overlap_tail CONFIG.toml OUT.json [agitation_s] [k_scale] [guard_rel]
//
// Runs CONFIG (any config: the paper's charging bed sample_data/dem_charging.toml
// with its charge model on is the case measured) through its settling and
// agitation_s of kicking (default 0.2 s), with both Walton–Braun stiffnesses ×
// k_scale (default 1; k_l/k_u and so the restitution unchanged, the automatic
// dt ∝ 1/sqrt(k_scale)) and the overlap guard at guard_rel (default the
// config's; a wider guard lets the run show the tail beyond the config's
// guard — a trip still ends the run and is recorded).
//
// Recorded during the kicking: the largest overlap of every step (as a
// histogram in 0.5% bins, the number of steps above 15/20/25/30/35/40%, the
// largest with its time), per 1 ms sample the 99.9th percentile and the
// largest overlap (Simulation::overlap_quantile_rel), per 10 ms window the
// largest, q̄ at the end, and the CPU time; for the largest overlap and for
// each 10 ms window's largest above 15%, the pair, its radii and the closest
// distance between a charge domain of one grain and one of the other. One step per advance, so no peak
// is missed. Not a ctest: minutes of CPU with the charge model.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "../study_clock.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/dem/charge.hpp"
#include "selfcharge/dem/run.hpp"
#include "selfcharge/io/json.hpp"

using namespace selfcharge;
using namespace selfcharge::dem;
using selfcharge::studies::cpu_s;

namespace {

double number_arg(const char* s, const char* what) {
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (end == s || *end != '\0' || !std::isfinite(v) || v <= 0)
    throw InputError(std::string(what) + " must be a number > 0, got '" + s + "'");
  return v;
}

// The pair (or floor contact) with the largest overlap now, its radii, and
// the smallest distance between a charge domain of one grain and one of the
// other (both in R̄): where the electrostatics of two deeply overlapping
// grains becomes near-singular (domains at R_d from the centres).
io::Json worst_pair(const Simulation& sim, const std::vector<double>& r_d) {
  const GrainState& s = sim.state();
  const DemConfig& c = sim.config();
  const double Rb = sim.radius_mean_m();
  double best = -1;
  std::uint32_t bi = 0, bj = 0;
  for (const PairContact& pc : sim.contacts()) {
    double rel = 0;
    if (pc.j == kWall) {
      rel = (s.radius_m[pc.i] - s.position_m[pc.i].z) / s.radius_m[pc.i];
    } else {
      const Vec3 d = min_image(s.position_m[pc.j] - s.position_m[pc.i], c.box.lx_m, c.box.ly_m);
      rel = (s.radius_m[pc.i] + s.radius_m[pc.j] - norm(d)) / std::min(s.radius_m[pc.i], s.radius_m[pc.j]);
    }
    if (rel > best) {
      best = rel;
      bi = pc.i;
      bj = pc.j;
    }
  }
  io::Json j;
  if (best < 0) return j;
  j["overlap_rel"] = best;
  j["i"] = bi;
  j["radius_i_over_mean"] = s.radius_m[bi] / Rb;
  if (bj == kWall) {
    j["j"] = "wall";
    return j;
  }
  j["j"] = bj;
  j["radius_j_over_mean"] = s.radius_m[bj] / Rb;
  if (r_d.empty()) return j;
  const Vec3 d = min_image(s.position_m[bj] - s.position_m[bi], c.box.lx_m, c.box.ly_m);
  double dmin = 1e300;
  for (int ka = 0; ka < 6; ++ka)
    for (int kb = 0; kb < 6; ++kb) {
      const Vec3 pa = rotate(s.orientation[bi], domain_axis_body(ka)) * r_d[bi];
      const Vec3 pb = d + rotate(s.orientation[bj], domain_axis_body(kb)) * r_d[bj];
      dmin = std::min(dmin, norm(pb - pa));
    }
  j["closest_domains_over_mean"] = dmin / Rb;
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: overlap_tail CONFIG.toml OUT.json [agitation_s] [k_scale] [guard_rel]\n");
    return 2;
  }
  try {
    DemConfig cfg = load_dem_config(argv[1]);
    const double agitation = argc > 3 ? number_arg(argv[3], "agitation_s") : 0.2;
    const double k_scale = argc > 4 ? number_arg(argv[4], "k_scale") : 1.0;
    if (argc > 5) cfg.run.overlap_guard_rel = number_arg(argv[5], "guard_rel");
    cfg.run.t_end_s = agitation;
    cfg.contact.k_load_N_m *= k_scale;
    cfg.contact.k_unload_N_m *= k_scale;
    std::string err;
    if (!cfg.IsValid(&err)) throw InputError(err);

    const double cpu0 = cpu_s();
    DemRun run(cfg);
    const Simulation& sim = run.sim();
    const double dt = sim.dt_s();
    const auto sample_every = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(1e-3 / dt)));
    const auto window_every = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(1e-2 / dt)));
    constexpr double kBin = 0.005;
    std::vector<double> hist(100, 0.0);  // 0..50%
    const double thresholds[] = {0.15, 0.20, 0.25, 0.30, 0.35, 0.40};
    std::vector<double> above(std::size(thresholds), 0.0);
    io::Json t_ms = io::Json::array(), p999 = t_ms, smax = t_ms, p99 = t_ms, w_t = t_ms, w_max = t_ms;
    double worst = 0, worst_t = 0, settle_worst = 0, window_max = 0, kick_cpu0 = -1;
    std::vector<double> r_d;
    if (run.charging_on()) r_d = domain_radii_m(sim.state(), cfg.charging, sim.radius_mean_m());
    io::Json worst_at;
    // Events: every 10 ms window's worst contact, once above 15%.
    io::Json events = io::Json::array();
    double window_worst = 0;
    io::Json window_worst_pair;
    std::uint64_t kicked_steps = 0;
    double guard_t = -1;
    std::string guard_msg;
    try {
      for (;;) {
        const bool done = run.advance(1, nullptr, nullptr);
        const double ov = sim.stats().max_overlap_rel;
        if (run.phase() == Phase::kSettling) {
          settle_worst = std::max(settle_worst, ov);
        } else {
          if (kick_cpu0 < 0) kick_cpu0 = cpu_s();
          ++kicked_steps;
          hist[std::min(hist.size() - 1, static_cast<std::size_t>(ov / kBin))] += 1;
          for (std::size_t k = 0; k < std::size(thresholds); ++k)
            if (ov > thresholds[k]) above[k] += 1;
          if (ov > worst) {
            worst = ov;
            worst_t = sim.time_s() - run.settle().end_s;
            if (ov > 0.15) worst_at = worst_pair(sim, r_d);
          }
          if (ov > window_worst && ov > 0.15) {
            window_worst = ov;
            window_worst_pair = worst_pair(sim, r_d);
            window_worst_pair["t_s"] = sim.time_s() - run.settle().end_s;
          }
          window_max = std::max(window_max, ov);
          if (kicked_steps % sample_every == 0) {
            t_ms.push_back(sim.time_s() - run.settle().end_s);
            p99.push_back(sim.overlap_quantile_rel(0.99));
            p999.push_back(sim.overlap_quantile_rel(0.999));
            smax.push_back(ov);
          }
          if (kicked_steps % window_every == 0) {
            w_t.push_back(sim.time_s() - run.settle().end_s);
            w_max.push_back(window_max);
            window_max = 0;
            if (!window_worst_pair.is_null()) events.push_back(window_worst_pair);
            window_worst = 0;
            window_worst_pair = io::Json();
          }
        }
        if (done) break;
      }
    } catch (const RuntimeError& e) {
      guard_t = sim.time_s() - run.settle().end_s;
      guard_msg = e.what();
      worst = std::max(worst, sim.stats().max_overlap_rel);
    }
    io::Json j;
    j["config"] = argv[1];
    j["k_scale"] = k_scale;
    j["k_load_N_m"] = cfg.contact.k_load_N_m;
    j["k_unload_N_m"] = cfg.contact.k_unload_N_m;
    j["overlap_guard_rel"] = cfg.run.overlap_guard_rel;
    j["charging"] = run.charging_on();
    j["dt_s"] = dt;
    j["settle_end_s"] = run.settle().end_s;
    j["settle_max_overlap_rel"] = settle_worst;
    j["agitation_s"] = sim.time_s() - run.settle().end_s;
    j["kicked_steps"] = kicked_steps;
    j["max_overlap_rel"] = worst;
    j["max_overlap_t_s"] = worst_t;  // from the end of settling
    j["max_overlap_pair"] = worst_at;
    j["window_events_above_15pct"] = events;
    j["overlap_guard_tripped"] = guard_t >= 0;
    j["overlap_guard_t_s"] = guard_t >= 0 ? io::Json(guard_t) : io::Json(nullptr);
    j["overlap_guard_message"] = guard_msg;
    io::Json ab = io::Json::object();
    for (std::size_t k = 0; k < std::size(thresholds); ++k) {
      char key[16];
      std::snprintf(key, sizeof key, "%.0f%%", 100 * thresholds[k]);
      ab[key] = above[k];
    }
    j["steps_above"] = ab;
    j["histogram_bin_rel"] = kBin;
    j["histogram_steps"] = hist;
    j["samples"] = {{"t_s", t_ms}, {"p99_rel", p99}, {"p999_rel", p999}, {"max_rel", smax}};
    j["windows_10ms"] = {{"t_s", w_t}, {"max_rel", w_max}};
    j["q_bar_final_C"] = run.charging_on() ? mean_abs_grain_charge_C(sim.state()) : 0.0;
    j["cpu_s"] = cpu_s() - cpu0;
    j["cpu_kicked_s"] = kick_cpu0 >= 0 ? cpu_s() - kick_cpu0 : 0.0;
    const std::string tmp = std::string(argv[2]) + ".tmp";
    {
      std::ofstream f(tmp);
      f << j.dump(1) << "\n";
      if (!f) throw RuntimeError("cannot write " + tmp);
    }
    if (std::rename(tmp.c_str(), argv[2]) != 0) throw RuntimeError("cannot rename " + tmp + " to " + argv[2]);
    std::fprintf(stderr,
                 "overlap_tail: k x%g, dt %.3g s, %llu kicked steps, max overlap %.2f%% at %.4f s, "
                 "steps > 20%%: %.0f, > 25%%: %.0f, guard %s, %.0f s CPU (%.0f kicked)\n",
                 k_scale, dt, static_cast<unsigned long long>(kicked_steps), 100 * worst, worst_t,
                 above[1], above[2], guard_t >= 0 ? "TRIPPED" : "ok", j["cpu_s"].get<double>(),
                 j["cpu_kicked_s"].get<double>());
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "overlap_tail: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "overlap_tail: error: %s\n", e.what());
    return 1;
  }
}
