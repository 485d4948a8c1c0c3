#pragma once
// The Turing time scale τ (seconds per model time unit) calibrated on DEM
// rates (docs/compare.md, "Calibrating the Turing time scale").
//
// The paper associates A with χe and A − B with η ("This correspondence is
// not exact"). Read as a linear map through its two Fig. 5b, c pairs
// ((χe, η) = (1, 1) ↔ (A, A − B) = (5e−4, −1e−4) and (1, 0.6) ↔
// (5e−4, −5e−4)):
//     A = a_A χe,   A − B = b_0 + b_η η,   a_A = 5e−4, b_0 = −1.1e−3, b_η = 1e−3.
// A DEM point's rate r_i ± σ_i (decades/s) is then predicted as R(A_i, A_i −
// B_i)/τ, R the Turing map's rate (decades per model time unit) bilinearly
// interpolated. With the correspondence fixed, 1/τ is weighted linear least
// squares (weights 1/σ_i²); with kFitLinear (a stated option) a_A, b_0, b_η
// are fitted too (Nelder–Mead on χ² with 1/τ profiled out). τ's error is
// the least-squares one, scaled by sqrt(χ²/dof) when that exceeds 1. The
// held-out check is leave-one-out: each point predicted by the fit to the
// others.
#include <filesystem>
#include <string>
#include <vector>

#include "selfcharge/compare/compare.hpp"

namespace selfcharge::compare {

struct DemPoint {
  double chi_e = 0, eta = 0;
  double rate_log10_per_s = 0, rate_log10_stderr_per_s = 0;
  std::string source;  // file (and point) it came from
};

// A DEM rate map's points with a rate and a standard error above 1e−9
// decades/s (a flat q̄ fits to 0 ± 1e−12 and says nothing), or one
// DEM run directory's summary.json (charging.chi_e, charging.eta,
// rate_log10_per_s, rate_log10_stderr_per_s). InputError (one line) otherwise.
std::vector<DemPoint> dem_points(const RateMap& dem_map);
std::vector<DemPoint> read_dem_points(const std::filesystem::path& map_or_run_dir);

struct Correspondence {
  double a_A = 5e-4, b_0 = -1.1e-3, b_eta = 1e-3;
  double A(double chi_e) const { return a_A * chi_e; }
  double AmB(double eta) const { return b_0 + b_eta * eta; }
};

enum class CorrespondenceMode { kPaper, kFitLinear };
const char* to_string(CorrespondenceMode m);
CorrespondenceMode correspondence_mode_from_string(const std::string& s);  // "paper" | "linear"

// Bilinear interpolation of a map's rate at (x, y); NaN outside the axes or
// where a corner has no rate.
double interpolate_rate(const RateMap& map, double x, double y);

struct CalibratedPoint {
  DemPoint dem;
  double A = 0, AmB = 0;
  double turing_rate_log10_per_unit = 0;  // NaN: outside the Turing map
  double predicted_log10_per_s = 0;       // R/τ of the fit to all points
  double z = 0;                           // (r − R/τ)/σ
  double held_out_predicted_log10_per_s = 0, held_out_z = 0;  // fit without this point
};

struct Calibration {
  bool ok = false;
  // "ok", "too_few_points", "no_positive_scale", "scale_not_determined"
  // (1/τ within 2 standard errors of 0)
  std::string status;
  CorrespondenceMode mode = CorrespondenceMode::kPaper;
  Correspondence correspondence;
  double tau_s = 0, tau_stderr_s = 0;
  double chi2 = 0;
  int dof = 0;
  double chi2_per_dof = 0;
  bool fits = false;  // χ²/dof within 3 standard deviations of its expectation (1 + 3 sqrt(2/dof))
  std::size_t points_used = 0, points_outside = 0;
  double held_out_rms_z = 0, held_out_median_rel_err = 0;
  std::vector<CalibratedPoint> points;
  std::string sentence;
};

Calibration calibrate_time_scale(const std::vector<DemPoint>& dem, const RateMap& turing, CorrespondenceMode mode,
                                 const Correspondence& start = {});

}  // namespace selfcharge::compare
