#pragma once
// Error types that map onto the CLI exit codes of docs/contract.md.
//   InputError   -> exit 2: bad usage or bad input (missing file, NaN, unphysical parameter)
//   RuntimeError -> exit 1: a failure while running (disk full, solver blew up)
// Messages are one line: what, where, what to do. The CLI prefixes "selfcharge: error: ".
//
// Libraries speak in their own terms: a message about an option names the
// option's field in braces, "{window_s} must be > 0 (got -1)". what() shows
// the field name ("window_s must be > 0"); the CLI, which alone knows its
// flags, renders the same message with the flag ("--window-s must be > 0").
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace selfcharge {

// "{a} and {b.c}" -> "a and b.c" (each marked name through `name`).
std::string render_option_marks(std::string_view marked,
                                const std::function<std::string(std::string_view)>& name);
std::string strip_option_marks(std::string_view marked);

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& marked)
      : std::runtime_error(strip_option_marks(marked)), marked_(marked) {}
  // The message with its {option} marks, for the CLI to render with flags.
  const std::string& marked() const { return marked_; }

 private:
  std::string marked_;
};

class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Project version and git revision (configured by CMake).
const char* project_version();
const char* git_revision();

}  // namespace selfcharge
