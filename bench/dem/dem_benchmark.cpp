// Particle-steps per second of the agitated 1000-grain bed.
// The state comes from a checkpoint (DEM_BENCH_CHECKPOINT + DEM_BENCH_CONFIG,
// as run_lammps_compare.sh prepares it, so LAMMPS starts from the very same
// grains); without them the bench prepares its own bed (slower start).
// As OpenCV's perf tests do, the result is checked once outside the timed
// loop: a benchmark that computes garbage fast is caught.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "selfcharge/dem/run.hpp"
#include "selfcharge/pipeline/dem.hpp"

using namespace selfcharge::dem;

namespace {

std::unique_ptr<DemRun> make_bed() {
  const char* ck = std::getenv("DEM_BENCH_CHECKPOINT");
  const char* cf = std::getenv("DEM_BENCH_CONFIG");
  // Threaded loops whenever more than one thread is set (1 thread: serial path).
  if (ck && cf) {
    DemConfig c = load_dem_config(cf);
    c.execution.parallel_min_grains = 0;
    return DemRun::from_checkpoint(c, selfcharge::pipeline::read_checkpoint(ck, c));
  }
  DemConfig c;
  c.execution.parallel_min_grains = 0;
  c.run.settle = false;
  c.run.t_end_s = 100.0;
  c.source_text = "dem_benchmark";
  auto run = std::make_unique<DemRun>(c);
  run->advance(60000, nullptr, nullptr);  // falling lattice -> agitated bed
  return run;
}

void BM_AgitatedBed(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(0)));
  auto run = make_bed();
  Simulation& sim = run->mutable_sim();
  const auto n = static_cast<std::int64_t>(sim.state().size());
  std::int64_t steps = 0, contacts = 0;
  for (auto _ : state) {
    sim.step_forward();
    ++steps;
    contacts += sim.stats().contacts;
  }
  state.SetItemsProcessed(steps * n);
  state.counters["contacts_per_grain"] =
      static_cast<double>(2 * contacts) / static_cast<double>(steps * n);
  const double ke = sim.kinetic_energy();
  if (!std::isfinite(ke) || ke <= 0 || sim.stats().max_overlap_rel > 0.25 || contacts == 0)
    state.SkipWithError("sanity check failed: bed not agitated or blown up");
}
BENCHMARK(BM_AgitatedBed)->Arg(1)->Arg(2)->Iterations(20000)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
