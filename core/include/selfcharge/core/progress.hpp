#pragma once
// Progress on stderr for long work (docs/contract.md): on a terminal a single
// self-overwriting line with rate and ETA; otherwise a plain line every
// `interval_s` seconds; nothing when quiet.
//
// The rate and ETA of the running lines are those of the last ~30 s of wall
// time (kWindowS), not the average since the start: a run whose pace changes
// (the DEM's fast settling, then its slower charging) would otherwise show
// the early pace's ETA long after it stopped applying. The final line gives
// the average over the whole run.
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace selfcharge {

class Progress {
 public:
  // `total` may be 0 when unknown (no ETA then). `unit` names what is counted ("frames", "steps").
  Progress(std::string label, std::uint64_t total, std::string unit, bool quiet,
           double interval_s = 5.0);
  // The same with `clock` in place of steady_clock::now (tests script the time).
  using Clock = std::function<std::chrono::steady_clock::time_point()>;
  Progress(std::string label, std::uint64_t total, std::string unit, bool quiet, double interval_s,
           Clock clock);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // A resumed run starts at `done` > 0: rate and ETA count only the work of this process.
  void resume_from(std::uint64_t done);
  // The total as it is now known (a DEM run learns its length when its
  // settling phase ends, usually long before the settling budget).
  void set_total(std::uint64_t total) { total_ = total; }
  void update(std::uint64_t done);  // cheap when nothing is printed
  void finish();                    // prints the final line (count, wall time)

  static bool& global_quiet();  // set once by the CLI's --quiet

  // A host's view of the progress (the Python module's callback, python/):
  // while set, update() and finish() of every Progress on this thread call
  // it, quiet or not, with the label, count, total (0: unknown) and unit.
  using Hook = std::function<void(const std::string& label, std::uint64_t done, std::uint64_t total,
                                  const std::string& unit)>;
  static const Hook*& thread_hook();

  struct Pace {
    double rate = 0;  // units per second of this process
    double eta_s = 0;
  };
  // The rate of the work done since `base` over `elapsed_s`, and the time left at it.
  static Pace pace(std::uint64_t base, std::uint64_t done, std::uint64_t total, double elapsed_s);

  // How far back the running lines' rate looks, in seconds of wall time.
  static constexpr double kWindowS = 30.0;

 private:
  using TimePoint = std::chrono::steady_clock::time_point;
  // The count at a moment: the rate between two marks is the pace then.
  struct Mark {
    TimePoint t;
    std::uint64_t done = 0;
  };
  // One mark per kWindowS / kMarksPerWindow at most, so the ring (one more
  // than that) always reaches at least kWindowS back once it is full.
  static constexpr std::size_t kMarksPerWindow = 16;

  TimePoint now() const { return clock_ ? clock_() : std::chrono::steady_clock::now(); }
  void mark(TimePoint t, std::uint64_t done);
  const Mark& recent_base(TimePoint t) const;
  void print(bool final_line, TimePoint t);

  std::string label_, unit_;
  std::uint64_t total_, done_ = 0, base_ = 0;
  bool quiet_, tty_, finished_ = false;
  double interval_s_;
  Clock clock_;
  TimePoint start_, last_;
  std::array<Mark, kMarksPerWindow + 1> marks_{};
  std::size_t marks_n_ = 0, newest_ = 0;  // marks held; index of the newest
};

}  // namespace selfcharge
