#include "turing_plots.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "selfcharge/io/plot.hpp"

namespace selfcharge::pipeline {

namespace {
// Blue (negative) – white – red (positive), the paper's colour code (Fig. 5).
const char* kDiverging = "set palette defined (-1 '#2166ac', -0.5 '#92c5de', 0 '#f7f7f7', 0.5 '#f4a582', 1 '#b2182b')\n";

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}
}  // namespace

void plot_turing_growth(const std::filesystem::path& png, const turing::RunResult& r, const AsymptoticRate& fit,
                        const fit::GrowthRate& lin, double rate_dispersion_ln, const turing::Series* exact,
                        const std::string& title) {
  const turing::Series& s = r.series;
  std::ostringstream gp;
  gp << io::datablock("d", {s.t, s.mean_abs_C, s.mean_abs_P});
  if (exact) gp << io::datablock("x", {exact->t, exact->mean_abs_C});
  gp << "set title \"" << title << "\"\n"
     << "set xlabel 'time [model time units]'\nset ylabel 'mean |C|, mean |P|  [arb.]'\n"
     << "set logscale y\nset format y '10^{%L}'\nset grid\nset key top left box opaque\n"
     << "set samples 800\n";
  if (fit.t_transient > 0)
    gp << "set arrow 1 from " << fit.t_transient << ", graph 0 to " << fit.t_transient
       << ", graph 1 nohead dt 2 lc rgb '#555555'\nset label 1 'transient over' at " << fit.t_transient
       << ", graph 0.95 offset 0.5,0\n";
  gp << "plot $d using 1:2 with lines lw 2.5 lc rgb '#b2182b' title '" << r.solver << ": mean |C|'"
     << ", $d using 1:3 with lines lw 1.5 dt 3 lc rgb '#7f7f7f' title 'mean |P|'";
  if (exact) gp << ", $x using 1:2 with lines lw 1.5 dt 2 lc rgb 'black' title 'exact: mean |C|'";
  if (fit.found) {
    gp << ", (x >= " << fit.t_begin << " && x <= " << fit.t_end << ") ? 10**(" << fit.intercept_log10 << " + "
       << fit.rate_log10 << "*x - " << fit.nu << "*log10(x)) : 1/0 with lines lw 6 lc rgb '#1b9e77' title "
       << "sprintf('fit a + r t - nu log10 t after the transient: r = %.4g +- %.2g decades/time, dispersion %.4g', "
       << fit.rate_log10 << "," << fit.rate_log10_stderr << "," << rate_dispersion_ln / 2.302585092994046 << ")";
  }
  if (lin.found)
    gp << ", (x >= " << lin.t_begin << " && x <= " << lin.t_end << ") ? 10**(" << lin.intercept_log10 << " + "
       << lin.rate_log10 << "*x) : 1/0 with lines lw 1.5 dt 4 lc rgb '#7570b3' title "
       << "sprintf('longest straight part (paper Fig. 6c rule): %.4g decades/time', " << lin.rate_log10 << ")";
  gp << "\n";
  io::render_png(gp.str(), png);
}

void plot_turing_wavelength(const std::filesystem::path& png, const std::vector<double>& A,
                            const std::vector<double>& measured, const std::vector<double>& predicted_grid,
                            const std::vector<double>& predicted_continuum, double dx, double A_run,
                            const std::string& title) {
  std::ostringstream gp;
  gp << io::datablock("w", {A, measured, predicted_grid, predicted_continuum});
  gp << "set title \"" << title << "\" noenhanced\n"
     << "set xlabel 'A [1/model time unit]'\nset ylabel 'wavelength [length]'\nset grid\n"
     << "set key top right box opaque\nset format x '%g'\n"
     << "set arrow 1 from " << A_run << ", graph 0 to " << A_run << ", graph 1 nohead dt 3 lc rgb '#999999'\n"
     << "set label 1 'this run' at " << A_run << ", graph 0.05 offset 0.5,0\n"
     << "plot $w using 1:4 with lines lw 2 lc rgb 'black' title 'dispersion: continuum fastest 2 pi/kappa*'"
     << ", $w using 1:3 with linespoints lw 1.5 dt 2 pt 6 lc rgb '#2166ac' title 'dispersion: fastest grid mode'"
     << ", $w using 1:2 with points pt 7 ps 1.6 lc rgb '#b2182b' title 'measured on the pattern (power-weighted kappa)'"
     << ", " << 4 * dx << " with lines dt 4 lc rgb '#555555' title 'resolution limit: 4 cells'\n";
  io::render_png(gp.str(), png, io::PlotSize{950, 650});
}

void plot_turing_pattern(const std::filesystem::path& png, const turing::Grid& g,
                         const turing::Snapshot& s, const std::string& title) {
  // Height average of C over z (Fig. 5b, c left), and the x–z slice through
  // the middle row y = ny/2 (standing in for the paper's 3-D view).
  std::vector<double> mx, my, mv, sx, sz, sv;
  double vmax = 0;
  for (int iy = 0; iy < g.ny; ++iy)
    for (int ix = 0; ix < g.nx; ++ix) {
      double a = 0, w = 0;
      for (int iz = 0; iz < g.nz; ++iz) {
        a += g.layer_weight(iz) * s.fields.C[g.index(ix, iy, iz)];
        w += g.layer_weight(iz);
      }
      mx.push_back((ix + 0.5) * g.dx);
      my.push_back((iy + 0.5) * g.dx);
      mv.push_back(a / w);
      vmax = std::max(vmax, std::fabs(a / w));
    }
  const int iy0 = g.ny / 2;
  double smax = 0;
  for (int iz = 0; iz < g.nz; ++iz)
    for (int ix = 0; ix < g.nx; ++ix) {
      const double v = s.fields.C[g.index(ix, iy0, iz)];
      sx.push_back((ix + 0.5) * g.dx);
      sz.push_back((iz + 0.5) * g.dx);
      sv.push_back(v);
      smax = std::max(smax, std::fabs(v));
    }
  if (!(vmax > 0)) vmax = 1;
  if (!(smax > 0)) smax = 1;
  const double lx = g.nx * g.dx, ly = g.ny * g.dx, lz = g.nz * g.dx;
  std::ostringstream gp;
  gp << io::datablock("m", {mx, my, mv}) << io::datablock("s", {sx, sz, sv});
  gp << kDiverging << "set multiplot layout 1,2 title \"" << title << "\"\n"
     << "set size ratio -1\nset xlabel 'x'\n"
     << "set title 'C averaged over height (top view)'\nset ylabel 'y'\n"
     << "set xrange [0:" << lx << "]\nset yrange [0:" << ly << "]\n"
     << "set cbrange [" << -vmax << ":" << vmax << "]\nset cblabel 'C [arb.]'\n"
     << "plot $m using 1:2:3 with image notitle\n"
     << "set title 'vertical slice y = " << fmt((iy0 + 0.5) * g.dx) << "'\nset ylabel 'z (bottom to top)'\n"
     << "set yrange [0:" << lz << "]\nset cbrange [" << -smax << ":" << smax << "]\n"
     << "plot $s using 1:2:3 with image notitle\nunset multiplot\n";
  io::render_png(gp.str(), png, io::PlotSize{1300, 620});
}

void plot_turing_transient(const std::filesystem::path& png, const turing::TransientResult& tr,
                           const turing::TransientOptions& o) {
  std::ostringstream gp;
  gp << io::datablock("d", {tr.t, tr.sum_norm, tr.sum_abs_P, tr.sum_abs_C});
  gp << "set title \"Non-normal transient, diffusion-free Eq. (4): A = " << fmt(o.A) << ", B = " << fmt(o.B)
     << ", " << o.points_per_axis * o.points_per_axis << " points in [-" << fmt(o.half_width) << ", "
     << fmt(o.half_width) << "]^2 (Fig. 5a)\"\n"
     << "set xlabel 'time [model time units]'\nset ylabel 'sum over points'\n"
     << "set logscale y\nset format y '%.1e'\nset grid\nset key center right box opaque\n";
  if (std::isfinite(tr.plateau_predicted))
    gp << "set arrow 1 from graph 0, first " << tr.plateau_predicted << " to graph 1, first "
       << tr.plateau_predicted << " nohead dt 2 lc rgb '#555555'\n"
       << "set label 1 'predicted plateau (projection on eigenvector of 0)' at graph 0.35, first "
       << tr.plateau_predicted * 1.04 << "\n";
  gp << "set label 2 sprintf(\"minimum %.3f x start at t = %.3f\\nnumerical abscissa %.3f, Kreiss constant %.3f\\neigenvalues %.3g and %.3g\", "
     << tr.min_ratio << "," << tr.t_min << "," << tr.numerical_abscissa << "," << tr.kreiss_constant << ","
     << tr.lambda1 << "," << tr.lambda2 << ") at graph 0.55, graph 0.25 font ',11'\n";
  gp << "plot $d using 1:2 with lines lw 2.5 lc rgb '#762a83' title 'sum sqrt(P^2 + C^2)'"
     << ", $d using 1:3 with lines lw 1.5 dt 2 lc rgb '#1b7837' title 'sum |P|'"
     << ", $d using 1:4 with lines lw 1.5 dt 4 lc rgb '#b2182b' title 'sum |C|'"
     << ", '+' using (" << tr.t_min << "):(" << tr.min_ratio * tr.sum_norm.front()
     << ") every ::0::0 with points pt 7 ps 1.5 lc rgb 'black' title 'dip'\n";
  io::render_png(gp.str(), png);
}

void plot_turing_rate_map(const std::filesystem::path& png, const turing::RateMap& m,
                          const std::string& title) {
  std::vector<double> x, y, v, f, bx, by;
  const double dA = m.A.size() > 1 ? m.A[1] - m.A[0] : std::max(std::fabs(m.A[0]), 1e-12) * 0.1;
  const double dD = m.AmB.size() > 1 ? m.AmB[1] - m.AmB[0] : std::max(std::fabs(m.AmB[0]), 1e-12) * 0.1;
  bool have_fit = false;
  for (std::size_t j = 0; j < m.AmB.size(); ++j)
    for (std::size_t i = 0; i < m.A.size(); ++i) {
      const std::size_t k = j * m.A.size() + i;
      x.push_back(m.A[i]);
      y.push_back(m.AmB[j]);
      v.push_back(m.rate_dispersion_log10[k]);
      f.push_back(m.rate_fit_log10[k]);
      have_fit = have_fit || std::isfinite(m.rate_fit_log10[k]);
      if (!m.onset[k] && std::isfinite(m.rate_dispersion_log10[k])) {
        bx.push_back(m.A[i]);
        by.push_back(m.AmB[j]);
      }
    }
  std::ostringstream gp;
  gp << io::datablock("m", {x, y, v, f});
  if (!bx.empty()) gp << io::datablock("b", {bx, by});
  gp << "set palette defined (0 '#ffffcc', 0.3 '#fd8d3c', 0.7 '#e31a1c', 1 '#800026')\n"
     << "set xlabel 'A'\nset ylabel 'A - B'\nset cblabel 'rate [decades of mean|C| per time unit]'\n"
     << "set xrange [" << m.A.front() - dA / 2 << ":" << m.A.back() + dA / 2 << "]\n"
     << "set yrange [" << m.AmB.front() - dD / 2 << ":" << m.AmB.back() + dD / 2 << "]\n"
     << "set format x '%g'\nset format y '%g'\nset format cb '%.1e'\n";
  const std::string violet =
      bx.empty() ? ""
                 : ", $b using 1:2:(" + fmt(dA / 2) + "):(" + fmt(dD / 2) +
                       ") with boxxy fs transparent solid 0.55 noborder lc rgb '#9400d3' title "
                       "'no growth predicted (A Dc - B Dp <= 0 and A <= B)'";
  if (have_fit) {
    // One colour scale for both panels, so model and fit compare by eye.
    double lo = 0, hi = 0;
    for (std::size_t k = 0; k < v.size(); ++k)
      for (double q : {v[k], f[k]})
        if (std::isfinite(q)) lo = std::min(lo, q), hi = std::max(hi, q);
    if (!(hi > lo)) hi = lo + 1e-12;
    gp << "set cbrange [" << lo << ":" << hi << "]\n"
       << "set multiplot layout 1,2 title \"" << title << "\"\n"
       << "unset cblabel\nset title 'discrete dispersion relation (largest Re lambda / ln 10)'\n"
       << "set key below\nplot $m using 1:2:3 with image notitle" << violet << "\n"
       << "set cblabel 'rate [decades of mean|C| per time unit]'\n"
       << "set title 'fitted slope of log10 mean|C| (exact runs; white: no linear region)'\n"
       << "plot $m using 1:2:4 with image notitle" << violet << "\nunset multiplot\n";
    io::render_png(gp.str(), png, io::PlotSize{1500, 650});
  } else {
    gp << "set title \"" << title << "\\n(discrete dispersion relation: largest Re lambda / ln 10)\"\n"
       << "set key below\nplot $m using 1:2:3 with image notitle" << violet << "\n";
    io::render_png(gp.str(), png, io::PlotSize{900, 750});
  }
}

}  // namespace selfcharge::pipeline
