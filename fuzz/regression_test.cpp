// Replays the fuzz inputs kept in the repository through the same harnesses
// the fuzzers run (fuzz/harness/), in the normal build:
//  - fuzz/corpus/<target>/*: the seed corpus, real files the product writes
//    or ships (sample configs, heights.csv, a synth video, summary.json);
//    each must be accepted.
//  - fuzz/regressions/<target>/<name>.<accepted|rejected>: inputs that once
//    crashed, hung or threw something other than InputError; each must now
//    give the outcome its suffix names.
// A crash, a sanitizer report or an exception other than InputError fails
// the test as it failed the fuzzer.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iterator>

#include "harness.hpp"

namespace fs = std::filesystem;
using selfcharge::fuzz::Outcome;

namespace {

std::vector<std::uint8_t> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

class FuzzInputs : public ::testing::TestWithParam<selfcharge::fuzz::Target> {
 protected:
  static void SetUpTestSuite() { setenv("OPENCV_IO_MAX_IMAGE_PIXELS", "4194304", 0); }
};

TEST_P(FuzzInputs, SeedCorpusIsAccepted) {
  const auto& t = GetParam();
  const auto files = files_in(fs::path(SELFCHARGE_FUZZ_DIR) / "corpus" / t.name);
  ASSERT_FALSE(files.empty()) << "no seed corpus for " << t.name;
  for (const auto& f : files) {
    const auto bytes = read_bytes(f);
    EXPECT_EQ(t.run(bytes), Outcome::kAccepted) << f << ": " << selfcharge::fuzz::last_rejection();
  }
}

TEST_P(FuzzInputs, RegressionInputsGiveTheirOutcome) {
  const auto& t = GetParam();
  for (const auto& f : files_in(fs::path(SELFCHARGE_FUZZ_DIR) / "regressions" / t.name)) {
    const std::string ext = f.extension().string();
    ASSERT_TRUE(ext == ".accepted" || ext == ".rejected") << f << ": name it <name>.accepted|rejected";
    const Outcome want = ext == ".accepted" ? Outcome::kAccepted : Outcome::kRejected;
    const auto bytes = read_bytes(f);
    const Outcome got = t.run(bytes);
    EXPECT_EQ(got, want) << f << (got == Outcome::kRejected ? ": " + selfcharge::fuzz::last_rejection() : "");
  }
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzInputs, ::testing::ValuesIn(selfcharge::fuzz::targets()),
                         [](const auto& p) { return std::string(p.param.name); });

}  // namespace
