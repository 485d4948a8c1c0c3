// Observables and analysis of a charging DEM run (dem_charging.hpp).
#include "dem_charging.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "dem_observables.hpp"
#include "selfcharge/core/constants.hpp"
#include "selfcharge/fit/growth_rate.hpp"
#include "selfcharge/io/plot.hpp"

namespace selfcharge::pipeline {

using dem::GrainState;
using dem::Vec3;

namespace {
constexpr double kDenseFraction = 0.3;  // "dense part": solid fraction >= 0.3 (about half a random packing)
double nan() { return std::numeric_limits<double>::quiet_NaN(); }
}  // namespace

std::size_t observable_slices(const dem::DemConfig& cfg) {
  (void)cfg;
  return 40;  // 40 D̄: the paper's charged layers sit at 14–16 D̄; the literal box's column is ~35 D̄
}

FrameObservables frame_observables(const dem::DemRun& run, std::size_t slices) {
  const dem::Simulation& sim = run.sim();
  const GrainState& s = sim.state();
  const dem::DemConfig& c = sim.config();
  const std::size_t n = s.size();
  const double D = 2 * sim.radius_mean_m(), lx = c.box.lx_m, ly = c.box.ly_m;
  FrameObservables f;
  f.t_s = sim.time_s();
  f.phase = run.phase() == dem::Phase::kSettling ? 0 : 1;
  for (auto* v : {&f.abs_q_C, &f.grains, &f.mass_kg, &f.nearest_m, &f.solid_fraction,
                  &f.temperature_m2_s2, &f.contacts})
    v->assign(slices, 0.0);
  std::vector<Vec3> vsum(slices);
  std::vector<double> v2sum(slices, 0.0);
  auto slice_of = [&](double z) {
    return std::min(slices - 1, static_cast<std::size_t>(std::max(0.0, z) / D));
  };
  std::vector<double> tops(n);
  const std::vector<double> nearest = nearest_distances_m(s, lx, ly);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = slice_of(s.position_m[i].z);
    f.abs_q_C[k] += std::fabs(net_charge_C(s.charges_C[i]));
    f.grains[k] += 1;
    f.mass_kg[k] += s.mass_kg[i];
    vsum[k] += s.velocity_m_s[i];
    v2sum[k] += dot(s.velocity_m_s[i], s.velocity_m_s[i]);
    tops[i] = s.position_m[i].z + s.radius_m[i];
    if (n > 1) f.nearest_m[k] += nearest[i];
  }
  for (std::size_t k = 0; k < slices; ++k) {
    const double m = f.grains[k];
    if (m > 0) {
      const Vec3 mean = vsum[k] * (1.0 / m);
      f.temperature_m2_s2[k] = std::max(0.0, (v2sum[k] / m - dot(mean, mean)) / 3.0);
    }
    f.solid_fraction[k] = dem::packing_fraction(s, lx, ly, static_cast<double>(k) * D, static_cast<double>(k + 1) * D);
  }
  for (const auto& pc : sim.contacts()) {
    if (pc.j == dem::kWall) continue;
    f.contacts[slice_of(0.5 * (s.position_m[pc.i].z + s.position_m[pc.j].z))] += 1;
  }
  if (n > 0) {
    std::sort(tops.begin(), tops.end());
    f.p99_top_m = tops[std::min(n - 1, static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(n))) - 1)];
  }
  std::size_t k = 0;
  while (k < slices && f.solid_fraction[k] >= kDenseFraction) ++k;
  f.dense_top_m = static_cast<double>(k) * D;
  f.q_bar_C = mean_abs_charge_C(s);
  const auto p = grain_polarisation_Cm(run);
  Vec3 tot{};
  for (std::size_t i = 0; i < n; ++i) tot += Vec3{p[3 * i], p[3 * i + 1], p[3 * i + 2]};
  f.polarisation_Cm = norm(tot);
  return f;
}

std::vector<double> grain_polarisation_Cm(const dem::DemRun& run) {
  const GrainState& s = run.sim().state();
  const std::size_t n = s.size();
  std::vector<double> out(3 * n, 0.0);
  if (!run.charging_on()) return out;
  const auto& model = run.charging().electrostatics->model();
  const auto& induced = run.charging().electrostatics->induced_dipoles_Cm();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& c = s.charges_C[i];
    Vec3 p = model.rd_m[i] * dem::rotate(s.orientation[i], Vec3{c[0] - c[1], c[2] - c[3], c[4] - c[5]});
    if (i < induced.size()) p += induced[i];
    out[3 * i] = p.x;
    out[3 * i + 1] = p.y;
    out[3 * i + 2] = p.z;
  }
  return out;
}

namespace {

// Slope of log10 y over t where y > 0 (least squares; NaN with < 3 points).
double log_slope(std::span<const double> t, std::span<const double> y) {
  std::vector<double> tt, ly;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (y[i] > 0) {
      tt.push_back(t[i]);
      ly.push_back(std::log10(y[i]));
    }
  if (tt.size() < 3) return nan();
  double mt = 0, my = 0;
  for (std::size_t i = 0; i < tt.size(); ++i) {
    mt += tt[i];
    my += ly[i];
  }
  mt /= static_cast<double>(tt.size());
  my /= static_cast<double>(tt.size());
  double stt = 0, sty = 0;
  for (std::size_t i = 0; i < tt.size(); ++i) {
    stt += (tt[i] - mt) * (tt[i] - mt);
    sty += (tt[i] - mt) * (ly[i] - my);
  }
  return stt > 0 ? sty / stt : nan();
}

// Block means down to at most `max_points` (spectra are O(n²)).
std::vector<double> block_mean(std::span<const double> y, std::size_t max_points, std::size_t* block) {
  *block = std::max<std::size_t>(1, (y.size() + max_points - 1) / max_points);
  std::vector<double> out;
  for (std::size_t i = 0; i + *block <= y.size(); i += *block) {
    double s = 0;
    for (std::size_t k = 0; k < *block; ++k) s += y[i + k];
    out.push_back(s / static_cast<double>(*block));
  }
  return out;
}

io::Json spectrum_json(const Spectrum& sp) {
  return {{"peak_frequency_Hz", sp.peak_frequency_Hz}, {"peak_fraction", sp.peak_fraction}};
}

}  // namespace

ChargingAnalysis analyse_charging(const dem::DemRun& run, std::span<const dem::Sample> samples,
                                  std::span<const FrameObservables> frames) {
  using J = io::Json;
  ChargingAnalysis a;
  const dem::Simulation& sim = run.sim();
  const dem::DemConfig& c = sim.config();
  const double D = 2 * sim.radius_mean_m();
  J& j = a.summary;
  // ---- the growth rate of log10 q̄ over the charging window (agitation)
  std::vector<double> t, ly, dz, qb;
  for (const auto& r : samples)
    if (r.phase == 1) {
      qb.push_back(r.q_bar_C);
      dz.push_back(r.delta_z_m);
      if (r.q_bar_C > 0) {
        t.push_back(r.t_s);
        ly.push_back(std::log10(r.q_bar_C));
      }
    }
  fit::GrowthRate g;
  // The linear region that changes log10 q̄ most, not the longest: a bed that
  // charges up does so in a short steep phase, then drifts slowly and
  // straight (measured on the paper's bed, docs/dem.md: the longest rule took
  // the drift, 2.1 decades/s, after the growth at tens of decades/s).
  std::string rule =
      "the linear region of log10 q_bar (within 0.02 decades RMS) over which it changes most "
      "(fit::fit_growth_rate, select = largest change)";
  fit::GrowthRateOptions go;
  go.select = fit::GrowthRateOptions::Select::kLargestChange;
  if (t.size() >= 5) g = fit::fit_growth_rate(t, ly, go);
  if (!g.found && t.size() >= 3) {
    // No region passes the linearity and minimum-change rules (short runs,
    // decaying or saturated charge): the slope over the whole window, said so.
    fit::GrowthRateOptions all;
    all.tolerance_log10 = 1e9;
    all.min_change_log10 = 0;
    all.min_points = 3;
    all.length_slack = 0;
    g = fit::fit_growth_rate(t, ly, all);
    rule = "no linear region within 0.02 decades RMS: least squares over the whole charging window";
  }
  auto num = [](bool ok, double v) { return ok ? J(v) : J(nullptr); };
  j["rate_log10_per_s"] = num(g.found, g.rate_log10);
  j["rate_ln_per_s"] = num(g.found, g.rate_ln);
  j["rate_log10_stderr_per_s"] = num(g.found, g.rate_log10_stderr);
  j["rate_ln_stderr_per_s"] = num(g.found, g.rate_ln_stderr);
  j["rate_log10_ci95_per_s"] = g.found ? J::array({g.rate_log10_ci95[0], g.rate_log10_ci95[1]}) : J(nullptr);
  j["fit_window_s"] = g.found ? J::array({g.t_begin, g.t_end}) : J(nullptr);
  j["fit"] = {{"rule", rule},
              {"points", g.found ? g.i_end - g.i_begin : 0},
              {"effective_points", g.effective_points},
              {"lag1_autocorrelation", g.lag1_autocorrelation},
              {"r2", g.r2},
              {"rms_log10", g.rms_log10},
              {"stderr_method", "least squares, variance inflated by (1+r1)/(1-r1) for AR(1) residuals"}};
  if (g.found) {
    a.fit_t = {g.t_begin, g.t_end};
    a.fit_log10 = {g.intercept_log10 + g.rate_log10 * g.t_begin, g.intercept_log10 + g.rate_log10 * g.t_end};
  }
  // ---- conservation, electrostatics, neutralisation
  const GrainState& s = sim.state();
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
  // ---- spectra of q̄ and Δz, breathing (paper Fig. 4)
  const double dt_sample = c.output.sample_interval_s;
  std::size_t block = 1;
  const auto qs = block_mean(qb, 2048, &block);
  const auto zs = block_mean(dz, 2048, &block);
  const Spectrum sq = power_spectrum(qs, dt_sample * static_cast<double>(block));
  const Spectrum sz = power_spectrum(zs, dt_sample * static_cast<double>(block));
  const double df = sq.frequency_Hz.size() > 1 ? sq.frequency_Hz[1] : 0.0;
  const Breathing br = detect_breathing(qs, zs, dt_sample * static_cast<double>(block));
  const bool breathing = br.detected;
  j["spectra"] = {{"q_bar", spectrum_json(sq)}, {"delta_z", spectrum_json(sz)}, {"resolution_Hz", df}};
  j["breathing"] = {{"detected", breathing},
                    {"period_s", breathing ? J(br.period_s) : J(nullptr)},
                    {"relative_amplitude", breathing ? J(br.relative_amplitude) : J(nullptr)},
                    {"rule", "both series detrended by a line; one bin with at least three periods in the window, a local "
                             "maximum of both spectra, holds >= 10% of the power of both q_bar and delta_z, at the same "
                             "frequency (+-1 bin)"}};
  // ---- the bed by height over the charging window
  std::vector<const FrameObservables*> ag;
  for (const auto& f : frames)
    if (f.phase == 1) ag.push_back(&f);
  if (ag.empty() || frames.empty()) return a;
  const std::size_t ns = frames.front().abs_q_C.size();
  std::vector<double> mean_q(ns, 0), mean_n(ns, 0), mean_T(ns, 0), mean_phi(ns, 0), mean_c(ns, 0),
      slope(ns, nan());
  double dense = 0, p99 = 0;
  for (const auto* f : ag) {
    for (std::size_t k = 0; k < ns; ++k) {
      mean_q[k] += f->abs_q_C[k] / static_cast<double>(ag.size());
      mean_n[k] += f->grains[k] / static_cast<double>(ag.size());
      mean_T[k] += f->temperature_m2_s2[k] / static_cast<double>(ag.size());
      mean_phi[k] += f->solid_fraction[k] / static_cast<double>(ag.size());
      mean_c[k] += f->contacts[k] / static_cast<double>(ag.size());
    }
    dense += f->dense_top_m / static_cast<double>(ag.size());
    p99 += f->p99_top_m / static_cast<double>(ag.size());
  }
  std::size_t most = 0, fastest = 0;
  for (std::size_t k = 0; k < ns; ++k) {
    if (mean_q[k] > mean_q[most]) most = k;
    std::vector<double> tk, yk;
    for (const auto* f : ag) {
      tk.push_back(f->t_s);
      yk.push_back(f->abs_q_C[k]);
    }
    if (mean_n[k] >= 1.0) slope[k] = log_slope(tk, yk);
    if (std::isfinite(slope[k]) && (!std::isfinite(slope[fastest]) || slope[k] > slope[fastest])) fastest = k;
  }
  // R_cg of the whole bed and of the fastest-charging layers (three slices
  // centred on the fastest one, as the paper's layers 14–16) per frame.
  const double gz = std::fabs(c.run.gravity_m_s2.z);
  const std::size_t k0 = fastest > 0 ? fastest - 1 : 0, k1 = std::min(ns - 1, fastest + 1);
  auto rcg = [&](const FrameObservables& f, std::size_t lo, std::size_t hi) {
    double q = 0, m = 0, r = 0, cnt = 0;
    for (std::size_t k = lo; k <= hi; ++k) {
      q += f.abs_q_C[k];
      m += f.mass_kg[k];
      r += f.nearest_m[k];
      cnt += f.grains[k];
    }
    if (!(cnt > 0) || !(gz > 0)) return nan();
    q /= cnt;
    m /= cnt;
    r /= cnt;
    return constants::coulomb_k_Nm2_C2 * q * q / (r * r * m * gz);
  };
  J rb = J::array(), rl = J::array();
  for (const auto& f : frames) {
    rb.push_back(rcg(f, 0, ns - 1));
    rl.push_back(rcg(f, k0, k1));
  }
  j["r_cg"] = {{"definition", "k_e q_bar^2 / (r_min^2 m g): the paper's cgs q^2/(r^2 m g) in SI"},
               {"bed_final", rb.back()},
               {"fastest_layers_final", rl.back()},
               {"fastest_layers_D", {static_cast<double>(k0) + 0.5, static_cast<double>(k1) + 0.5}}};
  a.bed_state = {{"dense_top_m", dense},
                 {"p99_height_m", p99},
                 {"most_charged_layer_D", static_cast<double>(most) + 0.5},
                 {"fastest_charging_layer_D", std::isfinite(slope[fastest]) ? J(static_cast<double>(fastest) + 0.5) : J(nullptr)},
                 {"p99_over_dense_top", dense > 0 ? J(p99 / dense) : J(nullptr)},
                 {"slice_D", D},
                 {"by_height",
                  {{"height_D", [&] { J h = J::array(); for (std::size_t k = 0; k < ns; ++k) h.push_back(static_cast<double>(k) + 0.5); return h; }()},
                   {"abs_charge_C", mean_q},
                   {"grains", mean_n},
                   {"solid_fraction", mean_phi},
                   {"granular_temperature_m2_s2", mean_T},
                   {"contacts", mean_c},
                   {"charge_growth_log10_per_s", [&] { J v = J::array(); for (double x : slope) v.push_back(std::isfinite(x) ? J(x) : J(nullptr)); return v; }()}}},
                 {"definitions",
                  "averages over the frames of the charging window; slices one mean diameter thick; dense top: "
                  "top of the highest slice, contiguous from the floor, with solid fraction >= 0.3; "
                  "p99: 99th percentile of grain tops; contacts: touching pairs by the pair's midpoint"}};
  a.summary["r_cg_series"] = {{"bed", rb}, {"fastest_layers", rl}};
  return a;
}

void plot_charging(const std::filesystem::path& dir, const dem::DemRun& run,
                   std::span<const dem::Sample> samples, std::span<const FrameObservables> frames,
                   const ChargingAnalysis& a) {
  const double settle = run.settle().end_s;
  // q_bar.png: log10 q̄(t) with the fitted line (Fig. 2a).
  {
    std::vector<double> t, q;
    for (const auto& r : samples)
      if (r.q_bar_C > 0) {
        t.push_back(r.t_s);
        q.push_back(r.q_bar_C * 1e12);
      }
    std::ostringstream gp;
    gp << io::datablock("q", {t, q});
    std::vector<double> ft = a.fit_t, fq;
    for (double v : a.fit_log10) fq.push_back(std::pow(10.0, v) * 1e12);
    gp << io::datablock("f", {ft, fq});
    const auto& sj = a.summary;
    // The key sits in the box's emptiest corner (below the saturated curve,
    // right of the growth), opaque over the grid.
    gp << "set logscale y\nset format y '10^{%L}'\nset xlabel 't (s)'\nset ylabel 'q-bar (pC)'\nset grid\n"
       << "set key bottom right box opaque\n"
       << "set arrow from " << settle << ", graph 0 to " << settle << ", graph 1 nohead dt 2 lc rgb 'gray'\n"
       << "set title 'DEM: mean grain charge (chi_e = " << run.sim().config().charging.chi_e
       << ", eta = " << run.sim().config().charging.eta << ")'\n"
       << "plot $q using 1:2 with lines lc rgb '#1f77b4' title 'q-bar = <|sum_k q_{ik}|>'";
    if (!ft.empty())
      gp << ", $f using 1:2 with lines lw 3 lc rgb '#d62728' title sprintf('fit: %.3g +- %.2g decades/s', "
         << sj["rate_log10_per_s"].get<double>() << ", " << sj["rate_log10_stderr_per_s"].get<double>() << ")";
    gp << "\n";
    io::render_png(gp.str(), dir / "q_bar.png");
  }
  if (frames.empty()) return;
  const std::size_t ns = frames.front().abs_q_C.size();
  // charge_by_height.png: Σ|q| per slice over time (Fig. 3a, c); slices
  // without grains are left blank, the height axis ends above the highest
  // occupied slice, and the colour scale spans four decades below the peak.
  {
    std::size_t top = 0;
    double peak = 0;
    for (const auto& f : frames)
      for (std::size_t k = 0; k < ns; ++k)
        if (f.grains[k] > 0) {
          top = std::max(top, k);
          peak = std::max(peak, f.abs_q_C[k]);
        }
    const double cmax = peak > 0 ? std::ceil(std::log10(peak * 1e12)) : 0.0;
    std::ostringstream gp;
    gp << "$m << EOD\n";
    for (const auto& f : frames) {
      for (std::size_t k = 0; k <= top; ++k) {
        gp << f.t_s << " " << (static_cast<double>(k) + 0.5) << " ";
        if (f.grains[k] > 0 && f.abs_q_C[k] > 0) gp << std::log10(f.abs_q_C[k] * 1e12) << "\n";
        else gp << "NaN\n";
      }
      gp << "\n";
    }
    gp << "EOD\nset xlabel 't (s)'\nset ylabel 'height (mean diameters)'\nset cblabel 'log10 sum|q| in slice (pC)'\n"
       << "set title 'DEM: charge by height (one-diameter slices; dashed: end of settling)'\n"
       << "set palette rgbformulae 33,13,10\nset cbrange [" << cmax - 4 << ":" << cmax << "]\n"
       << "set yrange [0:" << top + 2 << "]\nset xrange [" << frames.front().t_s << ":" << frames.back().t_s << "]\n"
       << "set arrow from " << settle << ", graph 0 to " << settle << ", graph 1 nohead dt 2 lc rgb 'black' front\n"
       << "plot $m using 1:2:3 with image notitle\n";
    io::render_png(gp.str(), dir / "charge_by_height.png");
  }
  // r_cg.png: q̄ and R_cg against time, for the whole bed and for the
  // fastest-charging layers (Fig. 3b, d), per frame.
  if (a.summary.contains("r_cg_series") && a.summary.contains("r_cg") &&
      a.summary["r_cg_series"]["bed"].size() == frames.size()) {
    const auto& series = a.summary["r_cg_series"];
    std::vector<double> t, qf, rb, rl;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const auto& b = series["bed"][k];
      const auto& l = series["fastest_layers"][k];
      t.push_back(frames[k].t_s);
      qf.push_back(frames[k].q_bar_C > 0 ? frames[k].q_bar_C * 1e12 : nan());
      rb.push_back(b.is_number() && b.get<double>() > 0 ? b.get<double>() : nan());
      rl.push_back(l.is_number() && l.get<double>() > 0 ? l.get<double>() : nan());
    }
    const auto& lay = a.summary["r_cg"]["fastest_layers_D"];
    std::ostringstream gp;
    gp << io::datablock("r", {t, qf, rb, rl})
       << "set multiplot layout 2,1 title 'DEM: mean charge and Coulomb/gravity ratio R_{cg} per frame'\n"
       << "set logscale y\nset format y '10^{%L}'\nset grid\nset xlabel 't (s)'\nset key bottom right box opaque\n"
       << "set arrow 1 from " << settle << ", graph 0 to " << settle << ", graph 1 nohead dt 2 lc rgb 'gray'\n"
       << "set ylabel 'q-bar (pC)'\nplot $r using 1:2 with linespoints pt 7 ps 0.5 title 'q-bar (whole bed)'\n"
       << "set ylabel 'R_{cg} = k_e q-bar^2 / (r^2 m g)'\n"
       << "plot $r using 1:3 with linespoints pt 7 ps 0.5 title 'whole bed', "
       << "$r using 1:4 with linespoints pt 5 ps 0.5 lc rgb '#d62728' title sprintf('fastest-charging layers %.1f-%.1f D', "
       << lay[0].get<double>() << ", " << lay[1].get<double>() << ")\n"
       << "unset multiplot\n";
    io::render_png(gp.str(), dir / "r_cg.png");
  }
  // spectra.png: power spectra of q̄ and Δz (Fig. 4).
  {
    std::vector<double> qb, dz;
    for (const auto& r : samples)
      if (r.phase == 1) {
        qb.push_back(r.q_bar_C);
        dz.push_back(r.delta_z_m);
      }
    std::size_t block = 1;
    const auto qs = block_mean(qb, 2048, &block);
    const auto zs = block_mean(dz, 2048, &block);
    const double dts = run.sim().config().output.sample_interval_s * static_cast<double>(block);
    const Spectrum sq = power_spectrum(qs, dts), sz = power_spectrum(zs, dts);
    if (sq.power.size() > 2) {
      std::vector<double> f(sq.frequency_Hz.begin() + 1, sq.frequency_Hz.end()),
          pq(sq.power.begin() + 1, sq.power.end()), pz(sz.power.begin() + 1, sz.power.end());
      std::ostringstream gp;
      gp << io::datablock("s", {f, pq, pz})
         << "set multiplot layout 2,1 title 'DEM: power spectra over the charging window'\n"
         << "set logscale xy\nset xlabel 'frequency (Hz)'\nset ylabel 'power (C^2)'\nset grid\n"
         << "plot $s using 1:2 with lines title 'q-bar'\n"
         << "set ylabel 'power (m^2)'\nplot $s using 1:3 with lines lc rgb '#d62728' title 'delta z'\n"
         << "unset multiplot\n";
      io::render_png(gp.str(), dir / "spectra.png");
    }
  }
  // snapshot.png: the bed, side view, grains coloured by net charge (Fig. 1):
  // blue negative, red positive, weak ones faded to white.
  {
    const GrainState& s = run.sim().state();
    std::vector<double> x, z, r, q;
    double qmax = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      x.push_back(s.position_m[i].x * 1e3);
      z.push_back(s.position_m[i].z * 1e3);
      r.push_back(s.radius_m[i] * 1e3);
      q.push_back(net_charge_C(s.charges_C[i]) * 1e12);
      qmax = std::max(qmax, std::fabs(q.back()));
    }
    if (!(qmax > 0)) qmax = 1;
    std::ostringstream gp;
    gp << io::datablock("g", {x, z, r, q})
       << "set size ratio -1\nset xrange [0:" << run.sim().config().box.lx_m * 1e3 << "]\nset yrange [0:*]\n"
       << "set xlabel 'x (mm, periodic)'\nset ylabel 'z (mm)'\nset cblabel 'net charge (pC)'\n"
       << "set palette defined (-1 '#2166ac', 0 '#f7f7f7', 1 '#b2182b')\nset cbrange [" << -qmax << ":" << qmax << "]\n"
       << "set title sprintf('DEM: the bed at t = %.3g s, grains coloured by net charge', " << run.sim().time_s() << ")\n"
       << "set style fill solid 0.9 border lc rgb '#888888'\n"
       << "plot $g using 1:2:3:4 with circles lc palette notitle\n";
    io::render_png(gp.str(), dir / "snapshot.png", {900, 900});
  }
}

}  // namespace selfcharge::pipeline
