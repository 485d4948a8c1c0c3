// The dem job's figures (plots.hpp): gnuplot scripts saved beside each PNG.
#include "plots.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "selfcharge/analysis/charge_observables.hpp"
#include "selfcharge/io/plot.hpp"

namespace selfcharge::pipeline {

using dem::GrainState;

namespace {
double nan() { return std::numeric_limits<double>::quiet_NaN(); }
}  // namespace

void plot_run(const std::filesystem::path& dir, const dem::DemRun& run, std::span<const dem::Sample> samples) {
  std::vector<double> ke_t, ke, ts, bed, com, dz;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double e = samples[k].kinetic_J + samples[k].rotational_J;
    if (e > 0) {  // log axis: leave out the exact zero of a bed dropped from rest
      ke_t.push_back(samples[k].t_s);
      ke.push_back(e);
    }
    ts.push_back(samples[k].t_s);
    bed.push_back(samples[k].bed_height_m * 1e3);
    com.push_back(samples[k].com_height_m * 1e3);
    dz.push_back(samples[k].delta_z_m * 1e3);
  }
  char settle_line[160];
  std::snprintf(settle_line, sizeof settle_line,
                "set arrow from %.9g, graph 0 to %.9g, graph 1 nohead dt 2 lc rgb 'gray'\n",
                run.settle().end_s, run.settle().end_s);
  io::render_png(io::datablock("ke", {ke_t, ke}) + settle_line +
                     "set logscale y\nset xlabel 't (s)'\nset ylabel 'kinetic energy (J)'\n"
                     "set title 'DEM: kinetic energy (dashed: end of settling)'\n"
                     "plot $ke using 1:2 with lines title 'translational + rotational'\n",
                 dir / "kinetic_energy.png");
  io::render_png(io::datablock("h", {ts, bed, com, dz}) + settle_line +
                     "set xlabel 't (s)'\nset ylabel 'height (mm)'\n"
                     "set title 'DEM: bed height (dashed: end of settling)'\n"
                     "plot $h using 1:2 with lines title 'bed height (95% of tops)', "
                     "$h using 1:3 with lines title 'centre of mass z_c', "
                     "$h using 1:4 with lines title 'Δz = <|z_c - z_i|>'\n",
                 dir / "bed_height.png");
}

void plot_charging(const std::filesystem::path& dir, const dem::DemRun& run,
                   std::span<const dem::Sample> samples, std::span<const analysis::FrameObservables> frames,
                   const analysis::ChargingAnalysis& a) {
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
    std::vector<double> ft = a.growth.line_t, fq;
    for (double v : a.growth.line_log10) fq.push_back(std::pow(10.0, v) * 1e12);
    gp << io::datablock("f", {ft, fq});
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
         << a.growth.rate.rate_log10 << ", " << a.growth.rate.rate_log10_stderr << ")";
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
  if (a.has_bed && a.r_cg_bed.size() == frames.size()) {
    std::vector<double> t, qf, rb, rl;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const double b = a.r_cg_bed[k], l = a.r_cg_layers[k];
      t.push_back(frames[k].t_s);
      qf.push_back(frames[k].q_bar_C > 0 ? frames[k].q_bar_C * 1e12 : nan());
      rb.push_back(b > 0 ? b : nan());
      rl.push_back(l > 0 ? l : nan());
    }
    const double lay[2] = {static_cast<double>(a.layers_lo) + 0.5, static_cast<double>(a.layers_hi) + 0.5};
    std::ostringstream gp;
    gp << io::datablock("r", {t, qf, rb, rl})
       << "set multiplot layout 2,1 title 'DEM: mean charge and Coulomb/gravity ratio R_{cg} per frame'\n"
       << "set logscale y\nset format y '10^{%L}'\nset grid\nset xlabel 't (s)'\nset key bottom right box opaque\n"
       << "set arrow 1 from " << settle << ", graph 0 to " << settle << ", graph 1 nohead dt 2 lc rgb 'gray'\n"
       << "set ylabel 'q-bar (pC)'\nplot $r using 1:2 with linespoints pt 7 ps 0.5 title 'q-bar (whole bed)'\n"
       << "set ylabel 'R_{cg} = k_e q-bar^2 / (r^2 m g)'\n"
       << "plot $r using 1:3 with linespoints pt 7 ps 0.5 title 'whole bed', "
       << "$r using 1:4 with linespoints pt 5 ps 0.5 lc rgb '#d62728' title sprintf('fastest-charging layers %.1f-%.1f D', "
       << lay[0] << ", " << lay[1] << ")\n"
       << "unset multiplot\n";
    io::render_png(gp.str(), dir / "r_cg.png");
  }
  // spectra.png: power spectra of q̄ and Δz (Fig. 4).
  {
    const analysis::Spectrum& sq = a.q_bar_spectrum;
    const analysis::Spectrum& sz = a.delta_z_spectrum;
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
      q.push_back(analysis::net_charge_C(s.charges_C[i]) * 1e12);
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
