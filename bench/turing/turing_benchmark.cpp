// Speed against error: the paper's Euler scheme at dt = 0.5, 0.1, 0.01, 0.001
// against the exact spectral solver, on the paper's 20 × 20 × 10 grid.
//
//   fig5b   A = 0.0005, B = 0.0006 (Fig. 5b pattern run), Dp = 1e−5, Dc = 4e−5,
//           t_end = 2e4: wall time, max relative error of C̄(t) over the 201
//           outputs, and the error of the growth rate (LS slope of log10 C̄
//           over the exact run's fitted window, so the window choice cancels).
//   fig5a   A = 2.25, B = 6.25 (the transient's rates) with the same
//           diffusivities, t_end = 50: dt = 0.5 sits just beyond the limit
//           (0.49999…), run with allow_unstable; C̄ error only (no growth
//           region within t_end).
//
// Each Euler configuration runs once (Iterations(1)); the exact solver is
// repeated. Every result is checked against the exact solution outside the
// timed region (OpenCV-style sanity check) and a markdown table is printed at
// the end: the one in docs/turing.md.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "selfcharge/pipeline/turing.hpp"
#include "selfcharge/turing/dispersion.hpp"
#include "selfcharge/turing/solvers.hpp"

namespace st = selfcharge::turing;

namespace {

struct Case {
  std::string name;
  st::Parameters p;
  st::Grid g;
  double t_end;
  bool fit_rate;
};

const Case& get_case(int i) {
  static const std::vector<Case> cases = [] {
    std::vector<Case> c;
    c.push_back({"fig5b", st::Parameters{0.0005, 0.0006, 1e-5, 4e-5}, st::Grid{}, 2e4, true});
    c.push_back({"fig5a", st::Parameters{2.25, 6.25, 1e-5, 4e-5}, st::Grid{}, 50.0, false});
    return c;
  }();
  return cases[static_cast<std::size_t>(i)];
}

struct Row {
  std::string case_name, solver;
  double dt = 0, wall_s = 0, cpu_s = 0, max_rel_err_C = 0, rate_log10 = NAN, rate_rel_err = NAN;
  std::uint64_t steps = 0;
  bool stable = true;
};
std::vector<Row>& rows() {
  static std::vector<Row> r;
  return r;
}

st::RunOptions run_options(const Case& c) {
  st::RunOptions ro;
  ro.t_end = c.t_end;
  ro.n_out = 200;
  ro.quiet = true;
  return ro;
}

// Least-squares slope of log10 C̄ over [t0, t1].
double ls_slope(const st::Series& s, double t0, double t1) {
  double n = 0, mt = 0, my = 0;
  for (std::size_t i = 0; i < s.t.size(); ++i)
    if (s.t[i] >= t0 && s.t[i] <= t1) n += 1, mt += s.t[i], my += std::log10(s.mean_abs_C[i]);
  mt /= n;
  my /= n;
  double ctt = 0, cty = 0;
  for (std::size_t i = 0; i < s.t.size(); ++i)
    if (s.t[i] >= t0 && s.t[i] <= t1) {
      ctt += (s.t[i] - mt) * (s.t[i] - mt);
      cty += (s.t[i] - mt) * (std::log10(s.mean_abs_C[i]) - my);
    }
  return cty / ctt;
}

// Exact reference at the output times of an Euler run with step dt.
st::RunResult reference(const Case& c, const st::Fields& init, double dt) {
  const st::RunOptions ro = run_options(c);
  return st::run_exact(c.p, c.g, init, st::output_times(c.t_end, ro.n_out, dt), ro);
}

void BM_TuringExact(benchmark::State& state) {
  const Case& c = get_case(static_cast<int>(state.range(0)));
  const st::Fields init = st::random_initial_fields(c.g, 1);
  const std::vector<double> times = st::output_times(c.t_end, 200, 0.5);
  st::RunResult r;
  double best = 1e300, best_cpu = 1e300;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    r = st::run_exact(c.p, c.g, init, times, run_options(c));
    best_cpu = std::min(best_cpu, static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    benchmark::DoNotOptimize(r.series.mean_abs_C.data());
  }
  // Sanity: conservation of B·P + A·C to rounding.
  double drift = 0, scale = 0;
  for (std::size_t i = 0; i < r.series.t.size(); ++i) {
    drift = std::max(drift, std::fabs(r.series.conserved[i] - r.series.conserved[0]));
    scale = std::max(scale, r.series.mean_abs_C[i]);
  }
  if (drift > 1e-12 * scale) state.SkipWithError("exact solver does not conserve B*P + A*C");
  Row row;
  row.case_name = c.name;
  row.solver = "exact";
  row.wall_s = best;
  row.cpu_s = best_cpu;
  if (c.fit_rate) {
    const selfcharge::fit::GrowthRate f = selfcharge::pipeline::fit_series_rate(r.series, {});
    row.rate_log10 = f.rate_log10;
    row.rate_rel_err = 0;
  }
  rows().push_back(row);
  state.counters["wall_s"] = best;
}

void BM_TuringEuler(benchmark::State& state) {
  const Case& c = get_case(static_cast<int>(state.range(0)));
  const double dt = static_cast<double>(state.range(1)) * 1e-3;
  const st::Fields init = st::random_initial_fields(c.g, 1);
  st::EulerOptions eo;
  eo.dt = dt;
  eo.allow_unstable = true;
  st::RunResult r;
  double wall = 0, cpu = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    r = st::run_euler(c.p, c.g, init, eo, run_options(c));
    cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(r.series.mean_abs_C.data());
  }
  const st::RunResult x = reference(c, init, dt);
  if (x.series.t.size() != r.series.t.size()) {
    state.SkipWithError("Euler diverged or output times differ");
    return;
  }
  Row row;
  row.case_name = c.name;
  row.solver = "euler";
  row.dt = dt;
  row.wall_s = wall;
  row.cpu_s = cpu;
  row.steps = r.steps;
  row.stable = r.euler_stable;
  for (std::size_t i = 0; i < r.series.t.size(); ++i)
    row.max_rel_err_C = std::max(row.max_rel_err_C, std::fabs(r.series.mean_abs_C[i] - x.series.mean_abs_C[i]) /
                                                        x.series.mean_abs_C[i]);
  if (c.fit_rate) {
    const selfcharge::fit::GrowthRate fx = selfcharge::pipeline::fit_series_rate(x.series, {});
    if (fx.found) {
      const double ex = ls_slope(x.series, fx.t_begin, fx.t_end);
      row.rate_log10 = ls_slope(r.series, fx.t_begin, fx.t_end);
      row.rate_rel_err = std::fabs(row.rate_log10 - ex) / ex;
    }
  }
  rows().push_back(row);
  state.counters["max_rel_err_meanC"] = row.max_rel_err_C;
  state.counters["rate_rel_err"] = row.rate_rel_err;
  state.counters["wall_s"] = wall;
}

// dt in units of 1e-3: 500, 100, 10, 1.
BENCHMARK(BM_TuringExact)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK(BM_TuringEuler)
    ->ArgsProduct({{0, 1}, {500, 100, 10, 1}})
    ->Unit(benchmark::kSecond)
    ->Iterations(1);

}  // namespace

std::string g3(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  // Markdown table (docs/turing.md). Ratios against the exact solver of the same case.
  std::map<std::string, double> exact_cpu;
  for (const Row& r : rows())
    if (r.solver == "exact") exact_cpu[r.case_name] = r.cpu_s;
  std::fflush(stdout);
  std::printf("\n| case | solver | dt | steps | wall time [s] | CPU time [s] | x exact (CPU) | max rel. error of C̄(t) | rate (log10/time) | rel. rate error |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows()) {
    const double ratio = exact_cpu.count(r.case_name) ? r.cpu_s / exact_cpu[r.case_name] : NAN;
    const std::string dt = r.solver == "exact" ? "-" : g3(r.dt) + (r.stable ? "" : " (beyond limit)");
    const std::string err = r.solver == "exact" ? "rounding (5e-16 vs dense expm)" : g3(r.max_rel_err_C);
    const std::string rate = std::isnan(r.rate_log10) ? "-" : g3(r.rate_log10);
    const std::string rerr = std::isnan(r.rate_rel_err) ? "-" : (r.solver == "exact" ? "reference" : g3(r.rate_rel_err));
    std::printf("| %s | %s | %s | %llu | %.4g | %.4g | %.3g | %s | %s | %s |\n", r.case_name.c_str(), r.solver.c_str(),
                dt.c_str(), static_cast<unsigned long long>(r.steps), r.wall_s, r.cpu_s, ratio, err.c_str(), rate.c_str(),
                rerr.c_str());
  }
  return 0;
}
