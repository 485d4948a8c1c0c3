#pragma once
// Subcommand registry: each app/cmd_*.cpp defines
//   static const selfcharge::app::RegisterCommand reg{"name", order, [](CLI::App& app){...}};
// and main() adds them all, sorted by `order`. Subcommand callbacks throw
// InputError (exit 2) or RuntimeError (exit 1); main() turns them into the
// one-line "selfcharge: error: ..." of docs/contract.md.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace selfcharge::app {

struct CommandEntry {
  std::string name;
  int order;
  std::function<void(CLI::App&)> add;
};

std::vector<CommandEntry>& command_registry();

struct RegisterCommand {
  RegisterCommand(std::string name, int order, std::function<void(CLI::App&)> add) {
    command_registry().push_back({std::move(name), order, std::move(add)});
  }
};

}  // namespace selfcharge::app
