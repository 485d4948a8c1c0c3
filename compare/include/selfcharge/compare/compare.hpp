#pragma once
// Measured bed-height decay rates against simulated charging-rate maps
// (docs/design.md §7). Everything here computes; the compare job
// (pipeline/compare.hpp) writes the report.
//
// Conventions, stated once (and printed in every report):
//  - The experiment's a is the natural-log rate of h(t) = h0 + h1 e^(−a t),
//    in 1/s (paper Fig. 7c).
//  - The simulators' rates are slopes of log10 of the mean charge (decades per
//    time unit; paper Figs. 2c, 6c): rate_ln = rate_log10 · ln 10.
//  - The height follows the force, h ~ KE/F (paper, Results), and F grows like
//    q^n: with charges of both signs growing, F ∝ q² and a_h = n · a_q with
//    n = 2. So a measured a corresponds to a charge rate
//    a_q,log10 = a / (n · ln 10) decades per second (1.31 1/s → 0.284 dec/s).
//  - Turing rates are per model time unit. A rate in 1/s needs a time scale
//    τ (seconds per model time unit): rate_per_s = rate_per_unit / τ. Without
//    τ only the dimensionless side of the onset is compared: a measured
//    growth (a > 0 with its interval above 0) is consistent with the points
//    that grow (onset true).
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace selfcharge::compare {

struct Conventions {
  // Exponent n of a_h = n · a_q (F ∝ q^n). Default 2 (F ∝ q²).
  double exponent_n = 2.0;
  // Seconds per Turing model time unit; NaN: none (onset side only).
  double turing_time_scale_s = std::nan("");
  // Half-width of a point's own interval in standard errors (1.96: 95%).
  double z = 1.96;
  bool IsValid(std::string* error) const;
  bool has_time_scale() const { return std::isfinite(turing_time_scale_s); }
};

// a_h (natural log, 1/s) → charge rate in decades per second.
double height_rate_to_charge_log10(double a_h_per_s, const Conventions& c);
// Charge rate in decades per second → a_h (natural log, 1/s).
double charge_log10_to_height_rate(double rate_log10_per_s, const Conventions& c);

// The gray-level sensitivity of an analyze run (its summary.json
// "level_sensitivity"): the same fit at gray levels around the chosen one.
struct LevelSensitivity {
  std::vector<double> levels, a_per_s, a_stderr;
  bool consistent = false;  // as the analyze job judged it
};

// One measurement: an analyze directory (summary.json with "fit" and
// "heights") or a fit JSON (the fit object of docs/contract.md).
struct Measurement {
  std::string label;                 // "bare plate", or the file name
  std::filesystem::path source;      // what was read
  std::string kind;                  // "analyze" or "fit"
  double a_per_s = std::nan(""), a_stderr = std::nan("");
  double a_ci95_lo = std::nan(""), a_ci95_hi = std::nan("");
  double r2 = std::nan(""), h0 = std::nan(""), h1 = std::nan("");
  bool converged = false;
  // h(t) of an analyze run (empty for a fit JSON).
  std::vector<double> t_s, h, h_stderr;
  std::string h_unit;
  double level = std::nan("");
  std::optional<LevelSensitivity> level_sensitivity;  // absent: not in the input
  std::vector<std::string> warnings;
};

// Reads PATH (a directory holding summary.json, or a JSON file). InputError
// (one line) when it is neither an analyze directory nor a fit JSON, or holds
// no finite rate with an interval.
Measurement read_measurement(const std::filesystem::path& path, const std::string& label = "");

// z-test of two measurements: differ when |a1 − a2| > z · sqrt(se1² + se2²).
struct Difference {
  double delta = 0, sigma = 0, z_score = 0;
  bool differ = false;
};
Difference difference(const Measurement& m1, const Measurement& m2, double z = 1.96);

// A rate map over two parameters, read from a sweep's rate_map.h5 or a
// `turing --map` rate_map.h5. Row-major [ny][nx], x fastest.
struct RateMap {
  std::filesystem::path source;
  std::string simulator;       // "dem" or "turing"
  std::string x_name, y_name;  // "chi_e", "eta" or "A", "A_minus_B"
  std::string x_label, y_label;
  std::vector<double> x, y;
  std::vector<double> rate_log10;         // decades per time unit; NaN: no rate
  std::vector<double> rate_log10_stderr;  // NaN/0: unknown (the point's interval is its value)
  std::vector<int> onset;                 // Turing only: 1 grows, 0 no-growth (empty otherwise)
  std::vector<int> done;                  // 1: the point was computed (all 1 for turing --map files)
  std::string time_unit;                  // "s" or "model time unit"
  std::string rate_source;                // which dataset the rates come from
  std::string bed;                        // which bed / model the map comes from
  std::string config_text;                // the sweep config that made it (sweep maps)
  std::vector<std::string> notes;
  std::size_t nx() const { return x.size(); }
  std::size_t ny() const { return y.size(); }
  std::size_t index(std::size_t ix, std::size_t iy) const { return iy * x.size() + ix; }
};

// InputError (one line) when the file is missing, not HDF5, or lacks the
// axes or rate datasets, or their shapes disagree.
RateMap read_rate_map(const std::filesystem::path& path);

// How a map is compared: in decades per second (DEM, Turing with a time
// scale) or only by the onset side (Turing without one).
enum class CompareMode { kRate, kOnsetSide };
const char* to_string(CompareMode m);

struct Consistency {
  CompareMode mode = CompareMode::kRate;
  // The measured interval in the map's units (decades per map time unit);
  // NaN in onset-side mode.
  double target = std::nan(""), target_lo = std::nan(""), target_hi = std::nan("");
  std::vector<int> consistent;  // per point, [ny][nx]
  std::size_t count = 0, with_rate = 0;
  bool any = false;
  // Bounding ranges of the consistent points; NaN when none.
  double x_min = std::nan(""), x_max = std::nan(""), y_min = std::nan(""), y_max = std::nan("");
  // Onset-side mode: the measured sign (+1 growth, −1 decay, 0 undecided:
  // the interval contains 0, so every point with a rate is consistent).
  int measured_sign = 0;
  std::string sentence;  // one sentence for the report
};

// A point is consistent when its own interval (rate ± z·stderr; the value
// alone when the stderr is unknown) overlaps the measured interval converted
// to the map's units with `conventions`. In onset-side mode a point is
// consistent when its onset agrees with the measured sign (growth when the
// measured interval lies above 0).
Consistency consistent_region(const RateMap& map, double a_per_s, double a_lo, double a_hi,
                              const Conventions& conventions);

// The value a map's rates are compared with: decades per map time unit for
// a measured a (natural log, 1/s). NaN when the map is in model time units
// and no time scale is given.
double measured_in_map_units(const RateMap& map, double a_per_s, const Conventions& c);

// Iso-lines of a gridded field by marching squares (cells with a NaN corner
// are skipped): segments (x0, y0, x1, y1) where the bilinear interpolant
// crosses `level`.
struct Segment {
  double x0, y0, x1, y1;
};
std::vector<Segment> iso_line(const std::vector<double>& x, const std::vector<double>& y,
                              const std::vector<double>& field, double level);

}  // namespace selfcharge::compare
