#include "selfcharge/core/atomic_file.hpp"

#include <signal.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <random>

#include "selfcharge/core/error.hpp"

namespace fs = std::filesystem;

namespace selfcharge {

namespace {
std::string unique_suffix() {
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  char buf[64];
  std::snprintf(buf, sizeof buf, ".tmp-%d-%llx", static_cast<int>(getpid()),
                static_cast<unsigned long long>(rng() & 0xffffffffULL));
  return buf;
}
}  // namespace

AtomicFile::AtomicFile(fs::path final_path) : final_(std::move(final_path)) {
  fs::path dir = final_.parent_path();
  tmp_ = dir / ("." + final_.filename().string() + unique_suffix());
}

AtomicFile::AtomicFile(fs::path final_path, fs::path tmp_path, bool keep_on_failure)
    : final_(std::move(final_path)), tmp_(std::move(tmp_path)), keep_on_failure_(keep_on_failure) {}

AtomicFile::AtomicFile(AtomicFile&& o) noexcept
    : final_(std::move(o.final_)), tmp_(std::move(o.tmp_)), committed_(o.committed_),
      keep_on_failure_(o.keep_on_failure_) {
  o.committed_ = true;
}

AtomicFile::~AtomicFile() {
  if (!committed_ && !keep_on_failure_) {
    std::error_code ec;
    fs::remove_all(tmp_, ec);  // a temporary may be a frame directory
  }
}

void AtomicFile::commit() {
  std::error_code ec;
  fs::rename(tmp_, final_, ec);
  if (ec)
    throw RuntimeError("cannot move " + tmp_.string() + " to " + final_.string() + ": " +
                       ec.message());
  committed_ = true;
}

namespace {
// The PID of an AtomicFile temporary ".NAME.tmp-PID-HEX", or 0.
pid_t temporary_owner(const std::string& name) {
  if (name.empty() || name[0] != '.') return 0;
  const auto at = name.rfind(".tmp-");
  if (at == std::string::npos) return 0;
  const std::string rest = name.substr(at + 5);
  const auto dash = rest.find('-');
  if (dash == std::string::npos || dash == 0) return 0;
  pid_t pid = 0;
  for (std::size_t i = 0; i < dash; ++i) {
    if (rest[i] < '0' || rest[i] > '9') return 0;
    pid = pid * 10 + (rest[i] - '0');
  }
  for (std::size_t i = dash + 1; i < rest.size(); ++i)
    if (!std::isxdigit(static_cast<unsigned char>(rest[i]))) return 0;
  return dash + 1 < rest.size() ? pid : 0;
}
}  // namespace

void remove_stale_temporaries(const fs::path& dir) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const pid_t pid = temporary_owner(it->path().filename().string());
    if (pid <= 0 || pid == getpid()) continue;
    if (kill(pid, 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to judge)
    std::error_code rm;
    fs::remove_all(it->path(), rm);
  }
}

std::string read_input_file(const fs::path& path, const std::string& what) {
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (!fs::exists(st)) throw InputError(what + " " + path.string() + " does not exist; check the path");
  if (fs::is_directory(st)) throw InputError(what + " " + path.string() + " is a directory, not a file");
  std::FILE* fp = std::fopen(path.c_str(), "rb");
  if (!fp) throw InputError(what + " " + path.string() + " cannot be read: " + std::strerror(errno));
  std::string text;
  char buf[65536];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, fp)) > 0) text.append(buf, n);
  const bool failed = std::ferror(fp) != 0;
  const int err = errno;
  std::fclose(fp);
  if (failed) throw InputError(what + " " + path.string() + " cannot be read: " + std::strerror(err));
  return text;
}

void write_text_atomic(const fs::path& path, std::string_view content) {
  AtomicFile f(path);
  std::FILE* fp = std::fopen(f.tmp_path().c_str(), "wb");
  if (!fp)
    throw RuntimeError("cannot write " + path.string() + ": " + std::strerror(errno));
  size_t n = std::fwrite(content.data(), 1, content.size(), fp);
  int flush_err = std::fflush(fp);
  int close_err = std::fclose(fp);
  if (n != content.size() || flush_err != 0 || close_err != 0)
    throw RuntimeError("cannot write " + path.string() + " (disk full?): " +
                       std::strerror(errno));
  f.commit();
}

}  // namespace selfcharge
