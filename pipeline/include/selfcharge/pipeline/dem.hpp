#pragma once
// The dem job (docs/design.md §6, paper Methods): one DEM run from a TOML config.
// The run streams its time series and particle frames into DIR/dem.h5 (an
// H5MD particle group) while it runs, so memory does not grow with the
// number of frames; checkpoint.h5 holds what a continuation needs. At the
// end: dem.h5 renamed into place, dem.xdmf (ParaView), plots, summary.json
// (docs/contract.md keys).
#include <cstdint>
#include <filesystem>

#include "selfcharge/dem/config.hpp"
#include "selfcharge/dem/run.hpp"
#include "selfcharge/io/json.hpp"
#include "selfcharge/pipeline/job.hpp"

namespace selfcharge::pipeline {

struct DemOptions {
  std::filesystem::path config;  // TOML (docs/dem.md lists every key)
  OutputOptions output;
  // Continue a stopped, killed or failed run from DIR/checkpoint.h5 (the
  // same config up to dem::kResumableKeys: [run] t_end_s, overlap_guard_rel).
  // A runtime failure (exit 1) keeps the last checkpoint and writes
  // DIR/failure.txt; a resume removes it.
  bool resume = false;
  // OpenMP threads (0: the default). > 1 also forces the threaded loops below
  // execution.parallel_min_grains. Results do not depend on it.
  int threads = 0;
  // Stop after this many steps of this invocation, leaving a checkpoint (0: run to the end).
  std::uint64_t max_steps = 0;
  // A fresh run starts kicking from this settled bed (a checkpoint written by
  // settle_bed) instead of settling itself; empty: it settles. A resume
  // ignores it (its checkpoint holds the run).
  std::filesystem::path settled_bed;
  bool IsValid(std::string* error) const;
};

struct DemResult {
  bool finished = false;   // false: stopped by max_steps (continue with resume)
  std::uint64_t step = 0;  // last step
  double time_s = 0;
  io::Json summary;        // empty unless finished
};

// DIR holds what a resume continues from: checkpoint.h5 and the partial
// stream it covers (or its copy at the checkpoint). (A run killed after the stream became
// dem.h5 and its copy was removed, before summary.json, has the checkpoint only; it must start again.)
bool dem_resumable(const std::filesystem::path& dir);
// Removes what a run in DIR keeps to be continued (checkpoint.h5, the partial
// stream and its copy at the checkpoint), e.g. when a finished result replaces it.
void remove_dem_continuation(const std::filesystem::path& dir);

DemResult run_dem(const DemOptions& options, const JobContext& context);

// The same job on a config already parsed (tests, benchmarks, sweeps).
DemResult run_dem(const dem::DemConfig& config, const DemOptions& options,
                  const JobContext& context);

// checkpoint.h5 <-> dem::RunCheckpoint, with how much of the streamed
// dem.h5 the checkpoint covers (a continuation drops rows written after it).
struct StreamCounts {
  std::size_t samples = 0, frames = 0;
};
void write_checkpoint(const std::filesystem::path& path, const dem::DemConfig& cfg,
                      const dem::RunCheckpoint& cp, const StreamCounts& counts);
// Throws InputError when the file is not a checkpoint of this config.
dem::RunCheckpoint read_checkpoint(const std::filesystem::path& path, const dem::DemConfig& cfg,
                                   StreamCounts* counts = nullptr);

// A settled bed shared by runs that differ in their charge model (a sweep's
// points): cfg's bed settled once ([run] t_end_s = 0; no charge while
// settling, the first-touch memory kept) and its end state written to
// `path` (atomically). The
// settling info is in the returned state. Runs start from it through
// DemOptions::settled_bed.
dem::RunCheckpoint settle_bed(const dem::DemConfig& cfg, const std::filesystem::path& path);
// The checkpoint at `path` as a settled bed (no config check: its runs'
// configs differ in the charge model; DemRun::from_settled checks the bed).
dem::RunCheckpoint read_settled_bed(const std::filesystem::path& path);

}  // namespace selfcharge::pipeline
