#pragma once
// What every job (analyze, turing, dem, …) shares: where it writes, how loud
// it is, and what it records about its own provenance.
#include <filesystem>
#include <string>

namespace selfcharge::pipeline {

// The output directory of one run (summary.json, HDF5 file, plots). An
// existing summary.json is refused unless `force` (docs/contract.md).
struct OutputOptions {
  std::filesystem::path out_dir;
  bool force = false;
};

struct JobContext {
  bool quiet = false;        // no progress or log lines on stderr
  std::string command_line;  // recorded in the HDF5 files
};

// "selfcharge <version> (git <rev>)\n  OpenCV x, Ceres y, HDF5 z, Eigen w"
std::string version_text();

}  // namespace selfcharge::pipeline
