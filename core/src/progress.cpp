#include "selfcharge/core/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <string>

namespace selfcharge {

bool& Progress::global_quiet() {
  static bool q = false;
  return q;
}

const Progress::Hook*& Progress::thread_hook() {
  static thread_local const Hook* h = nullptr;
  return h;
}

Progress::Progress(std::string label, std::uint64_t total, std::string unit, bool quiet,
                   double interval_s)
    : Progress(std::move(label), total, std::move(unit), quiet, interval_s, Clock()) {}

Progress::Progress(std::string label, std::uint64_t total, std::string unit, bool quiet,
                   double interval_s, Clock clock)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total),
      quiet_(quiet || global_quiet()), tty_(isatty(STDERR_FILENO) == 1), interval_s_(interval_s),
      clock_(std::move(clock)), start_(now()), last_(start_) {
  mark(start_, 0);
}

Progress::~Progress() {
  if (!finished_ && tty_ && !quiet_ && done_ > 0) std::fputc('\n', stderr);
}

void Progress::resume_from(std::uint64_t done) {
  base_ = done;
  done_ = done;
  marks_n_ = 0;  // the work before `done` is not this process's pace
  mark(start_, done);
}

void Progress::mark(TimePoint t, std::uint64_t done) {
  if (marks_n_ > 0 && std::chrono::duration<double>(t - marks_[newest_].t).count() <
                          kWindowS / static_cast<double>(kMarksPerWindow))
    return;
  newest_ = marks_n_ == 0 ? 0 : (newest_ + 1) % marks_.size();
  marks_[newest_] = {t, done};
  marks_n_ = std::min(marks_n_ + 1, marks_.size());
}

// The newest mark at least kWindowS before `t`; before the run has lasted
// that long, the first mark (the start), so a short run's rate is its
// average since the start.
const Progress::Mark& Progress::recent_base(TimePoint t) const {
  for (std::size_t k = 0; k + 1 < marks_n_; ++k) {
    const Mark& m = marks_[(newest_ + marks_.size() - k) % marks_.size()];
    if (std::chrono::duration<double>(t - m.t).count() >= kWindowS) return m;
  }
  return marks_[(newest_ + marks_.size() - (marks_n_ - 1)) % marks_.size()];
}

Progress::Pace Progress::pace(std::uint64_t base, std::uint64_t done, std::uint64_t total,
                              double elapsed_s) {
  Pace p;
  const std::uint64_t here = done > base ? done - base : 0;
  if (elapsed_s > 0) p.rate = static_cast<double>(here) / elapsed_s;
  if (p.rate > 0 && total > done) p.eta_s = static_cast<double>(total - done) / p.rate;
  return p;
}

void Progress::update(std::uint64_t done) {
  done_ = done;
  if (const Hook* h = thread_hook()) (*h)(label_, done_, total_, unit_);
  if (quiet_) return;
  const TimePoint t = now();
  mark(t, done);
  double since = std::chrono::duration<double>(t - last_).count();
  if (since < (tty_ ? 0.2 : interval_s_)) return;
  last_ = t;
  print(false, t);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (const Hook* h = thread_hook()) (*h)(label_, done_, total_, unit_);
  if (quiet_) return;
  print(true, now());
}

void Progress::print(bool final_line, TimePoint t) {
  double el = std::chrono::duration<double>(t - start_).count();
  // The final line: this process's whole run; a running line: the recent pace.
  const Mark& b = recent_base(t);
  const Pace pc = final_line ? pace(base_, done_, total_, el)
                             : pace(b.done, done_, total_, std::chrono::duration<double>(t - b.t).count());
  const double rate = pc.rate;
  char buf[256];
  if (final_line) {
    // A resumed run counts what this process did, from where it started.
    std::snprintf(buf, sizeof buf, "%s: %llu %s%s in %.2f s (%.3g %s/s)", label_.c_str(),
                  static_cast<unsigned long long>(done_ - std::min(base_, done_)), unit_.c_str(),
                  base_ > 0 ? (" from " + std::to_string(base_)).c_str() : "", el, rate,
                  unit_.c_str());
  } else if (total_ > 0) {
    const double eta = pc.eta_s;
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
