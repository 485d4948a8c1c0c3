#include "selfcharge/core/atomic_file.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "selfcharge/core/error.hpp"

namespace fs = std::filesystem;
using namespace selfcharge;

namespace {
fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("selfcharge_core_" + name + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}
std::size_t count_entries(const fs::path& d) {
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(d), fs::directory_iterator{}));
}
}  // namespace

TEST(AtomicFile, UncommittedTemporaryIsRemovedAndFinalNameNeverAppears) {
  fs::path d = fresh_dir("a");
  fs::create_directories(d);
  {
    AtomicFile f(d / "x.txt");
    std::ofstream(f.tmp_path()) << "partial";
    EXPECT_TRUE(fs::exists(f.tmp_path()));
  }
  EXPECT_FALSE(fs::exists(d / "x.txt"));
  EXPECT_EQ(count_entries(d), 0u);
  fs::remove_all(d);
}

TEST(AtomicFile, CommitMovesContentToFinalName) {
  fs::path d = fresh_dir("b");
  fs::create_directories(d);
  write_text_atomic(d / "y.txt", "hello");
  std::ifstream in(d / "y.txt");
  std::string s;
  in >> s;
  EXPECT_EQ(s, "hello");
  EXPECT_EQ(count_entries(d), 1u);
  fs::remove_all(d);
}

TEST(OutputDir, RefusesExistingSummaryWithoutForce) {
  fs::path d = fresh_dir("c");
  fs::create_directories(d);
  std::ofstream(d / "summary.json") << "{}";
  EXPECT_THROW(OutputDir(d, false), InputError);
  EXPECT_NO_THROW(OutputDir(d, true));
  EXPECT_TRUE(fs::exists(d / "summary.json"));  // a pre-existing dir is never removed
  fs::remove_all(d);
}

TEST(OutputDir, FailedRunRemovesTheDirectoryItCreated) {
  fs::path d = fresh_dir("d");
  {
    OutputDir o(d, false);
    std::ofstream(o.file("half.h5")) << "x";
  }
  EXPECT_FALSE(fs::exists(d));
  {
    OutputDir o(d, false);
    o.commit();
  }
  EXPECT_TRUE(fs::exists(d));
  fs::remove_all(d);
}

TEST(OutputDir, UnwritableParentIsAnInputError) {
  EXPECT_THROW(OutputDir("/proc/selfcharge_cannot_exist/out", false), InputError);
}
