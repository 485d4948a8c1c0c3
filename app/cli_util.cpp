#include "cli_util.hpp"

#include "command.hpp"
#include "selfcharge/core/format.hpp"

namespace selfcharge::app {

std::vector<CommandEntry>& command_registry() {
  static std::vector<CommandEntry> r;
  return r;
}

pipeline::JobContext& context() {
  static pipeline::JobContext c;
  return c;
}

void add_out_options(CLI::App* sub, OutOptions& o) {
  sub->add_option("--out", o.out, "output directory (summary.json, HDF5, plots)")->required();
  sub->add_flag("--force", o.force, "overwrite an existing output in --out");
}

void with_flag_names(const FlagNames& flags, const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    static const FlagNames common = {{"out_dir", "--out"}, {"force", "--force"}};
    throw InputError(render_option_marks(e.marked(), [&](std::string_view name) {
      if (auto it = flags.find(name); it != flags.end()) return it->second;
      if (auto it = common.find(name); it != common.end()) return it->second;
      return std::string(name);
    }));
  }
}

void require_positive(const std::string& name, double v) {
  if (!std::isfinite(v) || !(v > 0))
    throw InputError(name + " must be > 0 (got " + format_number(v) + ")");
}

}  // namespace selfcharge::app
