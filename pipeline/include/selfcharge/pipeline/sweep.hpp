#pragma once
// The sweep job (docs/design.md §8, paper Figs. 2c and 6c): a grid of parameters,
// one simulator run per point, and the merged rate map.
//
//  - DEM: (χe, η) in [0, 1]²; each point is a normal `selfcharge dem` run of
//    the sweep's DEM config with [charging] chi_e, eta (and the seed) set by
//    the point. Rate: the run's summary.json rate_log10_per_s and
//    rate_log10_stderr_per_s (null is "no rate": NaN in the map).
//  - Turing: (A, A − B); each point is a `selfcharge turing` run (exact
//    solver). Rate: the fitted slope of log10 C̄ and the exact dispersion
//    rate.
//
// Each point runs in DIR/points/pNNNNN/ (NNNNN = iy·nx + ix) and is finished
// when its summary.json exists (written last, atomically, by the point's own
// job). A rerun skips finished points, resumes a DEM point from its
// checkpoint.h5 and restarts any other unfinished point. Points are spread
// over MPI ranks (under `mpirun`) and over shards (`shard_index/shard_count`,
// for job arrays): shard s owns the points with index % shard_count == s;
// within a shard, rank r of R takes every R-th pending point. At the end rank
// 0 merges every finished point on disk into DIR/rate_map.h5 (dimension
// scales on both axes), DIR/rate_map.png and DIR/summary.json.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "selfcharge/dem/config.hpp"
#include "selfcharge/io/json.hpp"
#include "selfcharge/pipeline/job.hpp"
#include "selfcharge/pipeline/turing.hpp"

namespace selfcharge::pipeline {

enum class SweepSimulator { kTuring, kDem };
const char* to_string(SweepSimulator s);
SweepSimulator sweep_simulator_from_string(const std::string& s);  // InputError naming {simulator}

// One axis of the grid: `values` in the order of the map.
struct SweepAxis {
  std::string name;  // "chi_e", "eta", "A", "A_minus_B"
  std::vector<double> values;
};

// Largest number of points a sweep accepts (a typo in n would otherwise ask
// for weeks of runs).
inline constexpr std::size_t kMaxSweepPoints = 100000;

// A parsed sweep config (docs/sweep.md lists every key).
struct SweepConfig {
  SweepSimulator simulator = SweepSimulator::kTuring;
  SweepAxis x, y;  // DEM: chi_e, eta; Turing: A, A_minus_B
  // Seed of point i: seed + seed_stride · i. Stride 0 (default) gives every
  // point the same initial state (common random numbers: neighbouring points
  // differ by their parameters only).
  std::uint64_t seed = 1;
  std::uint64_t seed_stride = 0;
  // DEM: "shared" (default): the generated bed is settled once with `seed`
  // (DIR/settled/bed.h5) and every point starts kicking from it, drawing its
  // initial charges with its own seed; "per_point": each point settles its
  // own bed with its seed. A scene config (explicit grains) always settles
  // per point.
  std::string bed = "shared";
  bool shared_bed() const {
    return simulator == SweepSimulator::kDem && bed == "shared" && dem.grains.empty() && dem.run.settle;
  }
  TuringOptions turing;  // Turing: everything but A, B, seed and the output
  dem::DemConfig dem;    // DEM: the base config of every point
  std::string dem_source;  // where the DEM config came from (file or "embedded")
  std::string source_text; // the sweep TOML as read
  // The parsed TOML written back (no comments, one layout): what identifies
  // the sweep, so editing a comment does not orphan finished points.
  std::string canonical_text;
  std::size_t points() const { return x.values.size() * y.values.size(); }
  bool IsValid(std::string* error) const;
};

// TOML → SweepConfig. Unknown keys, wrong types, empty or huge grids and
// invalid values are InputErrors naming the key and `source`; a referenced
// DEM config is resolved relative to `base_dir`.
SweepConfig parse_sweep_config(std::string_view toml_text, SweepSimulator simulator,
                               const std::filesystem::path& base_dir, std::string_view source = "config");
SweepConfig load_sweep_config(const std::filesystem::path& path, SweepSimulator simulator);

struct SweepOptions {
  SweepSimulator simulator = SweepSimulator::kTuring;
  std::filesystem::path config;  // the sweep TOML
  // DIR. A rerun with the same config continues (finished points are kept);
  // a different config in the same DIR is refused unless `force`, which
  // discards the old points.
  OutputOptions output;
  // This invocation runs shard `shard_index` of `shard_count` (0-based).
  int shard_index = 0;
  int shard_count = 1;
  // Stop after this many points computed by this process (0: no limit).
  std::uint64_t max_points = 0;
  // DEM: stop every point after this many steps of this invocation, leaving
  // its checkpoint (0: run each to its end). Tests use it to interrupt points.
  std::uint64_t point_max_steps = 0;
  // Only merge the finished points on disk (after a job array).
  bool merge_only = false;
  // OpenMP threads of each DEM point (0: default).
  int threads = 0;
  // A sweep directory of the same config (its sweep.json's fingerprint)
  // whose finished points are taken as they are (their summary.json copied
  // into DIR) instead of run: points committed to a repository, or finished
  // on another machine. Empty: none.
  std::filesystem::path points_from;
  bool IsValid(std::string* error) const;
};

struct SweepResult {
  std::size_t points = 0;        // in the grid
  std::size_t points_done = 0;   // finished on disk when merged
  std::size_t computed = 0;      // finished by this process
  std::size_t skipped = 0;       // already finished when this process started
  int rank = 0, ranks = 1;
  bool merged = false;           // this process wrote the merged files (rank 0)
  io::Json summary;              // what summary.json holds (rank 0)
};

SweepResult run_sweep(const SweepOptions& options, const JobContext& context);

// The merge step alone: reads every finished point under `dir` and writes
// rate_map.h5, rate_map.png and summary.json. Returns the summary.
io::Json merge_sweep(const SweepConfig& config, const std::filesystem::path& dir, const JobContext& context);

// The bed or model a map comes from, in words (rate_map.h5 "bed"; the
// compare report quotes it).
std::string sweep_bed_text(const SweepConfig& config);

// "pNNNNN", the directory of point `index` under DIR/points.
std::string sweep_point_name(std::size_t index);

}  // namespace selfcharge::pipeline
