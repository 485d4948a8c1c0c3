#pragma once
// Helpers shared by subcommands: common options, the job context, and the
// mapping from library option names to this CLI's flags.
#include <CLI/CLI.hpp>
#include <functional>
#include <map>
#include <string>

#include "selfcharge/core/error.hpp"
#include "selfcharge/pipeline/job.hpp"

namespace selfcharge::app {

struct OutOptions {
  std::string out;
  bool force = false;
};

// Adds --out DIR (required) and --force.
void add_out_options(CLI::App* sub, OutOptions& o);

// Library option field -> flag of this command ("window_s" -> "--window-s").
using FlagNames = std::map<std::string, std::string, std::less<>>;

// Runs `fn`; an InputError it throws is rethrown with its {option} marks
// rendered as this command's flags (unknown names stay as they are). The
// common ones (out_dir, force) are known to every command.
void with_flag_names(const FlagNames& flags, const std::function<void()>& fn);

// Throws InputError "<name> must be ... (got ...)" unless finite and > 0.
// `name` may be a {mark}.
void require_positive(const std::string& name, double v);

// The context of this invocation (quiet flag, command line), set by main.
pipeline::JobContext& context();

}  // namespace selfcharge::app
