// `selfcharge dem --config FILE --out DIR [--resume]` (docs/contract.md): flags ->
// DemOptions -> pipeline::run_dem.
#include "cli_util.hpp"
#include "command.hpp"
#include "selfcharge/pipeline/dem.hpp"

namespace selfcharge::app {
namespace {

struct DemArgs {
  pipeline::DemOptions o;
  std::string config;
  OutOptions out;
};

const FlagNames kFlags = {{"config", "--config"}, {"resume", "--resume"}, {"threads", "--threads"},
                          {"max_steps", "--max-steps"}};

void run(DemArgs& a) {
  a.o.config = a.config;
  a.o.output = {a.out.out, a.out.force};
  pipeline::run_dem(a.o, context());
}

const RegisterCommand reg{"dem", 60, [](CLI::App& app) {
  auto a = std::make_shared<DemArgs>();
  CLI::App* sub = app.add_subcommand(
      "dem",
      "DEM of the agitated bed (paper Methods): settle, then kick from the bottom wall; writes "
      "summary.json, dem.h5 (time series + H5MD), dem.xdmf (ParaView Xdmf3 readers), dem_xdmf2.xmf (legacy XDMF reader), plots, checkpoint.h5");
  sub->add_option("--config", a->config, "TOML config (docs/dem.md lists every key)")->required();
  add_out_options(sub, a->out);
  sub->add_flag("--resume", a->o.resume,
                "continue a stopped, killed or failed run from DIR/checkpoint.h5 (the same config, "
                "but [run] t_end_s and overlap_guard_rel may change)");
  sub->add_option("--threads", a->o.threads,
                  "OpenMP threads (0: default; > 1 forces the threaded loops, which by default start "
                  "at [execution] parallel_min_grains); results do not depend on it");
  sub->add_option("--max-steps", a->o.max_steps,
                  "stop after this many steps of this invocation, leaving a checkpoint (0: run to the end)");
  sub->callback([a] { with_flag_names(kFlags, [&] { run(*a); }); });
}};

}  // namespace
}  // namespace selfcharge::app
