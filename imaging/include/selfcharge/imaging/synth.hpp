#pragma once
// Synthetic drop-tower videos with a known decay rate (`selfcharge synth`).
//
// Scene (side view, row 0 at the top): dark background, a gray plate at the
// bottom, a dense bright resting layer on it, and hopping grains above whose
// heights above the layer follow an exponential distribution of scale
//   s(t) = h0 + h1 * exp(-a t)            [px]
// with the number of hoppers proportional to s(t), so the mean density at
// height z is c * exp(-z / s(t)) with c constant in time. A fixed gray level
// L is then crossed at z_L(t) = s(t) * ln(c / (L - background)): exactly
// h0' + h1' e^{-a t} with the same a — the truth the analysis must recover.
// Added: a few high-flying outliers per frame (the paper's noisy region) and
// Gaussian sensor noise.
#include <cstdint>
#include <functional>
#include <string>

namespace selfcharge::imaging {

struct SynthOptions {
  double a_per_s = 1.31;  // the paper's measured rate (Fig. 7c)
  double h0_px = 15.0, h1_px = 45.0;
  double duration_s = 4.0;
  double fps = 110.0;  // the paper's camera
  int width = 640, height = 480;
  double plate_top_frac = 0.85;  // plate surface at this fraction of the height
  int bed_px = 12;               // thickness of the dense resting layer
  double hoppers_per_100px = 1000; // hopping grains per 100 px of width at t = 0
  double grain_radius_px = 2.0;
  int outliers_per_frame = 2;
  double noise_gray = 2.0;  // sensor noise, in 8-bit gray levels
  std::uint64_t seed = 1;
  // "auto" (from the extension: .avi -> mjpg, .mp4/.mkv -> h264, none -> png),
  // "mjpg", "h264", "png" (8-bit frame directory), "tiff16" (16-bit frame directory).
  std::string format = "auto";
  int mjpg_quality = 90;
  // Pre-launch phase: for t < prelaunch_s the scale rises linearly from h0 to
  // h0 + h1 (the plate starting to shake the bed up), then decays,
  //   s(t) = h0 + h1 exp(-a (t - prelaunch_s)).
  // The truth for find_decay_start(); 0: the decay starts at t = 0.
  double prelaunch_s = 0;
  // Ballistic grains: > 0 makes the hoppers persist on parabolic arcs instead
  // of being redrawn every frame, so consecutive frames are correlated as in
  // a real bed. A grain with its apex at h0 + h1 stays airborne `arc_frames`
  // frames. Apexes at launch are exponential with scale s(t) and launches a
  // Poisson process of rate proportional to sqrt(s): grains in flight then have
  // Gamma(3/2, s) apexes and uniform phases, whose snapshot height density is
  // exactly exp(-z/s)/s — the same truth as the independent frames.
  double arc_frames = 0;
  bool IsValid(std::string* error) const;
};

struct SynthTruth {
  std::string format;
  int frames = 0, width = 0, height = 0, bit_depth = 8;
  double plate_row = 0;  // plate surface, as the analysis should find it
};

// Writes the video (or frame directory) at `out_path` atomically (temporary +
// rename). Throws InputError on bad options, RuntimeError on write failure.
SynthTruth synthesize(const std::string& out_path, const SynthOptions& options,
                      const std::function<void(int)>& on_frame = {});

}  // namespace selfcharge::imaging
