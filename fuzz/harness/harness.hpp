#pragma once
// Fuzz harnesses: each feeds one byte string to a real library entry point,
// the way the command that owns it would (a file on disk where the library
// reads files). The library's InputError is the expected answer to bad input
// (Outcome::kRejected); anything else that escapes — another exception, a
// crash, a sanitizer report, a hang — is a finding. The same functions run
// under libFuzzer (fuzz/targets/) and, in the normal build, over the seed
// corpus and the regression inputs (fuzz/regression_test.cpp).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace selfcharge::fuzz {

enum class Outcome { kAccepted, kRejected };
const char* to_string(Outcome o);

using Bytes = std::span<const std::uint8_t>;

// The TOML readers: dem::parse_dem_config and pipeline::parse_sweep_config
// (turing and dem sweeps, the latter resolving `config = "FILE"` in a scratch
// directory that holds dem.toml). kAccepted when any of the three accepts.
Outcome run_config_toml(Bytes data);
// io::read_csv on the bytes as a file, then fit::fit_exp_decay on its t, h
// (and h_stderr) columns when present, as `selfcharge fit` does.
Outcome run_csv(Bytes data);
// imaging::superpose on the bytes written as a .avi file (container clock,
// truncated files allowed so the frames that decode are superposed).
Outcome run_video(Bytes data);
// imaging::superpose on a directory of frames: the bytes split at
// kFrameSeparator, each piece one frame file (at most kMaxFrames), then the
// analysis stages that follow in `analyze` (plate row, profiles, level,
// crossings).
inline constexpr std::string_view kFrameSeparator = "\n--frame--\n";
inline constexpr std::size_t kMaxFrames = 4;
Outcome run_frames(Bytes data);
// compare::read_measurement on the bytes as a JSON file (a fit JSON or an
// analyze summary.json), then compare::difference of it with itself.
Outcome run_measurement(Bytes data);

// The message of the last InputError a harness turned into kRejected.
const std::string& last_rejection();

// A scratch directory of this process (created on first use).
const std::filesystem::path& scratch_dir();
void write_file(const std::filesystem::path& p, Bytes data);

struct Target {
  const char* name;
  Outcome (*run)(Bytes);
};
// Every target by name (the corpus and regression directories use the names).
const std::vector<Target>& targets();

}  // namespace selfcharge::fuzz
