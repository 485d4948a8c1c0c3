// `selfcharge compare --measured DIR_OR_JSON --sim MAP.h5 [--sim ...] --out DIR`
// (docs/contract.md): flags -> CompareOptions -> pipeline::run_compare.
#include "cli_util.hpp"
#include "command.hpp"
#include "selfcharge/pipeline/compare.hpp"

namespace selfcharge::app {
namespace {

struct CompareArgs {
  pipeline::CompareOptions o;
  std::vector<std::string> measured, sims;
  double time_scale_s = 0;  // 0: none
  std::vector<std::string> calibrate_on;
  std::string correspondence = "paper";
  std::string time_scale_from;
  OutOptions out;
};

const FlagNames kFlags = {{"measured", "--measured"},
                          {"sim", "--sim"},
                          {"exponent_n", "--exponent-n"},
                          {"turing_time_scale_s", "--turing-time-scale-s"},
                          {"time_scale_source", "--time-scale-source"},
                          {"z", "--z"},
                          {"calibrate_on", "--calibrate-on"},
                          {"calibrate_correspondence", "--calibrate-correspondence"},
                          {"time_scale_from", "--turing-time-scale-from"}};

void run(CompareArgs& a) {
  for (const std::string& m : a.measured) {
    const auto eq = m.find('=');
    if (eq == std::string::npos) a.o.measured.push_back({"", m});
    else a.o.measured.push_back({m.substr(0, eq), m.substr(eq + 1)});
  }
  for (const std::string& s : a.sims) a.o.maps.emplace_back(s);
  if (a.time_scale_s != 0) a.o.conventions.turing_time_scale_s = a.time_scale_s;
  for (const std::string& c : a.calibrate_on) a.o.calibrate_on.emplace_back(c);
  a.o.correspondence = compare::correspondence_mode_from_string(a.correspondence);
  a.o.time_scale_from = a.time_scale_from;
  a.o.output = {a.out.out, a.out.force};
  pipeline::run_compare(a.o, context());
}

const RegisterCommand reg{"compare", 80, [](CLI::App& app) {
  auto a = std::make_shared<CompareArgs>();
  auto& c = a->o.conventions;
  CLI::App* sub = app.add_subcommand(
      "compare",
      "measured decay rate(s) against simulated rate maps, with the conventions stated (log base, a_h = n a_q, "
      "Turing time scale): the consistent parameter region; writes report.html, report.md, summary.json");
  sub->add_option("--measured", a->measured,
                  "analyze output directory or fit JSON, optionally LABEL=PATH; repeat for several (the first is "
                  "the primary)")->required();
  sub->add_option("--sim", a->sims,
                  "rate_map.h5 of selfcharge sweep or turing --map; repeat for several (none: the paper-size DEM map "
                  "shipped with selfcharge, sample_data/maps/dem_paper_map.h5)");
  add_out_options(sub, a->out);
  sub->add_option("--exponent-n", c.exponent_n, "n of a_h = n a_q (2: F ~ q^2)")->capture_default_str();
  sub->add_option("--turing-time-scale-s", a->time_scale_s,
                  "seconds per Turing model time unit (default: none, Turing maps compared by onset side only)");
  sub->add_option("--time-scale-source", a->o.time_scale_source,
                  "where the Turing time scale comes from, in words (required with --turing-time-scale-s)");
  sub->add_option("--calibrate-on", a->calibrate_on,
                  "DEM rate_map.h5 or dem run directory (repeatable): calibrate the Turing time scale on their rates "
                  "against the first Turing --sim map, and use it");
  sub->add_option("--calibrate-correspondence", a->correspondence,
                  "paper (A = 5e-4 chi_e, A - B = -1.1e-3 + 1e-3 eta, the paper's Fig. 5b, c pairs) or linear (fitted "
                  "with tau)")->capture_default_str();
  sub->add_option("--turing-time-scale-from", a->time_scale_from,
                  "calibration.json of an earlier compare run: use its time scale");
  sub->add_option("--z", c.z, "half-width of a map point's interval in standard errors")->capture_default_str();
  sub->callback([a] { with_flag_names(kFlags, [&] { run(*a); }); });
}};

}  // namespace
}  // namespace selfcharge::app
