#pragma once
// Error types that map onto the CLI exit codes of CONTRACT.md.
//   InputError   -> exit 2: bad usage or bad input (missing file, NaN, unphysical parameter)
//   RuntimeError -> exit 1: a failure while running (disk full, solver blew up)
// Messages are one line: what, where, what to do. The CLI prefixes "selfcharge: error: ".
#include <stdexcept>
#include <string>

namespace selfcharge {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Project version and git revision (configured by CMake).
const char* project_version();
const char* git_revision();

}  // namespace selfcharge
