// analyze throughput against decoding alone, same file, same run (issue 2):
// a 640x480 MJPG AVI from `synth`, read (1) by a bare cv::VideoCapture loop,
// (2) by imaging::superpose (decode + gray + window mean + per-frame row
// means), (3) by the whole imaging chain (superpose, plate, profiles, auto
// level with its jackknife, crossings). The ratio (2)/(1) and (3)/(1) is what
// the README quotes. Each benchmark checks its result once (OpenCV's
// SANITY_CHECK idea) so a fast wrong answer is caught.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <opencv2/videoio.hpp>

#include "selfcharge/imaging/imaging.hpp"
#include "selfcharge/imaging/synth.hpp"

namespace fs = std::filesystem;
using namespace selfcharge::imaging;

namespace {
const std::string& video() {
  static std::string path = [] {
    fs::path p = fs::temp_directory_path() / ("selfcharge_bench_" + std::to_string(getpid()) + ".avi");
    SynthOptions o;  // 640x480, 110 fps, 4 s, MJPG
    o.format = "mjpg";
    synthesize(p.string(), o);
    return p.string();
  }();
  return path;
}
struct Cleanup {
  ~Cleanup() {
    std::error_code ec;
    fs::remove(video(), ec);
  }
} cleanup_at_exit;
}  // namespace

static void BM_DecodeOnly(benchmark::State& st) {
  video();  // make the file outside the timed loop
  long frames = 0;
  for (auto _ : st) {
    cv::VideoCapture cap(video(), cv::CAP_FFMPEG);
    cv::Mat f;
    long n = 0;
    while (cap.read(f)) ++n;
    if (n != 440) st.SkipWithError("decode-only read a wrong number of frames");
    frames += n;
  }
  st.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DecodeOnly)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0)->Repetitions(3);

static void BM_Superpose(benchmark::State& st) {
  long frames = 0;
  for (auto _ : st) {
    SuperpositionOptions o;
    auto s = superpose(video(), o);
    if (s.images.size() != 20 || s.frames_read != 440) st.SkipWithError("wrong superposition count");
    frames += s.frames_read;
  }
  st.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Superpose)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0)->Repetitions(3);

static void BM_ImagingChain(benchmark::State& st) {
  long frames = 0;
  for (auto _ : st) {
    SuperpositionOptions o;
    auto s = superpose(video(), o);
    Image mean = s.images[0];
    double plate = detect_plate_row(mean, Roi{});
    auto p = row_profiles(s, Roi{}, plate);
    auto L = choose_level(p);
    auto hs = crossing_heights(p, L.value);
    if (hs.size() != 20 || !hs.front().found || !(hs.front().height_px > hs.back().height_px))
      st.SkipWithError("heights do not decay");
    frames += s.frames_read;
  }
  st.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ImagingChain)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0)->Repetitions(3);

// (4) the whole `selfcharge analyze` command: process start, the chain, the
// fit, analysis.h5, heights.csv, three PNGs and summary.json.
static void BM_AnalyzeCommand(benchmark::State& st) {
  video();
  fs::path out = fs::temp_directory_path() / ("selfcharge_bench_out_" + std::to_string(getpid()));
  std::string cmd = std::string(SELFCHARGE_BIN) + " -q analyze " + video() + " --out " + out.string() +
                    " --force";
  long frames = 0;
  for (auto _ : st) {
    if (std::system(cmd.c_str()) != 0 || !fs::exists(out / "summary.json"))
      st.SkipWithError("analyze command failed");
    frames += 440;
  }
  fs::remove_all(out);
  st.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_AnalyzeCommand)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0)->Repetitions(3);

BENCHMARK_MAIN();
