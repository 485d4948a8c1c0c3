#include "analyze_plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "selfcharge/io/plot.hpp"

namespace selfcharge::pipeline {

std::string profiles_script(const imaging::RowProfiles& p, const imaging::LevelChoice& level,
                            double to_unit, const std::string& unit, const std::vector<double>& t) {
  std::ostringstream gp;
  std::vector<double> height = p.height_px;
  for (auto& v : height) v *= to_unit;
  double gmax = level.background;
  for (auto& prof : p.profile) gmax = std::max(gmax, *std::max_element(prof.begin(), prof.end()));
  const double xmin = level.background - 0.05 * (gmax - level.background);
  // Each profile's time (its colour) is a third data column, not a constant
  // expression "using 1:2:(t)": gnuplot evaluates an expression at every
  // point and installs a SIGFPE handler around each evaluation, 41,000
  // rt_sigaction calls for this figure, half of its 0.2 s of CPU (strace,
  // perf). The value is the one the expression held (the script's default
  // 6 significant digits), so the PNG is the same.
  for (std::size_t k = 0; k < p.profile.size(); ++k) {
    std::ostringstream tk;
    tk << t[k];
    const std::vector<double> colour(height.size(), std::strtod(tk.str().c_str(), nullptr));
    gp << io::datablock("p" + std::to_string(k), {p.profile[k], height, colour});
  }
  gp << "set title 'Row profiles of the superpositions (mean over ROI columns)'\n"
     << "set xlabel 'gray level'\nset ylabel 'height above plate [" << unit << "]'\n"
     << "set key outside right\nset grid\n"
     << "set xrange [" << xmin << ":"
     << gmax * 1.02 << "]\n"
     << "set object 1 rect from " << level.background - 1e6 << ",graph 0 to " << level.noise_floor
     << ",graph 1 fc rgb '#dddddd' fs solid 0.6 noborder behind\n"
     // Vertical, inside the grey band: a horizontal label right-aligned at the
     // noise floor ran off the left edge of the plot.
     << "set label 1 'noisy region (excluded)' at " << 0.5 * (xmin + level.noise_floor)
     << ",graph 0.5 center rotate by 90 front\n"
     << "set arrow 1 from " << level.value << ",graph 0 to " << level.value
     << ",graph 1 nohead dt 2 lw 2 lc rgb 'black'\n"
     << "set label 2 sprintf('level %.4g (" << level.mode << ")', " << level.value << ") at "
     << level.value << ",graph 0.88 left offset 0.5,0\n"
     << "set palette defined (0 '#1b9e77', 1 '#d95f02')\nset cbrange [" << t.front() << ":"
     << t.back() << "]\nset cblabel 't [s]'\n";
  gp << "plot ";
  for (std::size_t k = 0; k < p.profile.size(); ++k)
    gp << (k ? ", " : "") << "$p" << k << " using 1:2:3 with lines lw 1.5 lc palette notitle";
  gp << "\n";
  return gp.str();
}

std::string height_fit_script(const std::vector<double>& t, const std::vector<double>& h,
                              const std::vector<double>& herr, const fit::ExpDecayResult& fr,
                              const std::string& unit) {
  std::vector<double> tm, hm, lo, hi;
  for (int i = 0; i <= 200; ++i) {
    double tt = t.front() + (t.back() - t.front()) * i / 200.0;
    double m = fr.model(tt), s = fr.model_stderr(tt);
    tm.push_back(tt);
    hm.push_back(m);
    lo.push_back(m - 1.96 * s);
    hi.push_back(m + 1.96 * s);
  }
  std::vector<double> res = fr.residuals;
  if (res.size() != t.size()) res.assign(t.size(), 0.0);
  std::ostringstream gp;
  gp << io::datablock("d", {t, h, herr, res}) << io::datablock("m", {tm, hm, lo, hi});
  gp << "set multiplot layout 2,1 margins 0.1,0.97,0.1,0.93 spacing 0,0.08\n"
     << "set title sprintf('h(t) = h0 + h1 e^{-a t}:  a = %.4g {/Symbol \\261} %.2g s^{-1} (95%% CI %.4g..%.4g), r^2 = %.4f', "
     << fr.a_per_s << "," << fr.a_stderr << "," << fr.a_ci95[0] << "," << fr.a_ci95[1] << "," << fr.r2 << ")\n"
     << "set ylabel 'bed height [" << unit << "]'\nset grid\nset key top right\n"
     << "set size 1,0.65\n"
     << "plot $m using 1:3:4 with filledcurves fc rgb '#c6dbef' title '95% band of the fit', "
     << "$m using 1:2 with lines lw 2 lc rgb '#08519c' title 'fit', "
     << "$d using 1:2:3 with yerrorbars pt 7 ps 0.8 lc rgb 'black' title 'heights'\n"
     << "set title ''\nset xlabel 't [s]'\nset ylabel 'residual [" << unit << "]'\nset size 1,0.3\n"
     << "plot $d using 1:4:3 with yerrorbars pt 7 ps 0.6 lc rgb 'black' notitle, 0 with lines lc rgb 'gray' notitle\n"
     << "unset multiplot\n";
  return gp.str();
}

std::string level_sensitivity_script(const imaging::LevelSensitivity& v) {
  std::vector<double> L, a, lo, hi;
  for (std::size_t k = 0; k < v.level.size(); ++k)
    if (std::isfinite(v.a_per_s[k])) {
      L.push_back(v.level[k]);
      a.push_back(v.a_per_s[k]);
      lo.push_back(v.a_ci95_lo[k]);
      hi.push_back(v.a_ci95_hi[k]);
    }
  if (L.empty()) return {};
  std::ostringstream gp;
  gp << io::datablock("s", {L, a, lo, hi})
     << io::datablock("c", {{v.chosen_level}, {v.chosen.a_per_s}, {v.chosen.a_ci95[0]}, {v.chosen.a_ci95[1]}})
     << "set title 'a against the gray level (the level is chosen from the same data)'\n"
     << "set xlabel 'gray level'\nset ylabel 'a (1/s)'\nset grid\nset key bottom right box opaque\n"
     << "set arrow 1 from " << v.chosen_level << ", graph 0 to " << v.chosen_level
     << ", graph 1 nohead dt 2 lw 2 lc rgb 'black'\n"
     << "set label 1 sprintf('chosen %.4g', " << v.chosen_level << ") at " << v.chosen_level
     << ", graph 0.95 left offset 0.5,0\n"
     << "plot $s using 1:2:3:4 with yerrorbars pt 7 lc rgb '#1b9e77' title '" << (v.sensitive ? "a(level): depends on the level" : "a(level): within its noise") << "'";
  if (v.chosen.ok)
    gp << ", $c using 1:2:3:4 with yerrorbars pt 5 ps 1.5 lc rgb '#d62728' title 'the fit at the chosen level'";
  gp << "\n";
  return gp.str();
}

}  // namespace selfcharge::pipeline
