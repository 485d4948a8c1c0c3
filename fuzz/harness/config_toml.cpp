// The TOML readers of `selfcharge dem --config` and `selfcharge sweep`.
#include "harness_util.hpp"
#include "selfcharge/dem/config.hpp"
#include "selfcharge/pipeline/sweep.hpp"

namespace selfcharge::fuzz {

namespace {
// What `[dem] config = "dem.toml"` finds beside a sweep config.
constexpr const char* kBaseDemConfig =
    "[box]\nlx_m = 0.006\nly_m = 0.006\n[bed]\ngrains = 12\n[run]\nt_end_s = 0.02\n";

const std::filesystem::path& sweep_dir() {
  static const std::filesystem::path d = [] {
    auto p = scratch_dir() / "sweep";
    std::filesystem::create_directories(p);
    const std::string_view base(kBaseDemConfig);
    write_file(p / "dem.toml", {reinterpret_cast<const std::uint8_t*>(base.data()), base.size()});
    return p;
  }();
  return d;
}
}  // namespace

Outcome run_config_toml(Bytes data) {
  const std::string_view text = as_text(data);
  bool any = false;
  try {
    (void)dem::parse_dem_config(text, "fuzz.toml");
    any = true;
  } catch (const InputError& e) {
    rejected(e);
  }
  for (auto sim : {pipeline::SweepSimulator::kTuring, pipeline::SweepSimulator::kDem}) {
    try {
      (void)pipeline::parse_sweep_config(text, sim, sweep_dir(), "fuzz.toml");
      any = true;
    } catch (const InputError& e) {
      rejected(e);
    }
  }
  return any ? Outcome::kAccepted : Outcome::kRejected;
}

}  // namespace selfcharge::fuzz
