// summary.json of a dem job (summary.hpp).
#include "summary.hpp"

#include <cmath>

#include "selfcharge/dem/electrostatics.hpp"
#include "selfcharge/dem/charge.hpp"

namespace selfcharge::pipeline {

using dem::GrainState;
using dem::Simulation;
using dem::Vec3;

io::Json dem_summary(const dem::DemRun& run) {
  using J = io::Json;
  const Simulation& s = run.sim();
  const GrainState& g = s.state();
  const dem::DemConfig& c = s.config();
  const std::size_t n = g.size();
  double qbar = 0;
  for (const auto& q : g.charges_C) {
    double net = 0;
    for (double v : q) net += v;
    qbar += std::abs(net);
  }
  qbar = n ? qbar / static_cast<double>(n) : 0.0;
  J j;
  j["rate_log10_per_s"] = nullptr;
  j["rate_ln_per_s"] = nullptr;
  j["fit_window_s"] = nullptr;
  j["q_bar_final_C"] = qbar;
  j["steps"] = s.step();
  j["wall_s"] = run.wall_s();
  j["particle_steps_per_s"] =
      run.wall_s() > 0 ? static_cast<double>(n) * static_cast<double>(s.step()) / run.wall_s() : 0.0;
  j["notes"] =
      "the charge model is off (chi_e = eta = 0 and no charges given), so charges stay as given "
      "and there is no charging rate to fit; rate_log10_per_s, rate_ln_per_s and fit_window_s "
      "are null rather than a number that would mean nothing. "
      "q_bar_final_C is (1/N) sum_i |sum_k q_ik| of the carried charges. particle_steps_per_s "
      "counts steps over all wall time of this run, including resumed segments.";
  j["grains"] = n;
  j["threads"] = dem::thread_count();
  j["dt_s"] = s.dt_s();
  j["shortest_collision_s"] = s.min_contact_duration_s();
  j["steps_per_shortest_collision"] = s.min_contact_duration_s() / s.dt_s();
  j["restitution"] = c.contact.restitution();
  j["kick_speed_m_s"] = s.kick_speed_m_s();
  j["kick_mode"] = c.run.kick ? dem::to_string(c.run.kick_mode) : "off";
  j["box"] = {{"reading", dem::to_string(c.box.reading)}, {"lx_m", c.box.lx_m}, {"ly_m", c.box.ly_m},
              {"bottom_wall", c.box.bottom_wall}};
  j["settle"] = {{"enabled", c.run.settle},
                 {"end_s", run.settle().end_s},
                 {"end_step", run.settle().end_step},
                 {"reason", run.settle().reason},
                 {"max_speed_m_s", run.settle().max_speed_m_s},
                 {"packing_fraction", run.settle().packing_fraction}};
  j["agitation_s"] = s.time_s() - run.settle().end_s;
  j["collisions"] = s.total_contacts();
  j["wall_collisions"] = s.total_wall_contacts();
  j["final"] = {{"kinetic_energy_J", s.kinetic_energy()},
                {"rotational_energy_J", s.rotational_energy()},
                {"bed_height_m", dem::bed_height(g)},
                {"com_height_m", dem::centre_of_mass_height(g)},
                {"delta_z_m", dem::mean_abs_height_spread(g)}};
  j["charging"] = {{"chi_e", c.charging.chi_e},
                   {"eta", c.charging.eta},
                   {"on", run.charging_on()},
                   {"domain_radius", dem::to_string(c.charging.domain_radius)},
                   {"first_touch", dem::to_string(c.charging.first_touch)}};
  if (n <= 10) {
    J grains = J::array();
    for (std::size_t i = 0; i < n; ++i) {
      auto v3 = [](const Vec3& v) { return J::array({v.x, v.y, v.z}); };
      J q = J::array();
      for (double v : g.charges_C[i]) q.push_back(v);
      grains.push_back({{"position_m", v3(g.position_m[i])},
                        {"velocity_m_s", v3(g.velocity_m_s[i])},
                        {"angular_velocity_rad_s", v3(g.angular_velocity_rad_s[i])},
                        {"charges_C", q}});
    }
    j["final_grains"] = grains;
  }
  return j;
}


namespace {
io::Json spectrum_json(const analysis::Spectrum& sp) {
  return {{"peak_frequency_Hz", sp.peak_frequency_Hz}, {"peak_fraction", sp.peak_fraction}};
}
}  // namespace

ChargingSummary charging_summary(const dem::DemRun& run, const analysis::ChargingAnalysis& a) {
  using J = io::Json;
  ChargingSummary out;
  const GrainState& s = run.sim().state();
  J& j = out.summary;
  // ---- the growth rate of log10 q̄ over the charging window (agitation)
  const fit::GrowthRate& g = a.growth.rate;
  auto num = [](bool ok, double v) { return ok ? J(v) : J(nullptr); };
  j["rate_log10_per_s"] = num(g.found, g.rate_log10);
  j["rate_ln_per_s"] = num(g.found, g.rate_ln);
  j["rate_log10_stderr_per_s"] = num(g.found, g.rate_log10_stderr);
  j["rate_ln_stderr_per_s"] = num(g.found, g.rate_ln_stderr);
  j["rate_log10_ci95_per_s"] = g.found ? J::array({g.rate_log10_ci95[0], g.rate_log10_ci95[1]}) : J(nullptr);
  j["fit_window_s"] = g.found ? J::array({g.t_begin, g.t_end}) : J(nullptr);
  j["fit"] = {{"rule", a.growth.rule},
              {"points", g.found ? g.i_end - g.i_begin : 0},
              {"effective_points", g.effective_points},
              {"lag1_autocorrelation", g.lag1_autocorrelation},
              {"r2", g.r2},
              {"rms_log10", g.rms_log10},
              {"stderr_method", "least squares, variance inflated by (1+r1)/(1-r1) for AR(1) residuals"}};
  // ---- conservation, electrostatics, neutralisation
  j["total_charge_C"] = {{"initial", run.initial_total_charge_C()}, {"final", dem::total_charge_C(s)}};
  const auto* es = run.charging().electrostatics;
  // The term tightens its intervals when a measurement exceeds the
  // tolerance (and stops the run when it cannot): the largest error so far
  // may exceed it, the latest measurements are the ones that must not.
  const bool within = es->error_after_refresh() <= es->tolerance() &&
                      es->error_before_refresh() <= es->tolerance();
  j["electrostatics"] = {{"method", dem::to_string(es->method())},
                         {"tolerance", es->tolerance()},
                         {"within_tolerance", within},
                         {"measured_rel_force_error", es->measured_rel_force_error()},
                         {"error_after_refresh", es->error_after_refresh()},
                         {"error_before_refresh", es->error_before_refresh()},
                         {"error_checks", es->error_checks()},
                         {"far_refreshes", es->refreshes()},
                         {"far_interval_steps", es->interval_steps()},
                         {"near_cutoff_m", es->near_cutoff_m()}};
  {
    // Where the electrostatics' time went, in this process (a resumed run:
    // since the resume; the run's wall_s counts every segment).
    const auto& tm = es->timings();
    j["electrostatics"]["wall_s_this_segment"] = {{"far_refreshes", tm.refresh_s},
                                                  {"far_refreshes_with_error_check", tm.check_s},
                                                  {"near_evaluations", tm.near_s},
                                                  {"charge_updates", tm.charge_updates_s},
                                                  {"applying_held_forces", tm.apply_s}};
  }
  const auto* nh = run.charging().neutralisation;
  j["first_touches"] = nh->first_touches();
  j["retouches"] = nh->retouches();
  j["wall_touches"] = nh->wall_touches();
  // The rate as collision frequency × gain per collision, over the fit window.
  const analysis::TouchDecomposition& td = a.touches;
  auto finite = [&](double v) { return td.found && std::isfinite(v) ? J(v) : J(nullptr); };
  j["touches_per_grain_per_s"] = finite(td.touches_per_grain_per_s);
  j["retouch_fraction"] = finite(td.retouch_fraction);
  j["log10_gain_per_touch"] = finite(td.log10_gain_per_touch);
  j["touch_decomposition"] = {
      {"definition",
       "over fit_window_s: touches_per_grain_per_s = 2 * (first touches) / (N * window), the first touches a grain "
       "takes part in per second; retouch_fraction = re-touches / (first touches + re-touches); "
       "log10_gain_per_touch = rate_log10_per_s / touches_per_grain_per_s (decades of q_bar per grain-touch)"},
      {"first_touch_rule", dem::to_string(run.sim().config().charging.first_touch)}};
  // ---- spectra of q̄ and Δz, breathing (paper Fig. 4)
  const bool breathing = a.breathing.detected;
  j["spectra"] = {{"q_bar", spectrum_json(a.q_bar_spectrum)},
                  {"delta_z", spectrum_json(a.delta_z_spectrum)},
                  {"resolution_Hz", a.spectrum_resolution_Hz}};
  j["breathing"] = {{"detected", breathing},
                    {"period_s", breathing ? J(a.breathing.period_s) : J(nullptr)},
                    {"relative_amplitude", breathing ? J(a.breathing.relative_amplitude) : J(nullptr)},
                    {"rule", "both series detrended by a line; one bin with at least three periods in the window, a local "
                             "maximum of both spectra, holds >= 10% of the power of both q_bar and delta_z, at the same "
                             "frequency (+-1 bin)"}};
  // ---- the bed by height over the charging window
  if (!a.has_bed) return out;
  const analysis::BedByHeight& b = a.bed;
  const std::size_t ns = b.abs_charge_C.size();
  j["r_cg"] = {{"definition",
                "k_e q_bar^2 / (r_nn^2 m g), r_nn the mean nearest-neighbour centre distance (periodic in x, y), "
                "m the mean grain mass: the paper's cgs q^2/(r^2 m g) in SI"},
               {"bed_final", a.r_cg_bed.back()},
               {"fastest_layers_final", a.r_cg_layers.back()},
               {"fastest_layers_D", {static_cast<double>(a.layers_lo) + 0.5, static_cast<double>(a.layers_hi) + 0.5}}};
  auto height_D = [&] {
    J h = J::array();
    for (std::size_t k = 0; k < ns; ++k) h.push_back(static_cast<double>(k) + 0.5);
    return h;
  };
  auto finite_or_null = [](const std::vector<double>& v) {
    J o = J::array();
    for (double x : v) o.push_back(std::isfinite(x) ? J(x) : J(nullptr));
    return o;
  };
  out.bed_state = {{"dense_top_m", b.dense_top_m},
                   {"p99_height_m", b.p99_height_m},
                   {"most_charged_layer_D", static_cast<double>(b.most_charged_slice) + 0.5},
                   {"fastest_charging_layer_D", b.fastest_found ? J(static_cast<double>(b.fastest_slice) + 0.5) : J(nullptr)},
                   {"p99_over_dense_top", b.dense_top_m > 0 ? J(b.p99_height_m / b.dense_top_m) : J(nullptr)},
                   {"slice_D", b.slice_m},
                   {"by_height",
                    {{"height_D", height_D()},
                     {"abs_charge_C", b.abs_charge_C},
                     {"grains", b.grains},
                     {"solid_fraction", b.solid_fraction},
                     {"granular_temperature_m2_s2", b.granular_temperature_m2_s2},
                     {"contacts", b.contacts},
                     {"charge_growth_log10_per_s", finite_or_null(b.charge_growth_log10_per_s)}}},
                   {"definitions",
                    "averages over the frames of the charging window; slices one mean diameter thick; dense top: "
                    "top of the highest slice, contiguous from the floor, with solid fraction >= 0.3; "
                    "p99: 99th percentile of grain tops; contacts: touching pairs by the pair's midpoint"}};
  return out;
}

}  // namespace selfcharge::pipeline
