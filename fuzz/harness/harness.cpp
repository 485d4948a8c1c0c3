// Shared pieces of the harnesses: the scratch directory, file writing, the
// rule that turns an InputError into Outcome::kRejected, the target table.
#include "harness.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "harness_util.hpp"

namespace selfcharge::fuzz {

const char* to_string(Outcome o) { return o == Outcome::kAccepted ? "accepted" : "rejected"; }

const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() /
             ("selfcharge-fuzz-" + std::to_string(static_cast<long>(::getpid())));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

void write_file(const std::filesystem::path& p, Bytes data) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
  if (!out) {
    std::fprintf(stderr, "fuzz harness: cannot write %s\n", p.c_str());
    std::abort();
  }
}

namespace {
std::string g_last_rejection;
}
const std::string& last_rejection() { return g_last_rejection; }

Outcome rejected(const InputError& e) {
  // docs/contract.md: bad input is one line on stderr. A message that spans lines
  // breaks that contract and counts as a finding.
  const std::string m = e.what();
  if (m.find('\n') != std::string::npos || m.find('\r') != std::string::npos) {
    std::fprintf(stderr, "fuzz harness: InputError message is not one line: %s\n", m.c_str());
    std::abort();
  }
  g_last_rejection = m;
  return Outcome::kRejected;
}

const std::vector<Target>& targets() {
  static const std::vector<Target> t = {
      {"config_toml", run_config_toml}, {"csv", run_csv},
      {"video", run_video},             {"frames", run_frames},
      {"measurement", run_measurement},
  };
  return t;
}

}  // namespace selfcharge::fuzz
