#pragma once
// Files for the video tests: a fresh scratch directory, a file's bytes, a
// damaged copy of a video, and the message of the InputError a call throws.
// One place for them, so that every reader test damages and refuses input the
// same way.
#include <unistd.h>

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <string>

#include "selfcharge/core/error.hpp"

namespace selfcharge::imaging::testing {

// An empty directory of its own under the temp directory; `name` is unique
// per test within one test binary, the pid keeps parallel runs apart.
inline std::filesystem::path scratch_dir(const std::string& name) {
  namespace fs = std::filesystem;
  fs::path d = fs::temp_directory_path() / ("selfcharge_" + name + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

inline std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// A copy of `src` at `dst` with the bytes from `from_percent` to `to_percent`
// of its length replaced by seeded noise (the same bytes on every run).
inline void copy_with_noise(const std::string& src, const std::string& dst, std::size_t from_percent,
                            std::size_t to_percent, unsigned seed) {
  std::string data = file_bytes(src);
  std::mt19937 rng(seed);
  for (std::size_t i = data.size() * from_percent / 100; i < data.size() * to_percent / 100; ++i)
    data[i] = static_cast<char>(rng() & 0xFF);
  std::ofstream(dst, std::ios::binary) << data;
}

// What f() throws as an InputError; empty when it returns.
inline std::string input_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace selfcharge::imaging::testing
