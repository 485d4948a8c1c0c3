// selfcharge CLI entry point: subcommands come from the registry (command.hpp);
// exit codes and the one-line error format are docs/contract.md's.
#include <algorithm>
#include <cstdio>
#include <iostream>

#include "cli_util.hpp"
#include "command.hpp"
#include "selfcharge/core/interrupt.hpp"
#include "selfcharge/core/progress.hpp"

int main(int argc, char** argv) {
  using namespace selfcharge;
  install_interrupt_handlers();
  CLI::App app{
      "selfcharge: drop-tower videos of vibrated grains -> bed height h(t) -> decay rate a,\n"
      "compared with DEM and Turing-model charging rates (Yoshimatsu et al., Sci. Rep. 2017)."};
  app.require_subcommand(1);
  app.set_version_flag("--version", [] { return pipeline::version_text(); });
  // -q/--quiet before or after the subcommand (docs/contract.md): the flag is on
  // the main app and on every subcommand, bound to the same variable.
  auto set_quiet = [] {
    Progress::global_quiet() = true;
    app::context().quiet = true;
  };
  app.add_flag_callback("--quiet,-q", set_quiet, "no progress output on stderr");
  for (int i = 0; i < argc; ++i) app::context().command_line += (i ? " " : "") + std::string(argv[i]);
  auto& reg = app::command_registry();
  std::sort(reg.begin(), reg.end(),
            [](const auto& a, const auto& b) { return a.order < b.order; });
  for (auto& c : reg) c.add(app);
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    sub->add_flag_callback("--quiet,-q", set_quiet, "no progress output on stderr");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string msg = e.what();
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    std::fprintf(stderr, "selfcharge: error: %s; see 'selfcharge --help'\n", msg.c_str());
    return 2;
  } catch (const InputError& e) {
    std::fprintf(stderr, "selfcharge: error: %s\n", e.what());
    return 2;
  } catch (const RuntimeError& e) {
    std::fprintf(stderr, "selfcharge: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "selfcharge: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
