#pragma once
// The analyze job (docs/design.md §1 items 1–4, paper Fig. 7): frames →
// superpositions → row profiles → plate row and gray level → crossing
// heights h(t) → fit of h0 + h1·exp(−a·t). Writes summary.json (docs/contract.md
// keys), analysis.h5, heights.csv and the figures into the output directory.
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "selfcharge/fit/exp_decay.hpp"
#include "selfcharge/imaging/imaging.hpp"
#include "selfcharge/io/json.hpp"
#include "selfcharge/pipeline/job.hpp"

namespace selfcharge::pipeline {

struct AnalyzeOptions {
  // Video file, directory of frames, or printf pattern ("img_%05d.png").
  std::string input;
  OutputOptions output;
  // Windows (window_s, t0_s, combine, fps, allow_truncated); roi_x/roi_w are
  // set from `roi` by the job.
  imaging::SuperpositionOptions superposition;
  // Region of interest in px; the whole frame when w or h is 0.
  imaging::Roi roi;
  // Image row of the plate surface (px); NaN: detected as the strongest
  // horizontal edge of the mean superposition.
  double plate_row = std::nan("");
  // Calibration (px per mm); heights in mm when > 0, in px otherwise.
  double px_per_mm = 0;
  // Gray level of the height; unset: chosen automatically (docs/design.md §3).
  std::optional<double> level;
  imaging::LevelOptions level_options;
  // Find where the bed's decay starts (imaging::find_decay_start) and fit
  // from there; superposition.t0_s then only sets where the windows begin.
  bool t0_auto = false;
  // Fit a at every gray level the automatic rule considered (a(level)), and
  // warn when a moves by more than its noise across them.
  bool level_sensitivity = true;
  // analysis.h5's superposition cube (superpositions/images) deflated
  // (shuffle + deflate 1): about 2.5x smaller on synthetic MJPG footage but
  // ~0.6 s of CPU for 10 s of 640x480, a third of the whole command's
  // decode-equivalent budget (docs/imaging.md "Speed"). Off by default: the
  // cube is also in superpositions.tif uncompressed, and a user archiving runs
  // can compress with h5repack -f SHUF -f GZIP=1.
  bool compress_cube = false;
  imaging::LevelSensitivityOptions level_sensitivity_options;
  // The fit. Its covariance is scaled by max(1, chi2/dof): an accidentally
  // small scatter must not shrink a's interval below what the height errors
  // allow (measured on slow-decay H.264 videos, docs/imaging.md).
  fit::ExpDecayOptions fit = [] {
    fit::ExpDecayOptions f;
    f.covariance_scale = fit::CovarianceScale::kAtLeastErrors;
    return f;
  }();
  // Messages name these fields in braces ({window_s}, {plate_row}, …).
  bool IsValid(std::string* error) const;
};

struct AnalyzeResult {
  int frames = 0;
  int superpositions = 0;
  double plate_row = 0;
  imaging::LevelChoice level;
  std::vector<double> t_s, h, h_stderr;
  std::size_t fit_from = 0;  // first height in the fit (t0_auto)
  std::string unit;  // "px" or "mm"
  // The row profiles (analysis.h5 profiles/gray, profiles/height):
  // profiles[k][j] is superposition k's gray value at profile_height[j] (unit).
  std::vector<std::vector<double>> profiles;
  std::vector<double> profile_height;
  fit::ExpDecayResult fit;
  std::vector<std::string> notes;  // about the input (dropped windows, …)
  io::Json summary;                // what summary.json holds
};

// Runs the whole job and writes its outputs (each atomically; a failed run
// leaves no output directory it created). Throws InputError for bad input
// (exit 2), RuntimeError for a failure while running (exit 1).
AnalyzeResult run_analyze(const AnalyzeOptions& options, const JobContext& context);

}  // namespace selfcharge::pipeline
