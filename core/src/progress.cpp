#include "selfcharge/core/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace selfcharge {

bool& Progress::global_quiet() {
  static bool q = false;
  return q;
}

Progress::Progress(std::string label, std::uint64_t total, std::string unit, bool quiet,
                   double interval_s)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total),
      quiet_(quiet || global_quiet()), tty_(isatty(STDERR_FILENO) == 1), interval_s_(interval_s),
      start_(std::chrono::steady_clock::now()), last_(start_) {}

Progress::~Progress() {
  if (!finished_ && tty_ && !quiet_ && done_ > 0) std::fputc('\n', stderr);
}

void Progress::update(std::uint64_t done) {
  done_ = done;
  if (quiet_) return;
  auto now = std::chrono::steady_clock::now();
  double since = std::chrono::duration<double>(now - last_).count();
  if (since < (tty_ ? 0.2 : interval_s_)) return;
  last_ = now;
  print(false);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (quiet_) return;
  print(true);
}

void Progress::print(bool final_line) {
  double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  double rate = el > 0 ? static_cast<double>(done_) / el : 0.0;
  char buf[256];
  if (final_line) {
    std::snprintf(buf, sizeof buf, "%s: %llu %s in %.2f s (%.3g %s/s)", label_.c_str(),
                  static_cast<unsigned long long>(done_), unit_.c_str(), el, rate, unit_.c_str());
  } else if (total_ > 0) {
    double eta = rate > 0 ? static_cast<double>(total_ - std::min(done_, total_)) / rate : 0.0;
    std::snprintf(buf, sizeof buf, "%s: %llu/%llu %s (%.0f%%), %.3g %s/s, ETA %.0f s",
                  label_.c_str(), static_cast<unsigned long long>(done_),
                  static_cast<unsigned long long>(total_), unit_.c_str(),
                  100.0 * static_cast<double>(done_) / static_cast<double>(total_), rate,
                  unit_.c_str(), eta);
  } else {
    std::snprintf(buf, sizeof buf, "%s: %llu %s, %.3g %s/s", label_.c_str(),
                  static_cast<unsigned long long>(done_), unit_.c_str(), rate, unit_.c_str());
  }
  if (tty_)
    std::fprintf(stderr, "\r\033[K%s%s", buf, final_line ? "\n" : "");
  else
    std::fprintf(stderr, "%s\n", buf);
  std::fflush(stderr);
}

}  // namespace selfcharge
