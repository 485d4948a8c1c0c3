#pragma once
// Drop-tower frames in, bed heights out (docs/design.md §3, paper Fig. 7a–c).
// Pixels exist only in this module; OpenCV is private to it. Heights leave in
// px above the plate; the caller converts to mm with a calibration.
#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "selfcharge/imaging/large_buffer.hpp"

namespace selfcharge::imaging {

// A grayscale image in the input's own gray units (0..255 for 8-bit,
// 0..65535 for 16-bit), row-major, row 0 at the top.
struct Image {
  int width = 0, height = 0;
  PixelBuffer pixels;  // a std::vector<float> whose large blocks are huge pages
  float at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
};

enum class Combine { Mean, Max, Sum };
Combine parse_combine(const std::string& s);  // "mean"|"max"|"sum", InputError otherwise
const char* to_string(Combine c);

// Orientation of the frames before anything else reads them: the analysis
// wants the plate at the bottom and gravity pointing down the rows. Cameras
// mounted sideways or upside down (plate at the top or at a side) are turned
// by `rotate_deg` clockwise, then mirrored by `flip`.
enum class Flip { None, Horizontal, Vertical };
Flip parse_flip(const std::string& s);  // "none"|"h"|"horizontal"|"v"|"vertical", InputError otherwise
const char* to_string(Flip f);

// Which reader decodes video files (image sequences always use OpenCV's
// imread).
//  - Libav: FFmpeg's libavformat/libavcodec directly; hands out the luma (Y)
//    plane of each frame as the gray image, with no BGR round trip, and
//    decodes on several threads (packet-parallel for intra-only codecs such as
//    MJPEG, libavcodec's frame/slice threads otherwise). Takes pixel formats
//    with an 8-bit luma plane: planar/semi-planar YUV and YUVJ, gray8.
//  - OpenCV: cv::VideoCapture (its FFmpeg backend): every frame converted to
//    BGR24 and then to gray, decoded on one thread. Takes everything FFmpeg
//    decodes (RGB codecs such as Cinepak or PNG-in-AVI, packed YUV, >8 bits,
//    all reduced to 8-bit gray).
//  - Auto (default): Libav when the stream's pixel format has an 8-bit luma
//    plane, else OpenCV. Libav is the default because it is 2-3x cheaper per
//    frame and gives the same gray levels within the rounding of the BGR
//    conversion (docs/imaging.md, "Reading video": measured difference and
//    its effect on a).
enum class VideoReader { Auto, Libav, OpenCV };
VideoReader parse_video_reader(const std::string& s);  // "auto"|"libav"|"opencv"
const char* to_string(VideoReader r);

// How the libav reader turns limited-range luma (Y in 16..235, "MPEG" range:
// H.264 yuv420p, OpenCV's H.264 writer) into gray levels.
//  - ExpandLimited (default): (Y - 16) * 255 / 219, rounded and clipped —
//    what swscale's YUV -> RGB conversion and so OpenCV's BGR -> gray gives:
//    the two readers' gray levels agree, and a level read off a profile means
//    the same as in ImageJ on the decoded frames.
//  - Coded: the coded Y values unchanged (gray levels 16..235).
// Full-range luma (YUVJ formats such as MJPEG's, gray8, or a frame flagged
// full range) is the gray image as it is.
enum class LumaMapping { ExpandLimited, Coded };
LumaMapping parse_luma_mapping(const std::string& s);  // "expand"|"coded"
const char* to_string(LumaMapping m);

struct SuperpositionOptions {
  // Window length W in seconds; the paper's time-lapse images are 200 ms (22 frames at 110 fps).
  double window_s = 0.2;
  // Start of window 0, seconds on the input's clock. Frames before it are skipped.
  double t0_s = 0.0;
  Combine combine = Combine::Mean;
  // Nominal frame rate. 0: use the container's timestamps (videos). Required
  // for image sequences, which carry no time. When given for a video it
  // overrides the container's clock (t = i / fps).
  double fps = 0.0;
  // A video that ends before the frame count its container announces is an
  // input error unless this is set (then the frames that decode are used).
  bool allow_truncated = false;
  // Columns over which per-frame row means are taken for the profile noise
  // estimate (see SuperpositionSet::row_stderr); w == 0: all columns.
  int roi_x = 0, roi_w = 0;
  // Clockwise rotation in degrees (0, 90, 180 or 270) and mirror applied to
  // every frame as it is decoded (see Flip). roi_x/roi_w refer to the turned frame.
  int rotate_deg = 0;
  Flip flip = Flip::None;
  // A decoded frame identical to the one before it carries no new exposure
  // (capture software repeating a frame it dropped, or an encoder duplicating
  // frames to keep a constant rate). Counting it would weight that instant
  // twice and, worse, make the jackknife over frames overconfident, so repeats
  // are left out of the windows and counted (SuperpositionSet::frames_repeated)
  // unless this is set.
  bool keep_repeated_frames = false;
  // Video reader (see VideoReader), its decoding threads (0: one per core;
  // the decoded frames do not depend on it) and the luma mapping.
  VideoReader video_reader = VideoReader::Auto;
  int decode_threads = 0;
  LumaMapping luma = LumaMapping::ExpandLimited;
  bool IsValid(std::string* error) const;
};

// Superpositions over windows [t0 + kW, t0 + (k+1)W).
struct SuperpositionSet {
  std::vector<Image> images;
  std::vector<double> t_start_s, t_mid_s;  // t_mid: mean timestamp of the frames in the window
  std::vector<int> frame_count;            // frames in each window
  int frames_read = 0;                     // all frames decoded
  int frames_used = 0;                     // frames inside complete windows
  double fps = 0;                          // nominal or derived from timestamps
  std::string time_source;                 // "container" | "nominal"
  std::string input_kind;                  // "video" | "directory" | "pattern"
  std::string video_reader;   // "libav" | "opencv" (videos), empty for image sequences
  std::string decoder;        // e.g. "mjpeg yuvj420p, packet-parallel 2" (libav reader)
  int decode_errors = 0;      // packets the libav reader could not decode (skipped)
  int bit_depth = 8;       // bits per sample of the container (8 or 16)
  // Bits the data actually use: high-speed cameras store 10/12/14-bit samples
  // in 16-bit files, either in the low bits (max <= 2^b - 1) or shifted to the
  // top (the low 16 - b bits always 0). Detected over all frames; gray_max is
  // 2^b - 1 for low-aligned data, 65535 otherwise.
  int effective_bit_depth = 8;
  std::string bit_alignment = "full";  // "full" | "low" (values < 2^b) | "high" (low bits zero)
  double gray_max = 255;
  // Frame accounting (videos). A drop-frame AVI announces every slot of its
  // constant-rate index but codes only some (null chunks repeat the previous
  // picture); the decoder returns the coded frames with their true
  // timestamps. Truncation is judged from the stream: the last timestamp
  // against the container's duration, or a decoder error — never from the
  // index count alone.
  int frames_announced = 0;   // the container's frame count (0 if unknown)
  double duration_s = 0;      // the container's duration, announced / fps (0 if unknown)
  double stream_end_s = 0;    // last decoded timestamp + one frame interval
  int frames_repeated = 0;    // decoded frames identical to their predecessor
  int frames_missing = 0;     // frame slots the clock skips (gaps > 1.5 intervals, null chunks)
  int timestamp_gaps = 0;     // number of such gaps
  bool truncated = false;     // stream ends before the container's duration (allow_truncated)
  int dropped_partial_windows = 0;
  std::vector<std::string> notes;          // things the user should know (dropped windows, ...)
  // Standard error of each window's mean row profile, from the scatter of the
  // per-frame row means (over the ROI columns) about their window mean:
  // row_stderr[k][row] = sd_frames / sqrt(n_frames). This is the honest noise
  // of a profile: it includes the grain-count (shot) noise, which is
  // correlated over a grain's size and which row-to-row differences miss.
  // Scaled by n for Sum; empty for Max (no such estimate).
  std::vector<std::vector<double>> row_stderr;
  // Per-frame row means over the ROI columns, [k] -> frame_count[k] x height
  // (row-major, image rows). The window's mean profile is their mean; they let
  // crossing_heights() estimate each height's uncertainty by a jackknife over
  // frames, which needs no model of how the noise is correlated. Mean mode only.
  std::vector<std::vector<float>> frame_rows;
};

// Reads `input` (video file, directory of frames, or printf pattern such as
// "frames/img_%05d.png") sequentially — never seeking, never trusting the
// container's frame count for reading — and superposes. `on_frame(n)` is
// called after each decoded frame (progress). Throws InputError on unreadable
// or empty input.
SuperpositionSet superpose(const std::string& input, const SuperpositionOptions& options,
                           const std::function<void(int)>& on_frame = {});

// Region of interest in pixel coordinates; w == 0 or h == 0 means the whole frame.
struct Roi {
  int x = 0, y = 0, w = 0, h = 0;
};
Roi parse_roi(const std::string& s);  // "x,y,w,h"
// Clamps/validates against an image size; InputError when outside.
Roi resolve_roi(const Roi& roi, int width, int height);

// Plate row: the strongest horizontal edge of the row-mean profile of `img`
// inside the ROI, in the lower part of the frame, to sub-pixel precision
// (parabola through the gradient peak). The plate's top surface is at this row.
double detect_plate_row(const Image& img, const Roi& roi);

// Row profiles (paper Fig. 7b): for each superposition, the mean over the ROI
// columns (ImageJ's row average: independent of ROI width) of each row above
// the plate, indexed by height above the plate: height_px[j] = plate_row - row_j.
struct RowProfiles {
  std::vector<double> height_px;             // ascending, > 0
  std::vector<std::vector<double>> profile;  // [superposition][j]
  std::vector<std::vector<double>> stderr_;  // same shape, or empty (see row_stderr)
  // Per-frame profiles in the same height order: [k] -> n_k x height_px.size(), or empty.
  std::vector<std::vector<float>> frames;
};
RowProfiles row_profiles(const SuperpositionSet& s, const Roi& roi, double plate_row);

// Height at which a profile first falls through `level` going up from the
// dense bed (the paper's intersection with the dotted line, Fig. 7b inset).
//  - The first downward crossing row pair (j-1, j) is found scanning up from `start`.
//  - Sub-pixel position: with fit_rows = 0, linear interpolation between the two
//    rows; with fit_rows = m > 0, a weighted straight-line fit to the 2m rows
//    around the crossing, solved for the level. The fit averages the profile
//    noise over 2m rows instead of two (it biases the height by about
//    m^2 / (6 s) px on an exponential profile of scale s: 0.2 px at s = 15).
//  - Uncertainty: first-order propagation of the per-row noise
//    (`profile_stderr`, or second differences when it is empty: var = 6 sigma^2
//    for white noise on a straight line), plus, when the noisy profile crosses
//    the level again within `ambiguity_rows` above the first crossing, the
//    spread d between first and last of those crossings as a uniform
//    uncertainty d / sqrt(12): the crossing is not better defined than that.
struct CrossingHeight {
  bool found = false;
  double height_px = 0;
  double stderr_px = 0;
  double slope_per_px = 0;  // dp/dh at the crossing (negative)
  double ambiguity_px = 0;  // spread of repeated crossings near the first
  double frame_correlation_time = 1;  // tau applied to the jackknife variance (CrossingOptions)
};
struct CrossingOptions {
  int fit_rows = 4;
  int ambiguity_rows = 20;
  // crossing_heights() smooths each profile with a Gaussian of this sigma
  // (rows) before searching: shot noise of the grains otherwise makes the
  // *first* crossing come early where the profile is shallow, which biased a
  // low by ~5% at a = 2/s on the default synthetic video (measured; 1.88 vs
  // 2.00). On an exponential profile of scale s the smoothing moves the
  // crossing by sigma^2 / (2 s) px (0.13 px at s = 15). 0 disables it.
  double smooth_rows = 2.0;
  // Frames correlated in time (grains on arcs spanning several frames, paper
  // §2: flights of tens of ms at 110 fps) make the jackknife over frames,
  // which treats them as independent, too small. With this set,
  // crossing_heights() multiplies each jackknife variance by the integrated
  // autocorrelation time tau = 1 + 2 sum_k rho_k of the jackknife
  // pseudo-values (Sokal's estimator of the variance of a mean of a
  // correlated series; lags summed while rho_k > 0, pooled over all
  // windows, tau >= 1), reported in CrossingHeight::frame_correlation_time.
  bool correlated_frames = true;
  // Where in the zone of repeated crossings (ambiguity_rows above the first)
  // the height is placed: 0 = the first crossing, 1 = the last, 0.5 = midway.
  double crossing_position = 0.0;
};
// `profile_stderr` (same length as profile, may be empty) is the per-row noise.
CrossingHeight crossing_height(std::span<const double> height_px, std::span<const double> profile,
                               double level, std::size_t start,
                               std::span<const double> profile_stderr = {},
                               const CrossingOptions& options = {});
std::size_t bed_peak_index(std::span<const double> profile);

// Automatic gray level (docs/design.md §3 reading of "just beyond the noisy
// region... little noise but the largest height discrimination"):
//  - background b and noise sigma from the top 15% of rows of all profiles
//    (median and MAD of first differences / sqrt 2);
//  - the noisy region is every gray level below b + noise_k * sigma_tail,
//    where sigma_tail is the spread of the profiles over the high-flyer
//    region (their row-to-row scatter there);
//  - among levels above it and below 90% of the weakest bed peak, take the one
//    that maximises discrimination = std over superpositions of the crossing
//    heights divided by their RMS uncertainty, after smoothing that score
//    curve over neighbouring levels (LevelOptions::score_smooth_frac).
struct LevelChoice {
  double value = 0;
  std::string mode;  // "auto" | "manual"
  double background = 0, noise_floor = 0, upper_limit = 0;
  double score = 0;
  std::vector<double> candidates, scores;
};
struct LevelOptions {
  double noise_k = 3.0;  // noisy region: below background + noise_k * sigma
  int candidates = 60;
  // The score curve is smoothed over this fraction of the candidates before
  // its maximum is taken (see choose_level); 0: the raw maximum.
  double score_smooth_frac = 0.2;
  CrossingOptions crossing;
};
LevelChoice choose_level(const RowProfiles& p, const LevelOptions& options = {});
LevelChoice manual_level(const RowProfiles& p, double value);

// Crossing heights of every superposition at `level`. When per-frame
// profiles are present (mean mode, >= 3 frames per window), each height's
// stderr is the jackknife over frames: the crossing of each leave-one-frame-out
// mean profile h_(i), var = (n-1)/n sum (h_(i) - mean)^2. It captures noise
// correlated between rows (grains span several rows) and the jumps between
// repeated crossings, which first-order propagation misses.
std::vector<CrossingHeight> crossing_heights(const RowProfiles& p, double level,
                                             const CrossingOptions& options = {});

// Start of the experiment ("t0 auto"). Real footage starts before the plate
// launches the bed: heights first rise (or sit at rest), peak when the grains
// are launched, then decay (paper Fig. 7c starts its fit at the launch). The
// decay starts at the window of maximum height (optionally after a running
// median of `median_points`), and the earliest window whose height
// is within `tolerance_sigma` combined standard errors of the maximum (or
// exactly the maximum without errors) is taken, so a flat top starts the fit
// at its beginning.
struct DecayStartOptions {
  // Odd, >= 1. 1 (default): no smoothing. A running median of 3 flattens the
  // sharp peak of a fast decay (the peak and its neighbours tie), which moved
  // the start one window early in the tests; use it only for footage with
  // single-window spikes higher than the peak.
  int median_points = 1;
  double tolerance_sigma = 0.0;  // 0: the maximum itself
  // At least this many windows must follow the start (the fit needs >= 4).
  int min_points_after = 4;
  bool IsValid(std::string* error) const;
};
struct DecayStart {
  bool found = false;
  std::size_t index = 0;   // first window of the decay
  double t_s = 0;          // its time (the t given, e.g. t_start_s or t_mid_s)
  double peak_height = 0;  // smoothed height there
  // First window to fit: the peak window may still hold part of the rise
  // (the launch falls inside it), so the fit starts one window later unless
  // the peak is the first window. Measured on the pre-launch synthetic video
  // of the tests: fitting from the peak window biased a by -11% (1.166 vs
  // 1.31), from the next window it does not.
  std::size_t fit_from = 0;
  std::size_t skipped = 0; // windows before fit_from (left out of the fit)
};
DecayStart find_decay_start(std::span<const double> t_s, std::span<const double> height,
                            std::span<const double> height_stderr = {},
                            const DecayStartOptions& options = {});

// Level sensitivity: the decay rate a(level) fitted at gray levels across the
// range the automatic rule considered ([noise_floor, upper_limit] of the
// LevelChoice), so the reader sees whether the result depends on the level.
// The fit is passed in (imaging does not depend on the fit module): the
// analysis gives fit_exp_decay; tests may give anything. The levels are
// fitted on every core, so the fit is called from several threads at once
// and must not share mutable state.
struct RateEstimate {
  bool ok = false;
  double a_per_s = 0, a_stderr = 0;
  std::array<double, 2> a_ci95{0, 0};
};
using RateFit = std::function<RateEstimate(std::span<const double> t_s, std::span<const double> h,
                                           std::span<const double> h_stderr)>;
struct LevelSensitivityOptions {
  int levels = 12;  // gray levels, evenly inside [noise_floor, upper_limit]
  CrossingOptions crossing;
  bool IsValid(std::string* error) const;
};
struct LevelSensitivity {
  std::vector<double> level;                    // gray level
  std::vector<double> a_per_s, a_stderr;        // NaN where the fit failed
  std::vector<double> a_ci95_lo, a_ci95_hi;
  std::vector<int> points;                      // superpositions crossed at that level
  double chosen_level = 0;
  RateEstimate chosen;                          // the fit at the chosen level
  double a_min = 0, a_max = 0;                  // over the levels whose fit succeeded
  // Largest |a(level) - a(chosen)| in units of the chosen fit's stderr.
  double max_shift_sigma = 0;
  int outside_chosen_interval = 0;  // levels whose a lies outside the chosen 95% interval
  // Whether a depends on the level beyond the noise of each a(level): the
  // weighted scatter chi2 = sum (a_L - a_mean)^2 / se_L^2 over the levels
  // with a fit, against its dof (levels - 1). The a(level) of one video are
  // positively correlated (same frames), which makes chi2 smaller under
  // "no dependence": the test errs towards not flagging. Flagged when chi2 >
  // dof + 3 sqrt(2 dof) (about p < 0.01); counting levels outside the chosen
  // interval instead flags honest videos (12 noisy estimates, some fall
  // outside by chance — measured on the synthetic video of the tests).
  double chi2 = 0;
  int chi2_dof = 0;
  bool sensitive = false;
  std::string verdict;  // one sentence for the summary
};
// `t_s` holds one time per superposition (t_mid_s). Levels not crossed by
// every superposition use the superpositions that are crossed (points < n);
// fewer than 4 crossed: no fit at that level.
LevelSensitivity level_sensitivity(const RowProfiles& p, std::span<const double> t_s,
                                   const LevelChoice& choice, const RateFit& fit,
                                   const LevelSensitivityOptions& options = {});

// A strip of superpositions side by side (paper Fig. 7a) as an 8-bit PNG, with
// the plate row (blue) and each crossing height (red) drawn; written atomically.
void write_superposition_strip(const SuperpositionSet& s, double plate_row,
                               const std::vector<CrossingHeight>& heights,
                               const std::string& png_path, int max_panels = 12);
// The same strip as PNG bytes (for a caller that writes it with other outputs).
std::string superposition_strip_png(const SuperpositionSet& s, double plate_row,
                                    const std::vector<CrossingHeight>& heights, int max_panels = 12);

// Pixel-wise mean of all superpositions (the plate detection's image).
Image mean_image(const SuperpositionSet& s);

}  // namespace selfcharge::imaging
