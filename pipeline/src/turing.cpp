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
#include "selfcharge/core/format.hpp"
#include "selfcharge/core/interrupt.hpp"
#include "selfcharge/io/h5.hpp"
#include "selfcharge/turing/dispersion.hpp"
#include "selfcharge/turing/pattern.hpp"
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

turing::Grid resolved_grid(const TuringOptions& o) {
  turing::Grid g = o.grid;
  if (g.dx == 0) g.dx = turing::resolved_dx(o.parameters, o.cells_per_wavelength, 1.0);
  return g;
}

bool TuringOptions::IsValid(std::string* error) const {
  std::string e;
  if (output.out_dir.empty()) return fail(error, "{out_dir} is empty");
  if (!std::isfinite(cells_per_wavelength) || !(cells_per_wavelength > 0))
    return fail(error, "{cells_per_wavelength} must be > 0");
  if (!(std::isfinite(transient_energy_ratio) && transient_energy_ratio > 0 && transient_energy_ratio < 1))
    return fail(error, "{transient_energy_ratio} must be in (0, 1)");
  if (!(std::isfinite(agreement_z) && agreement_z > 0)) return fail(error, "{agreement_z} must be > 0");
  if (scan_n < 0 || scan_n > 200) return fail(error, "{scan_A} needs 0..200 points");
  if (!std::isfinite(scan_A_min) || !std::isfinite(scan_A_max) || scan_A_min < 0 || scan_A_max < scan_A_min)
    return fail(error, "{scan_A} bounds must be finite, >= 0 and ordered LO <= HI");
  if (!parameters.IsValid(&e) || !resolved_grid(*this).IsValid(&e) || !run.IsValid(&e) || !rate_fit.IsValid(&e) ||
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

RateAgreement rate_agreement(const AsymptoticRate& f, double disp_ln, bool oscillatory, bool diverged,
                             double z) {
  RateAgreement a;
  const double disp = disp_ln / constants::ln10;
  a.rel_diff = std::nan("");
  a.diff_sigmas = std::nan("");
  char b[512];
  if (!f.found) {
    a.reason = diverged ? "euler_diverged" : "run_too_short";
    std::snprintf(b, sizeof b,
                  "no fitted rate: %s (the transient lasts until t = %.4g; a rate needs t_end >= %.4g); the "
                  "dispersion rate %.4g decades/unit is the prediction",
                  diverged ? "the Euler solution diverged" : "the run is too short", f.t_transient, f.min_t_end, disp);
    a.sentence = b;
    return a;
  }
  const double d = f.rate_log10 - disp;
  a.rel_diff = disp != 0 ? d / disp : std::nan("");
  a.diff_sigmas = f.rate_log10_stderr > 0 ? std::fabs(d) / f.rate_log10_stderr
                                          : (d == 0 ? 0.0 : std::numeric_limits<double>::infinity());
  a.agree = a.diff_sigmas <= z;
  if (a.agree) a.reason = "agree";
  else if (diverged) a.reason = "euler_diverged";
  else if (oscillatory) a.reason = "oscillatory";
  else if (std::isfinite(f.rate_log10_late) && std::fabs(f.rate_log10_late - disp) <= z * f.rate_log10_stderr)
    a.reason = "transient";
  else a.reason = "unexplained";
  std::snprintf(b, sizeof b, "fitted rate %.5g +- %.2g decades/unit %s the dispersion rate %.5g (difference %+.2f%%, %.1f sigma)%s",
                f.rate_log10, f.rate_log10_stderr, a.agree ? "agrees with" : "DIFFERS from", disp,
                100 * (std::isfinite(a.rel_diff) ? a.rel_diff : 0.0), a.diff_sigmas,
                a.reason == "transient"      ? ": the window still starts inside the transient (its later half agrees); run longer"
                : a.reason == "oscillatory"  ? ": the fastest mode is oscillatory, so mean|C| is not one exponential"
                : a.reason == "euler_diverged" ? ": the Euler solution diverged"
                : a.reason == "unexplained"  ? ": not explained by the transient, the run length or an oscillation"
                                             : "");
  a.sentence = b;
  return a;
}

namespace {

using turing::Grid;
using turing::Parameters;

io::Json linear_region_json(const fit::GrowthRate& f) {
  return io::Json{{"found", f.found},
                  {"rate_log10_per_unit", f.found ? f.rate_log10 : std::nan("")},
                  {"rate_ln_per_unit", f.found ? f.rate_ln : std::nan("")},
                  {"window", {f.t_begin, f.t_end}},
                  {"r2", f.r2},
                  {"rms_log10", f.rms_log10},
                  {"note", "the paper's Fig. 6c rule (longest straight part of log10 mean|C|); it depends on where the run ends"}};
}

io::Json fit_json(const AsymptoticRate& f) {
  const double n = std::nan("");
  return io::Json{{"found", f.found},
                  {"status", f.status},
                  {"model", "log10 mean|C| = a + r t - nu log10 t over [t_transient, t_end]"},
                  {"rate_log10_per_unit", f.found ? f.rate_log10 : n},
                  {"rate_ln_per_unit", f.found ? f.rate_log10 * constants::ln10 : n},
                  {"rate_log10_stderr_per_unit", f.found ? f.rate_log10_stderr : n},
                  {"rate_log10_lsq_stderr_per_unit", f.found ? f.rate_log10_lsq_stderr : n},
                  {"rate_log10_late_half_per_unit", f.found ? f.rate_log10_late : n},
                  {"nu", f.found ? f.nu : n},
                  {"t_transient", f.t_transient},
                  {"min_t_end", f.min_t_end},
                  {"window", {f.t_begin, f.t_end}},
                  {"points", f.points},
                  {"rms_log10", f.found ? f.rms_log10 : n}};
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
  w.write("rate_dispersion_ln_per_unit", std::span<const double>(m.rate_dispersion_ln), {nd, na},
          {"1/model time unit", "largest Re eigenvalue over all grid modes (natural log), >= 0"});
  w.write("rate_dispersion_log10_per_unit", std::span<const double>(m.rate_dispersion_log10), {nd, na},
          {"decades/model time unit", "rate_dispersion_ln_per_unit / ln 10: the model's prediction, comparable to fitted log10 slopes"});
  w.write("rate_nontrivial_ln_per_unit", std::span<const double>(m.rate_nontrivial_ln), {nd, na},
          {"1/model time unit", "largest Re eigenvalue except the conserved zero mode (negative: decay)"});
  w.write("onset", std::span<const std::uint8_t>(m.onset), {nd, na},
          {"1", "paper's onset predicate A*Dc - B*Dp > 0 or A > B (0 = violet no-growth region)"});
  w.write("onset_discrete", std::span<const std::uint8_t>(m.onset_discrete), {nd, na},
          {"1", "some grid mode grows (rate_nontrivial_ln_per_unit > 0)"});
  w.write("rate_fit_log10_per_unit", std::span<const double>(m.rate_fit_log10), {nd, na},
          {"decades/model time unit", "asymptotic rate fitted to log10 mean|C| of exact runs after the transient (NaN: not run or too short)"});
  w.write("rate_fit_log10_stderr_per_unit", std::span<const double>(m.rate_fit_log10_stderr), {nd, na},
          {"decades/model time unit", "standard error of rate_fit_log10_per_unit"});
  w.write("dx", std::span<const double>(m.dx), {nd, na}, {"length", "grid spacing of the point"});
  for (const char* d : {"rate_dispersion_ln_per_unit", "rate_dispersion_log10_per_unit", "rate_nontrivial_ln_per_unit",
                        "onset", "onset_discrete", "rate_fit_log10_per_unit", "rate_fit_log10_stderr_per_unit", "dx"}) {
    w.attach_scale(d, 0, "A_minus_B");
    w.attach_scale(d, 1, "A");
  }
  w.set_attr("/", "prediction", std::string("rate_dispersion_log10_per_unit"));
  w.set_attr("/", "Dp", base.Dp);
  w.set_attr("/", "Dc", base.Dc);
  w.set_attr("/", "nx", static_cast<std::int64_t>(g.nx));
  w.set_attr("/", "ny", static_cast<std::int64_t>(g.ny));
  w.set_attr("/", "nz", static_cast<std::int64_t>(g.nz));
  w.set_attr("/", "dx", g.dx);
  w.set_attr("/", "dx_rule", std::string(mo.cells_per_wavelength > 0 ? "resolved at every point (see /dx)" : "fixed"));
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
  AsymptoticRate exact_fit;
  io::Json json;
};
EulerCheck check_euler(const TuringOptions& o, const Grid& g, const turing::Fields& init, const turing::RunResult& r,
                       const AsymptoticRate& fit, double t_transient) {
  EulerCheck c;
  turing::RunOptions ro = o.run;
  ro.quiet = true;
  c.exact = turing::run_exact(o.parameters, g, init, r.series.t, ro);
  c.exact_fit = fit_asymptotic_rate(c.exact.series, t_transient);
  double max_rel = 0;
  for (std::size_t i = 0; i < r.series.t.size(); ++i)
    max_rel = std::max(max_rel, std::fabs(r.series.mean_abs_C[i] - c.exact.series.mean_abs_C[i]) /
                                    c.exact.series.mean_abs_C[i]);
  c.json = {{"max_rel_err_mean_abs_C", max_rel},
            {"exact_rate_fit_log10_per_unit", c.exact_fit.found ? c.exact_fit.rate_log10 : std::nan("")},
            {"rate_fit_log10_err_per_unit", fit.found && c.exact_fit.found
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
// The wavelength scan over A (Figs. 5b, c).
struct WavelengthScan {
  std::vector<double> A, measured, predicted_grid, predicted_continuum, rate_dispersion_ln;
  double AmB = 0;
};

struct Computed {
  bool euler = false;
  double dt_limit = 0, cons_drift = 0;
  Grid grid;  // dx resolved
  turing::TransientEnd transient_end;
  turing::ContinuumFastest continuum;
  double pattern_wavelength = 0;  // measured on the last snapshot
  turing::RunResult r;
  AsymptoticRate fit;
  fit::GrowthRate linear;
  RateAgreement agreement;
  WavelengthScan scan;
  turing::Dispersion disp;
  EulerCheck ec;
  turing::TransientResult tr;
  turing::RateMapOptions mo;
  turing::RateMap map;
};

Computed compute(const TuringOptions& o, const JobContext& ctx) {
  Computed c;
  const Parameters& p = o.parameters;
  c.grid = resolved_grid(o);
  const Grid& g = c.grid;
  const bool euler = c.euler = o.solver == TuringSolver::kEuler;
  c.dt_limit = turing::euler_dt_limit(p, g);
  const turing::Fields init = turing::random_initial_fields(g, o.seed, o.amplitude);
  c.disp = turing::dispersion(p, g);
  c.continuum = turing::continuum_fastest(p);
  c.transient_end = turing::transient_end(p, g, o.transient_energy_ratio);
  turing::RunOptions run_opt = o.run;
  run_opt.quiet = run_opt.quiet || ctx.quiet;
  c.r = euler ? turing::run_euler(p, g, init, o.euler, run_opt)
                                    : turing::run_exact(p, g, init, run_opt);
  // SIGINT/SIGTERM (core/interrupt.hpp) between stages and map points: the
  // solver runs of one stage are not cut (the paper's grid: < 1 s each).
  throw_if_interrupted("after the model run; nothing was written");
  c.fit = fit_asymptotic_rate(c.r.series, c.transient_end.t);
  c.linear = fit_series_rate(c.r.series, o.rate_fit);
  c.agreement = rate_agreement(c.fit, c.disp.rate, c.disp.oscillatory, c.r.diverged, o.agreement_z);
  if (!c.r.snapshots.empty()) c.pattern_wavelength = turing::pattern_wavelength(g, c.r.snapshots.back().fields.C);
  const turing::RunResult& r = c.r;
  if (!ctx.quiet && euler && !r.euler_stable)
    std::fprintf(stderr, "turing: warning: dt %g is beyond the Euler stability limit %.6g\n",
                 o.euler.dt, r.dt_limit);
  if (!ctx.quiet && r.diverged)
    std::fprintf(stderr, "turing: warning: the Euler solution overflowed at t = %g; series truncated\n",
                 r.series.t.empty() ? 0.0 : r.series.t.back());
  if (euler) c.ec = check_euler(o, g, init, r, c.fit, c.transient_end.t);
  if (o.scan_n > 0) {
    // Same grid, same initial field, A − B held: only A (and so B) moves.
    WavelengthScan& s = c.scan;
    s.AmB = p.A - p.B;
    const double lo = o.scan_A_max > 0 ? o.scan_A_min : 0.4 * p.A, hi = o.scan_A_max > 0 ? o.scan_A_max : 2.0 * p.A;
    const double t_last = r.series.t.empty() ? o.run.t_end : r.series.t.back();
    for (int i = 0; i < o.scan_n; ++i) {
      Parameters q = p;
      q.A = o.scan_n == 1 ? lo : lo + (hi - lo) * i / (o.scan_n - 1);
      q.B = q.A - s.AmB;
      if (q.B < 0) continue;
      const turing::Dispersion dq = turing::dispersion(q, g);
      const turing::ContinuumFastest cq = turing::continuum_fastest(q);
      turing::SpectralSolver solver(q, g, init);
      const turing::Fields f = solver.at(t_last);
      s.A.push_back(q.A);
      s.measured.push_back(turing::pattern_wavelength(g, f.C));
      s.predicted_grid.push_back(dq.kappa2 > 0 ? 2 * constants::pi / std::sqrt(dq.kappa2) : std::nan(""));
      s.predicted_continuum.push_back(cq.finite ? cq.wavelength : std::nan(""));
      s.rate_dispersion_ln.push_back(dq.rate_nontrivial);
      throw_if_interrupted("during the wavelength scan; nothing was written");
    }
  }
  c.tr = turing::nonnormal_transient(o.transient);
  c.mo = o.map_options;
  c.mo.run.quiet = c.mo.run.quiet || ctx.quiet;
  if (o.grid.dx == 0) c.mo.cells_per_wavelength = o.cells_per_wavelength;  // resolved at every point
  if (o.map)
    c.map = turing::rate_map(p, g, c.mo, [&](const Parameters& q, const Grid& gq, const turing::Series& s) {
      throw_if_interrupted("while computing the rate map; nothing was written");
      const AsymptoticRate f = fit_asymptotic_rate(s, turing::transient_end(q, gq, o.transient_energy_ratio).t);
      const double nan = std::numeric_limits<double>::quiet_NaN();
      return turing::SeriesRateValue{f.found ? f.rate_log10 : nan, f.found ? f.rate_log10_stderr : nan};
    });
  c.cons_drift = conservation_drift(r.series);
  throw_if_interrupted("before writing the outputs; nothing was written");
  return c;
}


io::Json summary_json(const TuringOptions& o, const Computed& c) {
  const Parameters& p = o.parameters;
  const Grid& g = c.grid;
  const double nan = std::nan("");
  // docs/contract.md keys first. Every rate key names its base (log10: decades,
  // ln: e-folds) and its time unit (per_unit: per model time unit).
  io::Json s;
  s["rate_fit_log10_per_unit"] = c.fit.found ? c.fit.rate_log10 : nan;
  s["rate_fit_log10_stderr_per_unit"] = c.fit.found ? c.fit.rate_log10_stderr : nan;
  s["rate_dispersion_ln_per_unit"] = c.disp.rate;
  s["rate_dispersion_log10_per_unit"] = c.disp.rate / constants::ln10;
  s["rate_fit_vs_dispersion"] = {{"agree", c.agreement.agree},
                                 {"rel_diff", c.agreement.rel_diff},
                                 {"diff_sigmas", c.agreement.diff_sigmas},
                                 {"z", o.agreement_z},
                                 {"reason", c.agreement.reason},
                                 {"sentence", c.agreement.sentence}};
  s["prediction"] = "rate_dispersion_log10_per_unit";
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
  s["rate_fit_ln_per_unit"] = c.fit.found ? c.fit.rate_log10 * constants::ln10 : nan;
  s["fit"] = fit_json(c.fit);
  s["fit_window"] = {c.fit.t_begin, c.fit.t_end};
  s["linear_region"] = linear_region_json(c.linear);
  s["transient_end"] = {{"t", c.transient_end.t},
                        {"energy_ratio", c.transient_end.energy_ratio},
                        {"energy_ratio_at_0", c.transient_end.ratio_at_zero}};
  const double wl = c.disp.kappa2 > 0 ? 2 * constants::pi / std::sqrt(c.disp.kappa2) : nan;
  s["dispersion"] = {{"rate_ln_per_unit", c.disp.rate},
                     {"rate_nontrivial_ln_per_unit", c.disp.rate_nontrivial},
                     {"rate_next_ln_per_unit", c.disp.rate_next},
                     {"fastest_mode", {c.disp.mx, c.disp.my, c.disp.mz}},
                     {"fastest_kappa2", c.disp.kappa2},
                     {"fastest_wavelength", wl},
                     {"continuum_fastest_wavelength", c.continuum.finite ? c.continuum.wavelength : nan},
                     {"continuum_rate_ln_per_unit", c.continuum.rate_ln},
                     {"oscillatory", c.disp.oscillatory},
                     {"onset_paper", c.disp.onset_paper},
                     {"onset_discrete", c.disp.onset_discrete}};
  const double cells = wl / g.dx;
  s["pattern"] = {{"cells_per_fastest_wavelength", cells},
                  {"resolved", std::isfinite(cells) ? io::Json(cells >= 4) : io::Json(nullptr)},
                  {"measured_wavelength", std::isfinite(c.pattern_wavelength) ? io::Json(c.pattern_wavelength) : io::Json(nullptr)},
                  {"note", "measured: 2 pi / sqrt of the power-weighted mean kappa^2 of the last snapshot of C"}};
  if (!c.scan.A.empty())
    s["wavelength_scan"] = {{"A_minus_B", c.scan.AmB},
                            {"A", c.scan.A},
                            {"measured", c.scan.measured},
                            {"predicted_grid", c.scan.predicted_grid},
                            {"predicted_continuum", c.scan.predicted_continuum},
                            {"figure", "wavelength.png"}};
  s["onset_discrete"] = c.disp.onset_discrete;
  s["parameters"] = {{"A", p.A}, {"B", p.B}, {"A_minus_B", p.A - p.B}, {"Dp", p.Dp}, {"Dc", p.Dc}};
  s["grid"] = {{"nx", g.nx}, {"ny", g.ny}, {"nz", g.nz}, {"dx", g.dx},
               {"dx_rule", o.grid.dx == 0 ? "resolved: " + format_number(o.cells_per_wavelength) +
                                                " cells per continuum fastest wavelength"
                                          : std::string("given")},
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
                     {"fit_runs", c.mo.fit_runs},
                     {"dx", c.mo.cells_per_wavelength > 0 ? "resolved at every point" : "the run's"},
                     {"prediction", "rate_dispersion_log10_per_unit"}};
  s["conventions"] = {
      {"time", "model time units (the paper gives none); _per_unit = per model time unit"},
      {"log10", "decades of mean|C|; ln: e-folds; rate_ln = rate_log10 * ln 10"},
      {"rate_fit_log10_per_unit", "asymptotic rate r of log10 mean|C| = a + r t - nu log10 t fitted after the non-normal transient; does not depend on where the run ends"},
      {"rate_dispersion_ln_per_unit", "largest real part of the eigenvalues of the discretised operator; >= 0 because B*P + A*C is conserved; the model's prediction (maps use it)"},
      {"linear_region", "the paper's Fig. 6c straight-line slope; depends on the run's end"},
      {"onset", "A*Dc - B*Dp > 0 or A > B (continuum predicate); onset_discrete: some grid mode grows"},
      {"z_boundary", "cell: ghost cell mirrors the boundary cell (DCT-II); node: mirror across the boundary node (DCT-I)"}};
  s["wall_s"] = c.r.wall_s;
  s["version"] = version_text();

  return s;
}

void write_turing_h5(const std::filesystem::path& path, const TuringOptions& o, const Computed& c,
                     const io::Json& s, const JobContext& ctx) {
  const Parameters& p = o.parameters;
  const Grid& g = c.grid;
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
    w.set_attr("/", "rate_fit_log10_per_unit", c.fit.found ? c.fit.rate_log10 : std::nan(""));
    w.set_attr("/", "rate_dispersion_ln_per_unit", c.disp.rate);
    w.set_attr("/", "fit_window", std::vector<double>{c.fit.t_begin, c.fit.t_end});
    w.set_attr("/", "summary", s.dump());
    w.set_attr("/", "command_line", ctx.command_line);
    w.close();
  }
}

void write_figures(const OutputDir& out, const TuringOptions& o, const Computed& c) {
  const Parameters& p = o.parameters;
  const Grid& g = c.grid;
  std::ostringstream title;
  title << c.r.solver << (c.euler ? " (dt = " + std::to_string(c.r.dt).substr(0, 6) + ")" : "") << ": A = " << p.A
        << ", A - B = " << p.A - p.B << ", Dp = " << p.Dp << ", Dc = " << p.Dc << ", " << g.nx << "x"
        << g.ny << "x" << g.nz;
  plot_turing_growth(out.file("mean_abs_C.png"), c.r, c.fit, c.linear, c.disp.rate,
                     c.euler ? &c.ec.exact.series : nullptr, title.str());
  if (!c.r.snapshots.empty()) {
    std::ostringstream pt;
    const double cells = c.disp.kappa2 > 0 ? 2 * constants::pi / std::sqrt(c.disp.kappa2) / g.dx : std::nan("");
    pt << "Charge pattern at t = " << c.r.snapshots.back().t << " (" << title.str() << ", dx = " << format_number(g.dx)
       << "): fastest wavelength " << format_number(std::round(cells * 100) / 100) << " cells"
       << (std::isfinite(cells) && cells < 4 ? " - UNDER-RESOLVED (< 4 cells)" : "");
    plot_turing_pattern(out.file("pattern.png"), g, c.r.snapshots.back(), pt.str());
  }
  plot_turing_transient(out.file("transient.png"), c.tr, o.transient);
  if (!c.scan.A.empty()) {
    std::ostringstream wt;
    wt << "Pattern wavelength against A (A - B = " << c.scan.AmB << ", " << g.nx << "x" << g.ny << "x" << g.nz
       << ", dx = " << format_number(g.dx) << ", t = " << (c.r.series.t.empty() ? 0.0 : c.r.series.t.back()) << ")";
    plot_turing_wavelength(out.file("wavelength.png"), c.scan.A, c.scan.measured, c.scan.predicted_grid,
                           c.scan.predicted_continuum, g.dx, p.A, wt.str());
  }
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
  if (!ctx.quiet) {
    std::fprintf(stderr,
                 "turing: %s, dx = %.4g (fastest wavelength %.3g cells), fitted rate %.6g +- %.2g decades/unit "
                 "(window %g..%g), dispersion rate %.6g decades/unit (%.6g /unit ln), onset %s -> %s\n",
                 c.r.solver.c_str(), c.grid.dx,
                 c.disp.kappa2 > 0 ? 2 * constants::pi / std::sqrt(c.disp.kappa2) / c.grid.dx : std::nan(""),
                 c.fit.found ? c.fit.rate_log10 : std::nan(""), c.fit.found ? c.fit.rate_log10_stderr : std::nan(""),
                 c.fit.t_begin, c.fit.t_end, c.disp.rate / constants::ln10, c.disp.rate,
                 c.disp.onset_paper ? "yes" : "no", out.path().c_str());
    if (!c.agreement.agree) std::fprintf(stderr, "turing: warning: %s\n", c.agreement.sentence.c_str());
  }
  TuringResult res;
  res.rate = c.fit;
  res.linear_region = c.linear;
  res.agreement = c.agreement;
  res.rate_dispersion_ln = c.disp.rate;
  res.onset = c.disp.onset_paper;
  res.summary = s;
  return res;
}


}  // namespace selfcharge::pipeline
