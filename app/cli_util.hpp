#pragma once
// Helpers shared by subcommands: common options and validators.
#include <CLI/CLI.hpp>
#include <cmath>
#include <string>

#include "selfcharge/core/error.hpp"

namespace selfcharge::app {

struct OutOptions {
  std::string out;
  bool force = false;
};

// Adds --out DIR (required) and --force.
void add_out_options(CLI::App* sub, OutOptions& o);

// Throws InputError "<name> must be ... (got ...)" unless finite and > 0.
void require_positive(const std::string& name, double v);
void require_finite(const std::string& name, double v);
void require_nonnegative(const std::string& name, double v);

// The command line of this run (set by main), recorded in output files.
std::string& invocation();

// "selfcharge <version> (git <rev>)\n  OpenCV x, Ceres y, HDF5 z, Eigen w"
std::string version_text();

}  // namespace selfcharge::app
