// Imaging chain speed against FFmpeg's own single-threaded decode, one run,
// same file: a 10 s 640x480 MJPG AVI at 110 fps from synth. Times (wall and
// CPU of this process or of the child) for
//   (1) ffmpeg -threads 1 -i V -f null -      (decode only, one thread)
//   (2) superpose()                            (decode + gray + windows + per-frame row means)
//   (3) (2) + plate + row_profiles             (the imaging part before the level)
//   (4) (3) + choose_level + crossing_heights  (the whole imaging chain)
// and their ratios to (1). Usage: imaging_speed [seconds=10]
//        imaging_speed superpose FILE [auto|libav|opencv] [threads]
// The second form runs superpose() alone on FILE (for bench/analyze/vs_ffmpeg.sh,
// which times it as a process beside ffmpeg) and prints frames and windows.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "selfcharge/imaging/imaging.hpp"
#include "selfcharge/imaging/synth.hpp"

namespace fs = std::filesystem;
using namespace selfcharge::imaging;

namespace {
double cpu_s(int who) {
  rusage u{};
  getrusage(who, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

int main(int argc, char** argv) {
  if (argc > 2 && std::string(argv[1]) == "superpose") {
    SuperpositionOptions so;
    if (argc > 3) so.video_reader = parse_video_reader(argv[3]);
    if (argc > 4) so.decode_threads = std::atoi(argv[4]);
    const auto set = superpose(argv[2], so);
    std::printf("%d frames, %zu windows, reader %s (%s)\n", set.frames_read, set.images.size(),
                set.video_reader.c_str(), set.decoder.c_str());
    return set.images.empty() ? 1 : 0;
  }
  const double seconds = argc > 1 ? std::atof(argv[1]) : 10.0;
  const fs::path v = fs::temp_directory_path() / ("selfcharge_speed_" + std::to_string(getpid()) + ".avi");
  SynthOptions o;  // 640 x 480, 110 fps
  o.duration_s = seconds;
  o.format = "mjpg";
  const auto truth = synthesize(v.string(), o);

  double w0 = now_s(), c0 = cpu_s(RUSAGE_CHILDREN);
  const std::string cmd = "ffmpeg -hide_banner -loglevel error -threads 1 -i " + v.string() + " -f null -";
  if (std::system(cmd.c_str()) != 0) return 1;
  const double ff_wall = now_s() - w0, ff_cpu = cpu_s(RUSAGE_CHILDREN) - c0;

  SuperpositionOptions so;
  w0 = now_s();
  c0 = cpu_s(RUSAGE_SELF);
  const auto set = superpose(v.string(), so);
  const double sp_wall = now_s() - w0, sp_cpu = cpu_s(RUSAGE_SELF) - c0;
  Image mean = set.images.front();
  for (std::size_t k = 1; k < set.images.size(); ++k)
    for (std::size_t i = 0; i < mean.pixels.size(); ++i) mean.pixels[i] += set.images[k].pixels[i];
  const double plate = detect_plate_row(mean, Roi{});
  const auto prof = row_profiles(set, Roi{}, plate);
  const double pr_wall = now_s() - w0, pr_cpu = cpu_s(RUSAGE_SELF) - c0;
  const auto level = choose_level(prof);
  const auto hs = crossing_heights(prof, level.value);
  const double all_wall = now_s() - w0, all_cpu = cpu_s(RUSAGE_SELF) - c0;
  // Sanity (the result must be right, not only fast).
  if (set.frames_read != truth.frames || std::abs(plate - truth.plate_row) > 1 || hs.empty()) {
    std::fprintf(stderr, "wrong result: %d of %d frames, plate %.2f vs %.2f\n", set.frames_read,
                 truth.frames, plate, truth.plate_row);
    return 1;
  }
  std::printf("%d frames 640x480 MJPG, load average at start see header\n", truth.frames);
  std::printf("| stage | wall s | CPU s | wall / ffmpeg | frames/s (wall) |\n|---|---:|---:|---:|---:|\n");
  auto row = [&](const char* name, double w, double c) {
    std::printf("| %s | %.2f | %.2f | %.2f | %.0f |\n", name, w, c, w / ff_wall, truth.frames / w);
  };
  row("ffmpeg -threads 1 -f null (decode only)", ff_wall, ff_cpu);
  row("superpose (decode + gray + windows + row means)", sp_wall, sp_cpu);
  row("+ plate + row_profiles", pr_wall, pr_cpu);
  row("+ choose_level + crossing_heights (whole imaging chain)", all_wall, all_cpu);
  fs::remove(v);
  return 0;
}
