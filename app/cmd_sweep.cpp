// `selfcharge sweep turing|dem --config FILE --out DIR` (docs/contract.md): flags ->
// SweepOptions -> pipeline::run_sweep. Under `mpirun -n N` the ranks share the
// points; --shard i/n runs one share of a job array.
#include <sstream>

#include "cli_util.hpp"
#include "command.hpp"
#include "selfcharge/pipeline/sweep.hpp"

namespace selfcharge::app {
namespace {

struct SweepArgs {
  pipeline::SweepOptions o;
  std::string simulator;
  std::string config;
  std::string shard = "0/1";
  OutOptions out;
};

const FlagNames kFlags = {{"config", "--config"},           {"shard", "--shard"},
                          {"max_points", "--max-points"},   {"point_max_steps", "--point-max-steps"},
                          {"merge_only", "--merge-only"},   {"threads", "--threads"},
                          {"points_from", "--points-from"},
                          {"simulator", "SIMULATOR (turing or dem)"}};

// "i/n" -> (i, n).
void parse_shard(const std::string& s, int* i, int* n) {
  std::istringstream is(s);
  char slash = 0;
  if (!(is >> *i >> slash >> *n) || slash != '/' || !is.eof())
    throw InputError("{shard} must be I/N with 0 <= I < N (got '" + s + "')");
}

void run(SweepArgs& a) {
  a.o.simulator = pipeline::sweep_simulator_from_string(a.simulator);
  a.o.config = a.config;
  a.o.output = {a.out.out, a.out.force};
  parse_shard(a.shard, &a.o.shard_index, &a.o.shard_count);
  pipeline::run_sweep(a.o, context());
}

const RegisterCommand reg{"sweep", 70, [](CLI::App& app) {
  auto a = std::make_shared<SweepArgs>();
  CLI::App* sub = app.add_subcommand(
      "sweep",
      "rate map over a parameter grid: (chi_e, eta) of the DEM or (A, A - B) of the Turing model, one run per "
      "point (each in DIR/points/), shared by MPI ranks (mpirun -n N) or shards (--shard i/n); a rerun skips "
      "finished points; writes rate_map.h5, rate_map.png, summary.json");
  sub->add_option("simulator", a->simulator, "turing or dem")->required();
  sub->add_option("--config", a->config, "sweep TOML (docs/sweep.md lists every key)")->required();
  add_out_options(sub, a->out);
  sub->add_option("--shard", a->shard, "run share I of N (0-based) of the points, e.g. $SLURM_ARRAY_TASK_ID/N")
      ->capture_default_str();
  sub->add_option("--max-points", a->o.max_points, "stop after this many points of this process (0: all)");
  sub->add_option("--point-max-steps", a->o.point_max_steps,
                  "dem: stop each point after this many steps, leaving its checkpoint (0: run to the end)");
  sub->add_flag("--merge-only", a->o.merge_only, "run no point; merge the finished points into the map");
  sub->add_option("--threads", a->o.threads, "OpenMP threads of each DEM point (0: default)");
  sub->add_option("--points-from", a->o.points_from,
                  "take the finished points of this sweep directory (same config, e.g. committed results) instead "
                  "of running them");
  sub->callback([a] { with_flag_names(kFlags, [&] { run(*a); }); });
}};

}  // namespace
}  // namespace selfcharge::app
