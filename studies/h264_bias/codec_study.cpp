// The H.264 bias at slow decay (README: a = 0.5 recovered as 0.478 ± 0.007
// from OpenCV's H.264 writer). Same frames, several encodings: synth writes a
// lossless PNG sequence (the reference), FFmpeg's libx264 encodes exactly
// those frames losslessly (-qp 0) and at chosen CRF values, and OpenCV's own
// H.264 writer (synth format "h264") renders them again from the same seed.
// Every variant goes through the same analysis chain (tests/imaging/chain.hpp).
// If lossless H.264 matches PNG and the bias grows with CRF, the codec causes
// it; if PNG shows it too, the method does.
//
// Usage: imaging_codec_study [a_per_s=0.5] [seeds=2] [first_seed=1] [x264="qp 0,crf 12,crf 18,crf 23,crf 28"]
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "chain.hpp"
#include "selfcharge/imaging/synth.hpp"

namespace fs = std::filesystem;
using namespace selfcharge::imaging;

int main(int argc, char** argv) {
  const double a = argc > 1 ? std::atof(argv[1]) : 0.5;
  const int seeds = argc > 2 ? std::atoi(argv[2]) : 2;
  const int first_seed = argc > 3 ? std::atoi(argv[3]) : 1;
  std::vector<std::string> x264;
  {
    std::string list = argc > 4 ? argv[4] : "qp 0,crf 12,crf 18,crf 23,crf 28";
    for (std::size_t p = 0; p != std::string::npos;) {
      const std::size_t q = list.find(',', p);
      x264.push_back(list.substr(p, q == std::string::npos ? q : q - p));
      p = q == std::string::npos ? q : q + 1;
    }
  }
  const fs::path dir = fs::temp_directory_path() / ("selfcharge_codec_" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::printf("| seed | variant | bytes | a ± stderr | error | 95%% CI covers | chi2/dof |\n|---|---|---:|---|---:|---|---:|\n");
  for (int seed = first_seed; seed < first_seed + seeds; ++seed) {
    SynthOptions o;  // the README's accuracy videos: 480 x 360, 4 s, 110 fps
    o.a_per_s = a;
    o.width = 480;
    o.height = 360;
    o.seed = static_cast<std::uint64_t>(seed);
    o.format = "png";
    const fs::path png = dir / ("png" + std::to_string(seed));
    synthesize(png.string(), o);
    struct Variant {
      std::string name, path;
    };
    std::vector<Variant> vs{{"PNG (lossless reference)", png.string()}};
    for (const std::string& q : x264) {
      const std::string flag = q.substr(0, q.find(' ')), val = q.substr(q.find(' ') + 1);
      const fs::path out = dir / ("x264_" + flag + val + "_" + std::to_string(seed) + ".mkv");
      const std::string cmd = "ffmpeg -hide_banner -loglevel error -y -framerate 110 -i " +
                              (png / "frame_%05d.png").string() + " -threads 2 -c:v libx264 -preset medium -" +
                              flag + " " + val + " -pix_fmt gray" +
                              " " + out.string();
      if (std::system(cmd.c_str()) != 0) {
        std::fprintf(stderr, "ffmpeg failed: %s\n", cmd.c_str());
        continue;
      }
      vs.push_back({"libx264 -" + flag + " " + val + (val == "0" ? " (lossless)" : ""), out.string()});
    }
    SynthOptions ocv = o;
    ocv.format = "h264";
    const fs::path mp4 = dir / ("opencv_" + std::to_string(seed) + ".mp4");
    synthesize(mp4.string(), ocv);
    vs.push_back({"OpenCV H.264 writer (synth --format h264)", mp4.string()});
    for (const auto& v : vs) {
      SuperpositionOptions so;
      so.fps = 110;
      const auto c = testing::run_chain(v.path, so);
      std::uintmax_t bytes = 0;
      if (fs::is_directory(v.path))
        for (auto& e : fs::directory_iterator(v.path)) bytes += e.file_size();
      else
        bytes = fs::file_size(v.path);
      const bool cover = c.fit.a_ci95[0] <= a && a <= c.fit.a_ci95[1];
      std::printf("| %d | %s | %ju | %.4f ± %.4f | %+.1f%% | %s | %.2f |\n", seed, v.name.c_str(), bytes,
                  c.fit.a_per_s, c.fit.a_stderr, 100 * (c.fit.a_per_s / a - 1), cover ? "yes" : "**no**",
                  testing::chi2_per_dof(c));
      std::fflush(stdout);
    }
  }
  fs::remove_all(dir);
  return 0;
}
