// Electrostatics: time per evaluation against force error, direct sum vs
// near_far, on a 1000-grain agitated bed (the paper's size, default box).
// The snapshot is made by running the mechanics (falling lattice, kicked)
// for 40000 steps and giving every domain the paper's initial charge.
// near_far runs replay 2047 steps of the bed's own motion with fixed
// intervals (no adaptation, no error checks inside the timed loop); its
// error against the direct sum is measured outside the timed loop: on the
// forces applied at four sampled steps (largest and mean), at the last step
// and right after a refresh there; a result above 5 % is reported as an
// error (OpenCV's SANITY_CHECK idea). Results and the
// table built from them: electrostatics_results.txt, docs/charging.md.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "selfcharge/dem/charge.hpp"
#include "selfcharge/dem/electrostatics.hpp"

using namespace selfcharge::dem;

namespace {

// Long enough for several far intervals at the largest default (1024).
constexpr int kReplay = 2048;

struct Snapshot {
  std::unique_ptr<Simulation> sim;
  std::vector<GrainState> replay;  // kReplay consecutive states after the snapshot
};

Snapshot& snapshot() {
  static Snapshot s;
  if (!s.sim) {
    DemConfig c;
    c.run.settle = false;
    c.source_text = "electrostatics_benchmark";
    s.sim = std::make_unique<Simulation>(c);
    s.sim->set_kicks_enabled(true);
    for (int k = 0; k < 40000; ++k) s.sim->step_forward();
    assign_initial_charges(s.sim->mutable_state(), c.charging, c.run.seed);
    for (int k = 0; k < kReplay; ++k) {
      s.sim->step_forward();
      s.replay.push_back(s.sim->state());
    }
  }
  return s;
}

ElectrostaticsModel model_of(const Snapshot& s) {
  return make_electrostatics_model(s.sim->config(), s.replay.front(), s.sim->radius_mean_m());
}

void BM_Direct(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(0)));
  Snapshot& s = snapshot();
  const ElectrostaticsModel m = model_of(s);
  ElectrostaticsResult r;
  for (auto _ : state) {
    r = evaluate_direct(s.replay.back(), m);
    benchmark::DoNotOptimize(r.energy_J);
  }
  double fsum = 0;
  for (const Vec3& f : r.force_N) fsum += norm(f);
  if (!std::isfinite(r.energy_J) || fsum == 0.0) state.SkipWithError("sanity: no force");
  state.counters["grains"] = static_cast<double>(r.force_N.size());
}
BENCHMARK(BM_Direct)->Arg(1)->Arg(2)->Iterations(1)->Unit(benchmark::kMillisecond);

// range(0): threads, range(1): near cutoff in units of 0.5 D̄, range(2): far
// interval, range(3): near interval (steps), range(4): the held near forces
// held (0), extrapolated from the last two evaluations (1, near_extrapolate)
// or applied with their own rate (2, near_rate: the default; the two exclude
// each other), range(5): forced far refresh after a
// displacement of range(5)/10 R̄, range(6): far_theta · 100, range(7): far_cell_rel · 10 (0: defaults),
// range(8): the far field on the target's quadrupole (1) or its dipole only (0).
void BM_NearFar(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(0)));
  Snapshot& s = snapshot();
  DemConfig c = s.sim->config();
  c.electrostatics.method = ElectrostaticsMethod::kNearFar;
  c.electrostatics.near_cutoff_rel = 0.5 * static_cast<double>(state.range(1));
  c.electrostatics.far_interval_steps = static_cast<int>(state.range(2));
  c.electrostatics.max_far_interval_steps = static_cast<int>(state.range(2));
  c.electrostatics.near_interval_steps = static_cast<int>(state.range(3));
  c.electrostatics.near_extrapolate = state.range(4) == 1;
  c.electrostatics.near_rate = state.range(4) == 2;
  c.electrostatics.far_max_displacement_rel = 0.1 * static_cast<double>(state.range(5));
  if (state.range(6) > 0) c.electrostatics.far_theta = 0.01 * static_cast<double>(state.range(6));
  if (state.range(7) > 0) c.electrostatics.far_cell_rel = 0.1 * static_cast<double>(state.range(7));
  c.electrostatics.far_target_quadrupole = state.range(8) != 0;
  c.electrostatics.error_check_interval_s = 1e9;  // no checks in the timed loop
  const double rbar = s.sim->radius_mean_m();
  std::unique_ptr<ElectrostaticsTerm> term;
  const std::size_t n = s.replay.front().size();
  std::vector<Vec3> f(n), t(n);
  std::int64_t steps = 0;
  // The applied forces at a few sampled steps (copied out of the timed
  // loop's output, compared with the direct sum afterwards).
  const std::size_t nr = s.replay.size();
  const std::vector<std::size_t> sampled = {nr / 4 - 1, nr / 2 - 1, 3 * nr / 4 - 1, nr - 2};
  std::vector<std::vector<Vec3>> applied;
  for (auto _ : state) {
    term = std::make_unique<ElectrostaticsTerm>(c, model_of(s), rbar, s.sim->dt_s());
    applied.clear();
    for (std::size_t k = 0; k + 1 < nr; ++k) {
      std::fill(f.begin(), f.end(), Vec3{});
      std::fill(t.begin(), t.end(), Vec3{});
      term->add_forces_at_step(s.replay[k], k, 0.0, f, t);
      if (std::find(sampled.begin(), sampled.end(), k) != sampled.end()) applied.push_back(f);
      ++steps;
    }
  }
  state.SetItemsProcessed(steps);
  state.counters["s_per_step"] =
      benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["refreshes"] = static_cast<double>(term->refreshes());
  // Error outside the timed loop: the forces applied at the sampled steps
  // (largest and mean), at the last step (forces held since the last near
  // evaluation, far cache since the last refresh) and right after a refresh
  // at that step.
  const ElectrostaticsModel m = model_of(s);
  double smax = 0, smean = 0;
  for (std::size_t q = 0; q < sampled.size(); ++q) {
    const double e = rms_relative_error(applied[q], evaluate_direct(s.replay[sampled[q]], m).force_N);
    smax = std::max(smax, e);
    smean += e / static_cast<double>(sampled.size());
  }
  state.counters["err_sampled_max"] = smax;
  state.counters["err_sampled_mean"] = smean;
  const ElectrostaticsResult ref = evaluate_direct(s.replay.back(), m);
  std::fill(f.begin(), f.end(), Vec3{});
  std::fill(t.begin(), t.end(), Vec3{});
  term->add_forces_at_step(s.replay.back(), s.replay.size() - 1, 0.0, f, t);
  const double stale = rms_relative_error(f, ref.force_N);
  ElectrostaticsTerm fresh(c, model_of(s), rbar, s.sim->dt_s());
  std::vector<Vec3> f2(n), t2(n);
  fresh.add_forces_at_step(s.replay.back(), 0, 0.0, f2, t2);
  const double after = rms_relative_error(f2, ref.force_N);
  state.counters["err_stalest"] = stale;
  state.counters["err_after_refresh"] = after;
  if (!(stale < 0.05 && after < 0.05)) state.SkipWithError("sanity: force error above 5%");
}
BENCHMARK(BM_NearFar)
    ->Args({1, 6, 256, 8, 0, 2, 1, 20, 1})    // grain multipoles only (θ → 0), old intervals
    ->Args({1, 6, 256, 32, 2, 2, 20, 20, 1})  // the defaults
    ->Args({2, 6, 256, 32, 2, 2, 20, 20, 1})  // the defaults, 2 threads
    ->Args({1, 6, 256, 32, 2, 2, 20, 20, 0})  // the target's dipole only
    ->Args({1, 6, 256, 32, 2, 2, 30, 20, 0})  // the previous default: θ = 0.3, target's dipole only
    ->Args({1, 6, 256, 32, 2, 2, 30, 20, 1})  // θ = 0.3
    ->Args({1, 6, 256, 32, 2, 2, 15, 20, 1})  // θ = 0.15
    ->Args({1, 6, 256, 32, 2, 2, 40, 20, 1})  // θ = 0.4
    ->Args({1, 6, 256, 32, 2, 2, 60, 20, 1})  // θ = 0.6
    ->Args({1, 6, 256, 32, 0, 2, 20, 20, 1})  // near forces held
    ->Args({1, 6, 256, 32, 1, 2, 20, 20, 1})  // near forces extrapolated
    ->Args({1, 6, 256, 64, 2, 2, 20, 20, 1})  // near interval 64
    ->Args({1, 6, 256, 16, 2, 2, 20, 20, 1})  // near interval 16
    ->Args({1, 6, 256, 32, 2, 4, 20, 20, 1})  // forced far refresh at 0.4 R̄
    ->Args({1, 8, 256, 32, 2, 2, 20, 20, 1})  // near zone 4 D̄
    ->Args({1, 6, 256, 32, 2, 2, 20, 12, 1})  // finest cells 1.25 D̄
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
