// selfcharge turing: the linear reaction–diffusion model of the paper
// (Eq. 4, Figs. 5–6; DESIGN.md §5). One run (exact spectral solver or the
// paper's Euler scheme), its growth rate, the non-normal transient and,
// with --map, the rate map over (A, A − B).
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "cli_util.hpp"
#include "command.hpp"
#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/constants.hpp"
#include "selfcharge/io/h5.hpp"
#include "selfcharge/io/json.hpp"
#include "selfcharge/turing/dispersion.hpp"
#include "selfcharge/turing/rate_map.hpp"
#include "selfcharge/turing/solvers.hpp"
#include "selfcharge/turing/transient.hpp"
#include "turing_plots.hpp"

namespace selfcharge::app {
namespace {

using turing::Grid;
using turing::Parameters;

struct TuringArgs {
  OutOptions out;
  Parameters p;
  Grid g;
  std::string z_boundary = "cell";
  std::string solver = "exact";
  turing::EulerOptions euler;
  turing::RunOptions run;
  std::uint64_t seed = 1;
  double amplitude = 0.025;
  turing::RateFitOptions fit;
  turing::TransientOptions transient;
  bool map = false;
  std::string map_A = "0:0.001:11";
  std::string map_AmB = "-0.001:0:11";
  bool map_fit = false;
  double map_t_end = 0;  // 0: --t-end
};

// "lo:hi:n" -> (lo, hi, n).
void parse_range(const std::string& name, const std::string& s, double* lo, double* hi, int* n) {
  std::istringstream is(s);
  char c1 = 0, c2 = 0;
  if (!(is >> *lo >> c1 >> *hi >> c2 >> *n) || c1 != ':' || c2 != ':' || !is.eof())
    throw InputError(name + " must be LO:HI:N (got '" + s + "')");
}

io::Json series_stats(const turing::RateFit& f) {
  return io::Json{{"found", f.found},
                  {"rate_log10", f.found ? f.rate_log10 : std::nan("")},
                  {"rate_ln", f.found ? f.rate_ln : std::nan("")},
                  {"window", {f.t_begin, f.t_end}},
                  {"r2", f.r2},
                  {"rms_log10", f.rms_log10}};
}

void write_series(io::H5Writer& w, const std::string& grp, const turing::Series& s) {
  const std::size_t n = s.t.size();
  w.write(grp + "time", std::span<const double>(s.t), {n}, {"model time unit", "time"});
  w.write(grp + "mean_abs_C", std::span<const double>(s.mean_abs_C), {n},
          {"arb.", "mean |C| over all cells (paper's C-bar)"});
  w.write(grp + "mean_abs_P", std::span<const double>(s.mean_abs_P), {n}, {"arb.", "mean |P| over all cells"});
  w.write(grp + "conserved_mean", std::span<const double>(s.conserved), {n},
          {"arb.", "mean of B*P + A*C (conserved by Eq. 4)"});
}

void write_map_h5(const std::filesystem::path& path, const turing::RateMap& m, const Parameters& base,
                  const Grid& g, const turing::RateMapOptions& mo) {
  io::H5Writer w(path);
  const std::size_t na = m.A.size(), nd = m.AmB.size();
  w.write("A", std::span<const double>(m.A), {na}, {"1/model time unit", "polarisation growth rate A (axis 1)"});
  w.write("A_minus_B", std::span<const double>(m.AmB), {nd}, {"1/model time unit", "A - B (axis 0)"});
  w.write("rate_dispersion_ln", std::span<const double>(m.rate_dispersion_ln), {nd, na},
          {"1/model time unit", "largest Re eigenvalue over all grid modes (natural log), >= 0"});
  w.write("rate_dispersion_log10", std::span<const double>(m.rate_dispersion_log10), {nd, na},
          {"decades/model time unit", "rate_dispersion_ln / ln 10, comparable to fitted log10 slopes"});
  w.write("rate_nontrivial_ln", std::span<const double>(m.rate_nontrivial_ln), {nd, na},
          {"1/model time unit", "largest Re eigenvalue except the conserved zero mode (negative: decay)"});
  w.write("onset", std::span<const std::uint8_t>(m.onset), {nd, na},
          {"1", "paper's onset predicate A*Dc - B*Dp > 0 or A > B (0 = violet no-growth region)"});
  w.write("onset_discrete", std::span<const std::uint8_t>(m.onset_discrete), {nd, na},
          {"1", "some grid mode grows (rate_nontrivial_ln > 0)"});
  w.write("rate_fit_log10", std::span<const double>(m.rate_fit_log10), {nd, na},
          {"decades/model time unit", "fitted slope of log10 mean|C| of exact runs (NaN: not run or no linear region)"});
  w.set_attr("/", "Dp", base.Dp);
  w.set_attr("/", "Dc", base.Dc);
  w.set_attr("/", "nx", static_cast<std::int64_t>(g.nx));
  w.set_attr("/", "ny", static_cast<std::int64_t>(g.ny));
  w.set_attr("/", "nz", static_cast<std::int64_t>(g.nz));
  w.set_attr("/", "dx", g.dx);
  w.set_attr("/", "z_boundary", std::string(turing::to_string(g.z_boundary)));
  w.set_attr("/", "fit_runs", static_cast<std::int64_t>(mo.fit_runs));
  w.set_attr("/", "t_end", mo.run.t_end);
  w.set_attr("/", "seed", static_cast<std::int64_t>(mo.seed));
  w.set_attr("/", "layout", std::string("2-D datasets are [A_minus_B][A], A fastest"));
  w.set_attr("/", "command_line", invocation());
  w.close();
}

void run_turing(const TuringArgs& a) {
  Parameters p = a.p;
  Grid g = a.g;
  g.z_boundary = turing::z_boundary_from_string(a.z_boundary);
  std::string err;
  if (!p.IsValid(&err)) throw InputError(err);
  if (!g.IsValid(&err)) throw InputError(err);
  if (!a.run.IsValid(&err)) throw InputError(err);
  if (!a.fit.IsValid(&err)) throw InputError(err);
  if (!a.transient.IsValid(&err)) throw InputError(err);
  require_positive("--amplitude", a.amplitude);
  if (a.solver != "exact" && a.solver != "euler")
    throw InputError("--solver must be 'exact' or 'euler' (got '" + a.solver + "')");
  const bool euler = a.solver == "euler";
  if (euler && !a.euler.IsValid(&err)) throw InputError(err);
  turing::RateMapOptions mo;
  if (a.map) {
    parse_range("--map-A", a.map_A, &mo.A_min, &mo.A_max, &mo.n_A);
    parse_range("--map-AmB", a.map_AmB, &mo.AmB_min, &mo.AmB_max, &mo.n_AmB);
    mo.fit_runs = a.map_fit;
    mo.run = a.run;
    mo.run.snapshot_times.clear();
    if (a.map_t_end != 0) mo.run.t_end = a.map_t_end;
    mo.fit = a.fit;
    mo.seed = a.seed;
    if (!mo.IsValid(&err)) throw InputError(err);
  }
  // Refuse an unstable Euler step before creating the output directory.
  const double dt_limit = turing::euler_dt_limit(p, g);
  if (euler) turing::check_euler_step(p, g, a.euler);

  OutputDir out(a.out.out, a.out.force);
  const turing::Fields init = turing::random_initial_fields(g, a.seed, a.amplitude);
  const turing::Dispersion disp = turing::dispersion(p, g);

  turing::RunResult r = euler ? turing::run_euler(p, g, init, a.euler, a.run)
                              : turing::run_exact(p, g, init, a.run);
  const turing::RateFit fit = turing::fit_rate(r.series, a.fit);
  if (euler && !r.euler_stable)
    std::fprintf(stderr, "turing: warning: --dt %g is beyond the Euler stability limit %.6g (run anyway: --allow-unstable)\n",
                 a.euler.dt, r.dt_limit);
  if (r.diverged)
    std::fprintf(stderr, "turing: warning: the Euler solution overflowed at t = %g; series truncated\n",
                 r.series.t.empty() ? 0.0 : r.series.t.back());

  // Euler: its error against the exact solution of the same discrete system.
  turing::RunResult ex;
  turing::RateFit ex_fit;
  io::Json euler_err;
  if (euler) {
    turing::RunOptions ro = a.run;
    ro.quiet = true;
    ex = turing::run_exact(p, g, init, r.series.t, ro);
    ex_fit = turing::fit_rate(ex.series, a.fit);
    double max_rel = 0;
    for (std::size_t i = 0; i < r.series.t.size(); ++i)
      max_rel = std::max(max_rel, std::fabs(r.series.mean_abs_C[i] - ex.series.mean_abs_C[i]) /
                                      ex.series.mean_abs_C[i]);
    euler_err = {{"max_rel_err_mean_abs_C", max_rel},
                 {"exact_rate_log10", ex_fit.found ? ex_fit.rate_log10 : std::nan("")},
                 {"rate_log10_err",
                  fit.found && ex_fit.found ? fit.rate_log10 - ex_fit.rate_log10 : std::nan("")}};
  }

  const turing::TransientResult tr = turing::nonnormal_transient(a.transient);

  turing::RateMap map;
  if (a.map) map = turing::rate_map(p, g, mo);

  // Conservation check of the run (B·P + A·C).
  double cons_drift = 0, cscale = 0;
  for (double v : r.series.mean_abs_C) cscale = std::max(cscale, v);
  for (double v : r.series.conserved) cons_drift = std::max(cons_drift, std::fabs(v - r.series.conserved.front()));

  // ---- summary.json (CONTRACT.md keys first) ----
  io::Json s;
  s["rate_log10"] = fit.found ? fit.rate_log10 : std::nan("");
  s["rate_dispersion"] = disp.rate;
  s["onset"] = disp.onset_paper;
  s["solver"] = r.solver;
  if (euler) {
    s["euler_stable"] = r.euler_stable;
    s["dt_limit"] = r.dt_limit;
    s["dt"] = r.dt;
    s["steps"] = r.steps;
    s["diverged"] = r.diverged;
    s["euler_vs_exact"] = euler_err;
  } else {
    s["dt_limit"] = dt_limit;  // what Euler would need for these parameters
  }
  s["rate_ln"] = fit.found ? fit.rate_ln : std::nan("");
  s["rate_dispersion_log10"] = disp.rate / constants::ln10;
  s["fit"] = series_stats(fit);
  s["fit_window"] = {fit.t_begin, fit.t_end};
  s["dispersion"] = {{"rate_ln", disp.rate},
                     {"rate_nontrivial_ln", disp.rate_nontrivial},
                     {"rate_next_ln", disp.rate_next},
                     {"fastest_mode", {disp.mx, disp.my, disp.mz}},
                     {"fastest_kappa2", disp.kappa2},
                     {"fastest_wavelength", disp.kappa2 > 0 ? 2 * constants::pi / std::sqrt(disp.kappa2) : std::nan("")},
                     {"oscillatory", disp.oscillatory},
                     {"onset_paper", disp.onset_paper},
                     {"onset_discrete", disp.onset_discrete}};
  s["onset_discrete"] = disp.onset_discrete;
  s["parameters"] = {{"A", p.A}, {"B", p.B}, {"A_minus_B", p.A - p.B}, {"Dp", p.Dp}, {"Dc", p.Dc}};
  s["grid"] = {{"nx", g.nx}, {"ny", g.ny}, {"nz", g.nz}, {"dx", g.dx},
               {"z_boundary", turing::to_string(g.z_boundary)}};
  s["t_end"] = r.series.t.empty() ? 0.0 : r.series.t.back();
  s["n_out"] = a.run.n_out;
  s["seed"] = a.seed;
  s["initial_amplitude"] = a.amplitude;
  s["conserved_max_drift"] = cons_drift;
  s["mean_abs_C_initial"] = r.series.mean_abs_C.front();
  s["mean_abs_C_final"] = r.series.mean_abs_C.back();
  s["transient"] = {{"A", a.transient.A},
                    {"B", a.transient.B},
                    {"points", a.transient.points_per_axis * a.transient.points_per_axis},
                    {"t_min", tr.t_min},
                    {"min_ratio", tr.min_ratio},
                    {"plateau_ratio", tr.sum_norm.back() / tr.sum_norm.front()},
                    {"plateau_predicted", tr.plateau_predicted},
                    {"eigenvalues", {tr.lambda1, tr.lambda2}},
                    {"numerical_abscissa", tr.numerical_abscissa},
                    {"kreiss_constant", tr.kreiss_constant},
                    {"kreiss_z", {tr.kreiss_re, tr.kreiss_im}},
                    {"max_norm_expm", tr.max_norm_expm}};
  if (a.map)
    s["rate_map"] = {{"file", "rate_map.h5"},
                     {"A", {mo.A_min, mo.A_max, mo.n_A}},
                     {"A_minus_B", {mo.AmB_min, mo.AmB_max, mo.n_AmB}},
                     {"fit_runs", mo.fit_runs}};
  s["conventions"] = {
      {"time", "model time units (the paper gives none)"},
      {"rate_log10", "slope of log10 mean|C| over its longest linear region, decades per time unit (paper Fig. 6c)"},
      {"rate_ln", "rate_log10 * ln 10, e-folds per time unit"},
      {"rate_dispersion", "largest real part of the eigenvalues of the discretised operator, natural log, per time unit; >= 0 because B*P + A*C is conserved"},
      {"onset", "A*Dc - B*Dp > 0 or A > B (continuum predicate); onset_discrete: some grid mode grows"},
      {"z_boundary", "cell: ghost cell mirrors the boundary cell (DCT-II); node: mirror across the boundary node (DCT-I)"}};
  s["wall_s"] = r.wall_s;
  s["version"] = version_text();

  // ---- turing.h5 ----
  {
    io::H5Writer w(out.file("turing.h5"));
    write_series(w, "", r.series);
    if (euler) write_series(w, "exact/", ex.series);
    std::vector<double> st;
    std::vector<double> sp, sc;
    for (const auto& sn : r.snapshots) {
      st.push_back(sn.t);
      sp.insert(sp.end(), sn.fields.P.begin(), sn.fields.P.end());
      sc.insert(sc.end(), sn.fields.C.begin(), sn.fields.C.end());
    }
    const std::vector<std::size_t> sd = {st.size(), static_cast<std::size_t>(g.nx),
                                         static_cast<std::size_t>(g.ny), static_cast<std::size_t>(g.nz)};
    w.write("snapshots/time", std::span<const double>(st), {st.size()}, {"model time unit", "snapshot time"});
    w.write("snapshots/P", std::span<const double>(sp), sd, {"arb.", "polarisation P [time][x][y][z], z = 0 bottom"});
    w.write("snapshots/C", std::span<const double>(sc), sd, {"arb.", "charge C [time][x][y][z], z = 0 bottom"});
    // Dispersion relation of every distinct grid mode.
    std::vector<double> k2, rate;
    std::vector<std::int32_t> modes;
    for (int mx = 0; mx <= g.nx / 2; ++mx)
      for (int my = 0; my <= g.ny / 2; ++my)
        for (int mz = 0; mz < g.nz; ++mz) {
          const double kk = turing::kappa2(g, mx, my, mz);
          const auto e = turing::eigenvalues(turing::mode_matrix(p, kk));
          k2.push_back(kk);
          rate.push_back(e.lambda1.real());
          modes.insert(modes.end(), {mx, my, mz});
        }
    w.write("dispersion/kappa2", std::span<const double>(k2), {k2.size()},
            {"1/length^2", "eigenvalue of -Laplacian (discrete) of each distinct grid mode"});
    w.write("dispersion/rate", std::span<const double>(rate), {rate.size()},
            {"1/model time unit", "largest Re eigenvalue of J(kappa2) (k = 0: 0 and A - B)"});
    w.write("dispersion/mode", std::span<const std::int32_t>(modes), {k2.size(), 3},
            {"1", "mode numbers (mx, my, mz)"});
    w.write("transient/time", std::span<const double>(tr.t), {tr.t.size()}, {"model time unit", "time"});
    w.write("transient/sum_norm", std::span<const double>(tr.sum_norm), {tr.t.size()},
            {"arb.", "sum over the points of sqrt(P^2 + C^2), diffusion-free Eq. 4 (Fig. 5a)"});
    w.write("transient/sum_abs_P", std::span<const double>(tr.sum_abs_P), {tr.t.size()}, {"arb.", "sum |P|"});
    w.write("transient/sum_abs_C", std::span<const double>(tr.sum_abs_C), {tr.t.size()}, {"arb.", "sum |C|"});
    w.set_attr("transient", "A", a.transient.A);
    w.set_attr("transient", "B", a.transient.B);
    w.set_attr("transient", "numerical_abscissa", tr.numerical_abscissa);
    w.set_attr("transient", "kreiss_constant", tr.kreiss_constant);
    w.set_attr("/", "solver", r.solver);
    w.set_attr("/", "A", p.A);
    w.set_attr("/", "B", p.B);
    w.set_attr("/", "Dp", p.Dp);
    w.set_attr("/", "Dc", p.Dc);
    w.set_attr("/", "dx", g.dx);
    w.set_attr("/", "z_boundary", std::string(turing::to_string(g.z_boundary)));
    w.set_attr("/", "dt", r.dt);
    w.set_attr("/", "seed", static_cast<std::int64_t>(a.seed));
    w.set_attr("/", "rate_log10", fit.found ? fit.rate_log10 : std::nan(""));
    w.set_attr("/", "rate_dispersion", disp.rate);
    w.set_attr("/", "fit_window", std::vector<double>{fit.t_begin, fit.t_end});
    w.set_attr("/", "summary", s.dump());
    w.set_attr("/", "command_line", invocation());
    w.close();
  }
  if (a.map) write_map_h5(out.file("rate_map.h5"), map, p, g, mo);

  // ---- figures ----
  std::ostringstream title;
  title << r.solver << (euler ? " (dt = " + std::to_string(r.dt).substr(0, 6) + ")" : "") << ": A = " << p.A
        << ", A - B = " << p.A - p.B << ", Dp = " << p.Dp << ", Dc = " << p.Dc << ", " << g.nx << "x"
        << g.ny << "x" << g.nz;
  plot_turing_growth(out.file("mean_abs_C.png"), r, fit, disp.rate, euler ? &ex.series : nullptr, title.str());
  if (!r.snapshots.empty()) {
    std::ostringstream pt;
    pt << "Charge pattern at t = " << r.snapshots.back().t << " (" << title.str() << ")";
    plot_turing_pattern(out.file("pattern.png"), g, r.snapshots.back(), pt.str());
  }
  plot_turing_transient(out.file("transient.png"), tr, a.transient);
  if (a.map) {
    std::ostringstream mt;
    mt << "Rate map over (A, A - B): Dp = " << p.Dp << ", Dc = " << p.Dc << ", " << g.nx << "x" << g.ny
       << "x" << g.nz;
    plot_turing_rate_map(out.file("rate_map.png"), map, mt.str());
  }
  io::write_json(out.file("summary.json"), s);
  out.commit();
  std::fprintf(stderr,
               "turing: %s, rate_log10 = %.6g (window %g..%g), rate_dispersion = %.6g /time (%.6g decades), onset %s -> %s\n",
               r.solver.c_str(), fit.found ? fit.rate_log10 : std::nan(""), fit.t_begin, fit.t_end, disp.rate,
               disp.rate / constants::ln10, disp.onset_paper ? "yes" : "no", out.path().c_str());
}

const RegisterCommand reg{"turing", 40, [](CLI::App& app) {
  auto a = std::make_shared<TuringArgs>();
  auto* sub = app.add_subcommand(
      "turing",
      "linear reaction-diffusion (Turing) model of the paper, Eq. 4: exact spectral solver or the paper's "
      "Euler scheme, growth rate, dispersion relation, non-normal transient, rate map");
  add_out_options(sub, a->out);
  sub->add_option("--A", a->p.A, "polarisation growth rate A [1/time] (default: Fig. 5b)")->capture_default_str();
  sub->add_option("--B", a->p.B, "neutralisation rate B [1/time] (default: Fig. 5b, A - B = -0.0001)")->capture_default_str();
  sub->add_option("--Dp", a->p.Dp, "diffusivity of P [length^2/time]")->capture_default_str();
  sub->add_option("--Dc", a->p.Dc, "diffusivity of C [length^2/time]")->capture_default_str();
  sub->add_option("--nx", a->g.nx, "cells in x (periodic)")->capture_default_str();
  sub->add_option("--ny", a->g.ny, "cells in y (periodic)")->capture_default_str();
  sub->add_option("--nz", a->g.nz, "cells in z (no-flux bottom and top)")->capture_default_str();
  sub->add_option("--dx", a->g.dx, "grid spacing [length] (the paper gives none)")->capture_default_str();
  sub->add_option("--z-boundary", a->z_boundary,
                  "reading of the paper's 'free' top/bottom: cell (ghost cell mirrors the boundary cell) "
                  "or node (mirror across the boundary node)")->capture_default_str();
  sub->add_option("--solver", a->solver, "exact (FFT/DCT + 2x2 matrix exponentials) or euler (the paper's)")->capture_default_str();
  sub->add_option("--dt", a->euler.dt, "Euler time step (the paper's 0.5)")->capture_default_str();
  sub->add_flag("--allow-unstable", a->euler.allow_unstable, "run Euler beyond its stability limit");
  sub->add_option("--t-end", a->run.t_end, "end time [model time units]")->capture_default_str();
  sub->add_option("--n-out", a->run.n_out, "output intervals of the time series")->capture_default_str();
  sub->add_option("--snapshots", a->run.snapshot_times, "times of P, C snapshots (comma-separated; default: final)")
      ->delimiter(',');
  sub->add_option("--seed", a->seed, "seed of the initial P, C")->capture_default_str();
  sub->add_option("--amplitude", a->amplitude, "initial P, C uniform in [-amplitude, amplitude]")->capture_default_str();
  sub->add_option("--fit-tol", a->fit.tolerance_log10, "linear-region tolerance, RMS decades of log10 mean|C|")->capture_default_str();
  sub->add_option("--fit-min-change", a->fit.min_change_log10,
                  "least change of log10 mean|C| over the fitted region (excludes plateaus)")->capture_default_str();
  sub->add_option("--transient-A", a->transient.A, "A of the diffusion-free transient (Fig. 5a)")->capture_default_str();
  sub->add_option("--transient-B", a->transient.B, "B of the diffusion-free transient (Fig. 5a)")->capture_default_str();
  sub->add_option("--transient-t-end", a->transient.t_end, "end time of the transient")->capture_default_str();
  sub->add_flag("--map", a->map, "also write the rate map over (A, A - B): rate_map.h5, rate_map.png (Fig. 6c)");
  sub->add_option("--map-A", a->map_A, "A axis of the map LO:HI:N")->capture_default_str();
  sub->add_option("--map-AmB", a->map_AmB, "A - B axis of the map LO:HI:N")->capture_default_str();
  sub->add_flag("--map-fit", a->map_fit, "also run the exact solver at every map point and fit its rate");
  sub->add_option("--map-t-end", a->map_t_end, "t-end of the map runs (default: --t-end)");
  sub->callback([a] { run_turing(*a); });
}};

}  // namespace
}  // namespace selfcharge::app
