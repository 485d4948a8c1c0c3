#pragma once
// Progress on stderr for long work (CONTRACT.md): on a terminal a single
// self-overwriting line with rate and ETA; otherwise a plain line every
// `interval_s` seconds; nothing when quiet.
#include <chrono>
#include <cstdint>
#include <string>

namespace selfcharge {

class Progress {
 public:
  // `total` may be 0 when unknown (no ETA then). `unit` names what is counted ("frames", "steps").
  Progress(std::string label, std::uint64_t total, std::string unit, bool quiet,
           double interval_s = 5.0);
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

  struct Pace {
    double rate = 0;  // units per second of this process
    double eta_s = 0;
  };
  // The rate of the work done since `base` over `elapsed_s`, and the time left at it.
  static Pace pace(std::uint64_t base, std::uint64_t done, std::uint64_t total, double elapsed_s);

 private:
  void print(bool final_line);
  std::string label_, unit_;
  std::uint64_t total_, done_ = 0, base_ = 0;
  bool quiet_, tty_, finished_ = false;
  double interval_s_;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace selfcharge
