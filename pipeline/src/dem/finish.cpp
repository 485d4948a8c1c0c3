// The end of a dem job (output.hpp): the static datasets, the analysis of a
// charging run, dem.h5 renamed from the stream, the XDMF index, the plots
// and summary.json.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "h5_layout.hpp"
#include "output.hpp"
#include "plots.hpp"
#include "selfcharge/analysis/charging.hpp"
#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/io/h5.hpp"
#include "summary.hpp"
#include "xdmf.hpp"

namespace selfcharge::pipeline {

using dem::GrainState;
using dem::Simulation;

namespace {
// The electrostatics' measurements against the direct sum, one row each,
// as columns over a time scale (opens as one xarray Dataset).
void write_error_checks(io::H5Writer& w, std::span<const double> rows) {
  constexpr std::size_t C = dem::kCheckColumns;
  const std::size_t m = rows.size() / C;
  if (m == 0) return;
  auto col = [&](std::size_t k) {
    std::vector<double> v(m);
    for (std::size_t r = 0; r < m; ++r) v[r] = rows[r * C + k];
    return v;
  };
  const std::string G = "/electrostatics_checks";
  w.create_group(G);
  struct Col {
    const char* name;
    std::size_t k;
    const char* units;
    const char* long_name;
  };
  const Col cols[] = {
      {"time_s", dem::kCheckTime, "s", "time of the measurement (at a far refresh)"},
      {"step", dem::kCheckStep, "1", "simulation step"},
      {"error_before_refresh", dem::kCheckBefore, "1", "RMS relative force error against the direct sum, stalest forces"},
      {"error_after_refresh", dem::kCheckAfter, "1",
       "RMS relative force error against the direct sum, right after the refresh"},
      {"error_before_refresh_fresh_near", dem::kCheckBeforeFreshNear, "1",
       "the same, near zone evaluated now over the stale far cache"},
      {"error_before_refresh_held", dem::kCheckBeforeHeld, "1", "the same, the held (extrapolated) near-zone forces"},
      {"far_interval_steps", dem::kCheckFarInterval, "1", "far-refresh interval after the measurement"},
      {"near_interval_steps", dem::kCheckNearInterval, "1", "near-zone interval after the measurement"},
      {"near_cutoff_m", dem::kCheckNearCutoff, "m", "near-zone radius after the measurement"},
      {"sum_abs_charge_C", dem::kCheckSumAbsCharge, "C", "sum of |domain charge| over the bed"},
  };
  for (const auto& c : cols) {
    const auto v = col(c.k);
    w.write(G + "/" + c.name, std::span<const double>(v), {m}, {c.units, c.long_name});
  }
  for (const auto& c : cols)
    if (std::string(c.name) != "time_s") w.attach_scale(G + "/" + c.name, 0, G + "/time_s");
}
}  // namespace

io::Json DemOutput::finish(const dem::DemRun& run, const JobContext& ctx) {
  const Simulation& s = run.sim();
  const GrainState& g = s.state();
  const dem::DemConfig& c = cfg_;
  const std::size_t n = n_;
  const std::filesystem::path& dir = dir_;
  flush_samples();
  io::Json summary = dem_summary(run);
  summary["stopped_because"] = stopped_because_;
  // Frame phases from the settling end (frames reloaded on resume carry no phase).
  for (auto& f : frame_obs_) f.phase = f.t_s > run.settle().end_s ? 1 : 0;
  analysis::ChargingAnalysis charging;
  if (run.charging_on()) {
    charging = analysis::analyse_charging(samples_, frame_obs_, c.output.sample_interval_s,
                                          std::fabs(c.run.gravity_m_s2.z), 2 * s.radius_mean_m(), n);
    const ChargingSummary cs = charging_summary(run, charging);
    for (auto it = cs.summary.begin(); it != cs.summary.end(); ++it) summary[it.key()] = it.value();
    if (cfg_.grains.empty() && !cs.bed_state.is_null()) summary["bed_state"] = cs.bed_state;
    // The run's record for a rate map (committed per point): log10 q̄ every 10 ms of agitation.
    constexpr double kCoarseInterval_s = 0.01;
    const analysis::CoarseSeries coarse =
        analysis::coarse_log10_q_bar(samples_, run.settle().end_s, std::max(kCoarseInterval_s, c.output.sample_interval_s));
    summary["q_bar_coarse"] = {{"interval_s", coarse.interval_s},
                               {"t_from_first_kick_s", coarse.t_s},
                               {"log10_q_bar_C", coarse.log10_q_bar_C}};
    summary["notes"] =
        "rate_log10_per_s is the slope of log10 q_bar over the fit window (fit.rule), decades per "
        "second; rate_ln_per_s = rate_log10_per_s * ln 10. q_bar = (1/N) sum_i |sum_k q_ik|. "
        "particle_steps_per_s counts steps over all wall time of this run, including resumed segments.";
  }

  // Plots (a missing gnuplot only warns), from the samples in memory.
  plot_run(dir, run, samples_);
  if (run.charging_on()) plot_charging(dir, run, samples_, frame_obs_, charging);
  // The stream becomes dem.h5 last, just before summary.json: the figures
  // (seconds of gnuplot) come first, so a kill -9 while finishing almost
  // always finds the partial stream and its checkpoint, which resume.
  {
    io::H5Writer& w = *h5_;
    w.set_attr("/", "creator", std::string("selfcharge dem"));
    w.set_attr("/", "dt_s", s.dt_s());
    w.set_attr("/", "settle_end_s", run.settle().end_s);
    w.set_attr("/", "kick_speed_m_s", s.kick_speed_m_s());
    w.set_attr("/", "box_reading", std::string(dem::to_string(c.box.reading)));
    w.set_attr("/", "command_line", ctx.command_line);
    // H5MD 1.1 particle group (https://www.nongnu.org/h5md/h5md.html).
    w.create_group("/h5md");
    w.set_attr("/h5md", "version", std::vector<std::int64_t>{1, 1});
    w.create_group("/h5md/author");
    w.set_attr("/h5md/author", "name", std::string("selfcharge"));
    w.create_group("/h5md/creator");
    w.set_attr("/h5md/creator", "name", std::string("selfcharge dem"));
    w.set_attr("/h5md/creator", "version", std::string(project_version()));
    w.create_group("/particles/all/box");
    w.set_attr("/particles/all/box", "dimension", std::int64_t{3});
    w.set_attr("/particles/all/box", "boundary", std::vector<std::string>{"periodic", "periodic", "none"});
    const std::vector<double> edges{c.box.lx_m, c.box.ly_m, std::max(dem::bed_height(g), 0.0)};
    w.write("/particles/all/box/edges", std::span<const double>(edges), {3},
            {"m", "box lengths (z: bed height, not periodic)"});
    w.write("/particles/all/radius", std::span<const double>(g.radius_m), {n}, {"m", "grain radius"});
    w.write("/particles/all/mass", std::span<const double>(g.mass_kg), {n}, {"kg", "grain mass"});
    std::vector<double> ch;
    for (const auto& q : g.charges_C) ch.insert(ch.end(), q.begin(), q.end());
    w.write("/particles/all/domain_charges", std::span<const double>(ch), {n, 6},
            {"C", "charge domains +x -x +y -y +z -z (body frame), final state"});
    if (run.charging_on() && charging.has_bed) {
      const std::vector<double>& rb = charging.r_cg_bed;
      const std::vector<double>& rl = charging.r_cg_layers;
      w.write("/observables/r_cg_bed", std::span<const double>(rb), {rb.size()},
              {"1", "R_cg = k_e q_bar^2/(r_nn^2 m g), r_nn the mean nearest-neighbour distance, over the whole bed (Fig. 3b, d)"});
      w.write("/observables/r_cg_fastest_layers", std::span<const double>(rl), {rl.size()},
              {"1", "R_cg over the three fastest-charging slices"});
      w.attach_scale("/observables/r_cg_bed", 0, "/observables/time_s");
      w.attach_scale("/observables/r_cg_fastest_layers", 0, "/observables/time_s");
    }
    if (run.charging_on()) write_error_checks(w, run.charging().electrostatics->check_history());
    w.close();
  }
  write_text_atomic(dir / "dem.xdmf", xdmf_text("dem.h5", frame_t_s_, n, XdmfSlices::Xdmf3Syntax));
  write_text_atomic(dir / "dem_xdmf2.xmf", xdmf_text("dem.h5", frame_t_s_, n, XdmfSlices::HyperSlab));
  std::error_code ec;
  std::filesystem::remove(dir / kStreamName, ec);  // closed and renamed: nothing left
  std::filesystem::remove(dir / kStreamAtCheckpointName, ec);
  io::write_json(dir / "summary.json", summary);
  return summary;
}

}  // namespace selfcharge::pipeline
