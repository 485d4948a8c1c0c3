// The turing job (turing.hpp): run, growth rate, dispersion, transient, map;
// then summary.json, turing.h5, rate_map.h5 and the figures.
#include "selfcharge/pipeline/turing.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/constants.hpp"
#include "selfcharge/core/enum_names.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/interrupt.hpp"
#include "selfcharge/io/h5.hpp"
#include "selfcharge/turing/dispersion.hpp"
#include "turing_plots.hpp"

namespace selfcharge::pipeline {

namespace {
constexpr EnumName<TuringSolver> kSolverNames[] = {{TuringSolver::kExact, "exact"},
                                                   {TuringSolver::kEuler, "euler"}};
bool fail(std::string* error, const std::string& m) {
  if (error) *error = m;
  return false;
}
}  // namespace

const char* to_string(TuringSolver s) { return enum_name(kSolverNames, s); }
TuringSolver turing_solver_from_string(const std::string& s) {
  return enum_from_name(kSolverNames, s, "solver");
}

bool TuringOptions::IsValid(std::string* error) const {
  std::string e;
  if (output.out_dir.empty()) return fail(error, "{out_dir} is empty");
  if (!parameters.IsValid(&e) || !grid.IsValid(&e) || !run.IsValid(&e) || !rate_fit.IsValid(&e) ||
      !transient.IsValid(&e))
    return fail(error, e);
  if (!(std::isfinite(amplitude) && amplitude > 0))
    return fail(error, "{amplitude} must be > 0 (got " + std::to_string(amplitude) + ")");
  if (solver == TuringSolver::kEuler && !euler.IsValid(&e)) return fail(error, e);
  if (map && !map_options.IsValid(&e)) return fail(error, e);
  return true;
}

fit::GrowthRate fit_series_rate(const turing::Series& s, const fit::GrowthRateOptions& o) {
  std::vector<double> t, ly;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    const double y = s.mean_abs_C[i];
    if (!(y > 0) || !std::isfinite(y)) break;  // log10 undefined from here on
    t.push_back(s.t[i]);
    ly.push_back(std::log10(y));
  }
  if (t.size() < o.min_points) return fit::GrowthRate{};
  return fit::fit_growth_rate(t, ly, o);
}

namespace {

using turing::Grid;
using turing::Parameters;

io::Json series_stats(const fit::GrowthRate& f) {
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
  for (const char* d : {"mean_abs_C", "mean_abs_P", "conserved_mean"}) w.attach_scale(grp + d, 0, grp + "time");
}

void write_map_h5(const std::filesystem::path& path, const turing::RateMap& m, const Parameters& base,
                  const Grid& g, const turing::RateMapOptions& mo, const std::string& command_line) {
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
  for (const char* d : {"rate_dispersion_ln", "rate_dispersion_log10", "rate_nontrivial_ln", "onset",
                        "onset_discrete", "rate_fit_log10"}) {
    w.attach_scale(d, 0, "A_minus_B");
    w.attach_scale(d, 1, "A");
  }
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
  w.set_attr("/", "command_line", command_line);
  w.close();
}


// The Euler run's error against the exact solution of the same discrete system.
struct EulerCheck {
  turing::RunResult exact;
  fit::GrowthRate exact_fit;
  io::Json json;
};
EulerCheck check_euler(const TuringOptions& o, const turing::Fields& init, const turing::RunResult& r,
                       const fit::GrowthRate& fit) {
  EulerCheck c;
  turing::RunOptions ro = o.run;
  ro.quiet = true;
  c.exact = turing::run_exact(o.parameters, o.grid, init, r.series.t, ro);
  c.exact_fit = fit_series_rate(c.exact.series, o.rate_fit);
  double max_rel = 0;
  for (std::size_t i = 0; i < r.series.t.size(); ++i)
    max_rel = std::max(max_rel, std::fabs(r.series.mean_abs_C[i] - c.exact.series.mean_abs_C[i]) /
                                    c.exact.series.mean_abs_C[i]);
  c.json = {{"max_rel_err_mean_abs_C", max_rel},
            {"exact_rate_log10", c.exact_fit.found ? c.exact_fit.rate_log10 : std::nan("")},
            {"rate_log10_err", fit.found && c.exact_fit.found
                                   ? fit.rate_log10 - c.exact_fit.rate_log10
                                   : std::nan("")}};
  return c;
}

// Largest drift of the conserved mean of B·P + A·C over the run.
double conservation_drift(const turing::Series& s) {
  double drift = 0;
  for (double v : s.conserved) drift = std::max(drift, std::fabs(v - s.conserved.front()));
  return drift;
}

// Everything the job computes, before any output is written.
struct Computed {
  bool euler = false;
  double dt_limit = 0, cons_drift = 0;
  turing::RunResult r;
  fit::GrowthRate fit;
  turing::Dispersion disp;
  EulerCheck ec;
  turing::TransientResult tr;
  turing::RateMapOptions mo;
  turing::RateMap map;
};

Computed compute(const TuringOptions& o, const JobContext& ctx) {
  Computed c;
  const Parameters& p = o.parameters;
  const Grid& g = o.grid;
  const bool euler = c.euler = o.solver == TuringSolver::kEuler;
  c.dt_limit = turing::euler_dt_limit(p, g);
  const turing::Fields init = turing::random_initial_fields(g, o.seed, o.amplitude);
  c.disp = turing::dispersion(p, g);
  turing::RunOptions run_opt = o.run;
  run_opt.quiet = run_opt.quiet || ctx.quiet;
  c.r = euler ? turing::run_euler(p, g, init, o.euler, run_opt)
                                    : turing::run_exact(p, g, init, run_opt);
  // SIGINT/SIGTERM (core/interrupt.hpp) between stages and map points: the
  // solver runs of one stage are not cut (the paper's grid: < 1 s each).
  throw_if_interrupted("after the model run; nothing was written");
  c.fit = fit_series_rate(c.r.series, o.rate_fit);
  const turing::RunResult& r = c.r;
  if (!ctx.quiet && euler && !r.euler_stable)
    std::fprintf(stderr, "turing: warning: dt %g is beyond the Euler stability limit %.6g\n",
                 o.euler.dt, r.dt_limit);
  if (!ctx.quiet && r.diverged)
    std::fprintf(stderr, "turing: warning: the Euler solution overflowed at t = %g; series truncated\n",
                 r.series.t.empty() ? 0.0 : r.series.t.back());
  if (euler) c.ec = check_euler(o, init, r, c.fit);
  c.tr = turing::nonnormal_transient(o.transient);
  c.mo = o.map_options;
  c.mo.run.quiet = c.mo.run.quiet || ctx.quiet;
  if (o.map)
    c.map = turing::rate_map(p, g, c.mo, [&](const turing::Series& s) {
      throw_if_interrupted("while computing the rate map; nothing was written");
      const fit::GrowthRate f = fit_series_rate(s, o.rate_fit);
      return f.found ? f.rate_log10 : std::numeric_limits<double>::quiet_NaN();
    });
  c.cons_drift = conservation_drift(r.series);
  throw_if_interrupted("before writing the outputs; nothing was written");
  return c;
}


io::Json summary_json(const TuringOptions& o, const Computed& c) {
  const Parameters& p = o.parameters;
  const Grid& g = o.grid;
  // docs/contract.md keys first.
  io::Json s;
  s["rate_log10"] = c.fit.found ? c.fit.rate_log10 : std::nan("");
  s["rate_dispersion"] = c.disp.rate;
  s["onset"] = c.disp.onset_paper;
  s["solver"] = c.r.solver;
  if (c.euler) {
    s["euler_stable"] = c.r.euler_stable;
    s["dt_limit"] = c.r.dt_limit;
    s["dt"] = c.r.dt;
    s["steps"] = c.r.steps;
    s["diverged"] = c.r.diverged;
    s["euler_vs_exact"] = c.ec.json;
  } else {
    s["dt_limit"] = c.dt_limit;  // what Euler would need for these parameters
  }
  s["rate_ln"] = c.fit.found ? c.fit.rate_ln : std::nan("");
  s["rate_dispersion_log10"] = c.disp.rate / constants::ln10;
  s["fit"] = series_stats(c.fit);
  s["fit_window"] = {c.fit.t_begin, c.fit.t_end};
  s["dispersion"] = {{"rate_ln", c.disp.rate},
                     {"rate_nontrivial_ln", c.disp.rate_nontrivial},
                     {"rate_next_ln", c.disp.rate_next},
                     {"fastest_mode", {c.disp.mx, c.disp.my, c.disp.mz}},
                     {"fastest_kappa2", c.disp.kappa2},
                     {"fastest_wavelength", c.disp.kappa2 > 0 ? 2 * constants::pi / std::sqrt(c.disp.kappa2) : std::nan("")},
                     {"oscillatory", c.disp.oscillatory},
                     {"onset_paper", c.disp.onset_paper},
                     {"onset_discrete", c.disp.onset_discrete}};
  s["onset_discrete"] = c.disp.onset_discrete;
  s["parameters"] = {{"A", p.A}, {"B", p.B}, {"A_minus_B", p.A - p.B}, {"Dp", p.Dp}, {"Dc", p.Dc}};
  s["grid"] = {{"nx", g.nx}, {"ny", g.ny}, {"nz", g.nz}, {"dx", g.dx},
               {"z_boundary", turing::to_string(g.z_boundary)}};
  s["t_end"] = c.r.series.t.empty() ? 0.0 : c.r.series.t.back();
  s["n_out"] = o.run.n_out;
  s["seed"] = o.seed;
  s["initial_amplitude"] = o.amplitude;
  s["conserved_max_drift"] = c.cons_drift;
  s["mean_abs_C_initial"] = c.r.series.mean_abs_C.front();
  s["mean_abs_C_final"] = c.r.series.mean_abs_C.back();
  s["transient"] = {{"A", o.transient.A},
                    {"B", o.transient.B},
                    {"points", o.transient.points_per_axis * o.transient.points_per_axis},
                    {"t_min", c.tr.t_min},
                    {"min_ratio", c.tr.min_ratio},
                    {"plateau_ratio", c.tr.sum_norm.back() / c.tr.sum_norm.front()},
                    {"plateau_predicted", c.tr.plateau_predicted},
                    {"eigenvalues", {c.tr.lambda1, c.tr.lambda2}},
                    {"numerical_abscissa", c.tr.numerical_abscissa},
                    {"kreiss_constant", c.tr.kreiss_constant},
                    {"kreiss_z", {c.tr.kreiss_re, c.tr.kreiss_im}},
                    {"max_norm_expm", c.tr.max_norm_expm}};
  if (o.map)
    s["rate_map"] = {{"file", "rate_map.h5"},
                     {"A", {c.mo.A_min, c.mo.A_max, c.mo.n_A}},
                     {"A_minus_B", {c.mo.AmB_min, c.mo.AmB_max, c.mo.n_AmB}},
                     {"fit_runs", c.mo.fit_runs}};
  s["conventions"] = {
      {"time", "model time units (the paper gives none)"},
      {"rate_log10", "slope of log10 mean|C| over its longest linear region, decades per time unit (paper Fig. 6c)"},
      {"rate_ln", "rate_log10 * ln 10, e-folds per time unit"},
      {"rate_dispersion", "largest real part of the eigenvalues of the discretised operator, natural log, per time unit; >= 0 because B*P + A*C is conserved"},
      {"onset", "A*Dc - B*Dp > 0 or A > B (continuum predicate); onset_discrete: some grid mode grows"},
      {"z_boundary", "cell: ghost cell mirrors the boundary cell (DCT-II); node: mirror across the boundary node (DCT-I)"}};
  s["wall_s"] = c.r.wall_s;
  s["version"] = version_text();

  return s;
}

void write_turing_h5(const std::filesystem::path& path, const TuringOptions& o, const Computed& c,
                     const io::Json& s, const JobContext& ctx) {
  const Parameters& p = o.parameters;
  const Grid& g = o.grid;
  {
    io::H5Writer w(path);
    write_series(w, "", c.r.series);
    if (c.euler) write_series(w, "exact/", c.ec.exact.series);
    std::vector<double> st;
    std::vector<double> sp, sc;
    for (const auto& sn : c.r.snapshots) {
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
    for (const auto& m : turing::dispersion_modes(p, g)) {
      k2.push_back(m.kappa2);
      rate.push_back(m.rate);
      modes.insert(modes.end(), {m.mx, m.my, m.mz});
    }
    w.write("dispersion/kappa2", std::span<const double>(k2), {k2.size()},
            {"1/length^2", "eigenvalue of -Laplacian (discrete) of each distinct grid mode"});
    w.write("dispersion/rate", std::span<const double>(rate), {rate.size()},
            {"1/model time unit", "largest Re eigenvalue of J(kappa2) (k = 0: 0 and A - B)"});
    w.write("dispersion/mode", std::span<const std::int32_t>(modes), {k2.size(), 3},
            {"1", "mode numbers (mx, my, mz)"});
    std::vector<double> cx(static_cast<std::size_t>(g.nx)), cy(static_cast<std::size_t>(g.ny)),
        cz(static_cast<std::size_t>(g.nz));
    for (std::size_t i = 0; i < cx.size(); ++i) cx[i] = (static_cast<double>(i) + 0.5) * g.dx;
    for (std::size_t i = 0; i < cy.size(); ++i) cy[i] = (static_cast<double>(i) + 0.5) * g.dx;
    for (std::size_t i = 0; i < cz.size(); ++i) cz[i] = (static_cast<double>(i) + 0.5) * g.dx;
    w.write("snapshots/x", std::span<const double>(cx), {cx.size()}, {"length", "cell centre x"});
    w.write("snapshots/y", std::span<const double>(cy), {cy.size()}, {"length", "cell centre y"});
    w.write("snapshots/z", std::span<const double>(cz), {cz.size()}, {"length", "cell centre z (0: bottom)"});
    for (const char* d : {"snapshots/P", "snapshots/C"}) {
      w.attach_scale(d, 0, "snapshots/time");
      w.attach_scale(d, 1, "snapshots/x");
      w.attach_scale(d, 2, "snapshots/y");
      w.attach_scale(d, 3, "snapshots/z");
    }
    w.write("transient/time", std::span<const double>(c.tr.t), {c.tr.t.size()}, {"model time unit", "time"});
    w.write("transient/sum_norm", std::span<const double>(c.tr.sum_norm), {c.tr.t.size()},
            {"arb.", "sum over the points of sqrt(P^2 + C^2), diffusion-free Eq. 4 (Fig. 5a)"});
    w.write("transient/sum_abs_P", std::span<const double>(c.tr.sum_abs_P), {c.tr.t.size()}, {"arb.", "sum |P|"});
    w.write("transient/sum_abs_C", std::span<const double>(c.tr.sum_abs_C), {c.tr.t.size()}, {"arb.", "sum |C|"});
    for (const char* d : {"transient/sum_norm", "transient/sum_abs_P", "transient/sum_abs_C"})
      w.attach_scale(d, 0, "transient/time");
    w.set_attr("transient", "A", o.transient.A);
    w.set_attr("transient", "B", o.transient.B);
    w.set_attr("transient", "numerical_abscissa", c.tr.numerical_abscissa);
    w.set_attr("transient", "kreiss_constant", c.tr.kreiss_constant);
    w.set_attr("/", "solver", c.r.solver);
    w.set_attr("/", "A", p.A);
    w.set_attr("/", "B", p.B);
    w.set_attr("/", "Dp", p.Dp);
    w.set_attr("/", "Dc", p.Dc);
    w.set_attr("/", "dx", g.dx);
    w.set_attr("/", "z_boundary", std::string(turing::to_string(g.z_boundary)));
    w.set_attr("/", "dt", c.r.dt);
    w.set_attr("/", "seed", static_cast<std::int64_t>(o.seed));
    w.set_attr("/", "rate_log10", c.fit.found ? c.fit.rate_log10 : std::nan(""));
    w.set_attr("/", "rate_dispersion", c.disp.rate);
    w.set_attr("/", "fit_window", std::vector<double>{c.fit.t_begin, c.fit.t_end});
    w.set_attr("/", "summary", s.dump());
    w.set_attr("/", "command_line", ctx.command_line);
    w.close();
  }
}

void write_figures(const OutputDir& out, const TuringOptions& o, const Computed& c) {
  const Parameters& p = o.parameters;
  const Grid& g = o.grid;
  std::ostringstream title;
  title << c.r.solver << (c.euler ? " (dt = " + std::to_string(c.r.dt).substr(0, 6) + ")" : "") << ": A = " << p.A
        << ", A - B = " << p.A - p.B << ", Dp = " << p.Dp << ", Dc = " << p.Dc << ", " << g.nx << "x"
        << g.ny << "x" << g.nz;
  plot_turing_growth(out.file("mean_abs_C.png"), c.r, c.fit, c.disp.rate,
                     c.euler ? &c.ec.exact.series : nullptr, title.str());
  if (!c.r.snapshots.empty()) {
    std::ostringstream pt;
    pt << "Charge pattern at t = " << c.r.snapshots.back().t << " (" << title.str() << ")";
    plot_turing_pattern(out.file("pattern.png"), g, c.r.snapshots.back(), pt.str());
  }
  plot_turing_transient(out.file("transient.png"), c.tr, o.transient);
  if (o.map) {
    std::ostringstream mt;
    mt << "Rate map over (A, A - B): Dp = " << p.Dp << ", Dc = " << p.Dc << ", " << g.nx << "x" << g.ny
       << "x" << g.nz;
    plot_turing_rate_map(out.file("rate_map.png"), c.map, mt.str());
  }
}

}  // namespace

TuringResult run_turing(const TuringOptions& o, const JobContext& ctx) {
  std::string err;
  if (!o.IsValid(&err)) throw InputError(err);
  // Refuse an unstable Euler step before creating the output directory.
  if (o.solver == TuringSolver::kEuler) turing::check_euler_step(o.parameters, o.grid, o.euler);
  OutputDir out(o.output.out_dir, o.output.force);
  const Computed c = compute(o, ctx);
  const io::Json s = summary_json(o, c);
  write_turing_h5(out.file("turing.h5"), o, c, s, ctx);
  if (o.map) write_map_h5(out.file("rate_map.h5"), c.map, o.parameters, o.grid, c.mo, ctx.command_line);
  write_figures(out, o, c);
  throw_if_interrupted("while writing the outputs; summary.json was not written");
  io::write_json(out.file("summary.json"), s);
  out.commit();
  if (!ctx.quiet)
    std::fprintf(stderr,
                 "turing: %s, rate_log10 = %.6g (window %g..%g), rate_dispersion = %.6g /time (%.6g "
                 "decades), onset %s -> %s\n",
                 c.r.solver.c_str(), c.fit.found ? c.fit.rate_log10 : std::nan(""), c.fit.t_begin, c.fit.t_end,
                 c.disp.rate, c.disp.rate / constants::ln10, c.disp.onset_paper ? "yes" : "no",
                 out.path().c_str());
  TuringResult res;
  res.rate = c.fit;
  res.rate_dispersion_ln = c.disp.rate;
  res.onset = c.disp.onset_paper;
  res.summary = s;
  return res;
}


}  // namespace selfcharge::pipeline
