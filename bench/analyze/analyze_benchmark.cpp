// analyze throughput against decoding alone, same file, same run: a 640x480
// MJPG AVI from `synth`, read (1) by a bare cv::VideoCapture loop, (2) by
// imaging::superpose (decode + gray + window mean + per-frame row means),
// (3) by pipeline::run_analyze, the very function `selfcharge analyze` runs
// (the chain, the fit, analysis.h5, heights.csv, figures, summary.json), and
// (4) by the command itself (process start included). The ratios to (1) are
// what the README quotes. Each benchmark checks its result once (OpenCV's
// SANITY_CHECK idea) so a fast wrong answer is caught.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <opencv2/videoio.hpp>

#include "selfcharge/imaging/imaging.hpp"
#include "selfcharge/imaging/synth.hpp"
#include "selfcharge/pipeline/analyze.hpp"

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

static void BM_AnalyzeJob(benchmark::State& st) {
  video();
  const fs::path out = fs::temp_directory_path() / ("selfcharge_bench_job_" + std::to_string(getpid()));
  selfcharge::pipeline::AnalyzeOptions o;
  o.input = video();
  o.output = {out, true};
  const selfcharge::pipeline::JobContext quiet{true, "analyze_benchmark"};
  long frames = 0;
  for (auto _ : st) {
    const auto r = selfcharge::pipeline::run_analyze(o, quiet);
    if (r.superpositions != 20 || !(r.h.front() > r.h.back()) || !r.fit.converged)
      st.SkipWithError("heights do not decay or the fit failed");
    frames += r.frames;
  }
  fs::remove_all(out);
  st.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_AnalyzeJob)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0)->Repetitions(3);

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
