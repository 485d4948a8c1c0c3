#include "cli_util.hpp"

#include <sstream>

#include "command.hpp"

namespace selfcharge::app {

std::vector<CommandEntry>& command_registry() {
  static std::vector<CommandEntry> r;
  return r;
}

std::string& invocation() {
  static std::string s;
  return s;
}

void add_out_options(CLI::App* sub, OutOptions& o) {
  sub->add_option("--out", o.out, "output directory (summary.json, HDF5, plots)")->required();
  sub->add_flag("--force", o.force, "overwrite an existing output in --out");
}

namespace {
std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}
}  // namespace

void require_finite(const std::string& name, double v) {
  if (!std::isfinite(v)) throw InputError(name + " must be a finite number (got " + num(v) + ")");
}
void require_positive(const std::string& name, double v) {
  require_finite(name, v);
  if (!(v > 0)) throw InputError(name + " must be > 0 (got " + num(v) + ")");
}
void require_nonnegative(const std::string& name, double v) {
  require_finite(name, v);
  if (v < 0) throw InputError(name + " must be >= 0 (got " + num(v) + ")");
}

}  // namespace selfcharge::app
