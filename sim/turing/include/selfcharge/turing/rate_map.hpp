#pragma once
// Rate map over (A, A − B), the paper's Fig. 6c: at every point the exact
// discrete dispersion rate (cheap) and, optionally, the rate fitted to C̄(t)
// of an exact-solver run, with the predicted no-growth region (onset false)
// marked. Stored as rate_map.h5 (dataset names in docs/turing.md); this is
// what `selfcharge compare` reads.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "selfcharge/turing/model.hpp"
#include "selfcharge/turing/solvers.hpp"

namespace selfcharge::turing {

struct RateMapOptions {
  // A values: n_A points evenly from A_min to A_max. Default 0 … 0.001,
  // the scale of the paper's pattern runs (Fig. 5b, c: A = 0.0005).
  double A_min = 0.0;
  double A_max = 0.001;
  int n_A = 11;
  // A − B values, n_AmB points from AmB_min to AmB_max (default −0.001 … 0).
  double AmB_min = -0.001;
  double AmB_max = 0.0;
  int n_AmB = 11;
  // Also run the exact solver at every point and measure the growth rate of
  // its C̄(t) with the SeriesRate given to rate_map() (as the paper's map
  // does with Euler); otherwise dispersion only.
  bool fit_runs = false;
  RunOptions run;  // t_end, n_out of those runs
  std::uint64_t seed = 1;
  // Grid spacing per point: > 0 puts this many cells across each point's
  // continuum fastest wavelength (resolved_dx, pattern.hpp; the grid's dx
  // where there is none); 0 keeps the grid's dx at every point.
  double cells_per_wavelength = 0;
  bool IsValid(std::string* error) const;
};

struct RateMap {
  std::vector<double> A, AmB;  // axes
  // Row-major [n_AmB][n_A] (A fastest). NaN where B = A − (A − B) < 0.
  std::vector<double> rate_dispersion_ln;   // Dispersion::rate, per time unit
  std::vector<double> rate_nontrivial_ln;   // Dispersion::rate_nontrivial
  std::vector<double> rate_dispersion_log10;
  std::vector<std::uint8_t> onset;          // onset_predicate (1 grows, 0 the violet region)
  std::vector<std::uint8_t> onset_discrete;
  std::vector<double> rate_fit_log10;       // NaN unless fit_runs and the run gave a rate
  std::vector<double> rate_fit_log10_stderr;
  std::vector<double> dx;                   // grid spacing used at each point
};

// The growth rate of a run's series in decades per time unit and its
// standard error (NaN: none). The simulator does not fit: the caller passes
// the fit (the turing pipeline passes its run-length-independent fit of
// log10 C̄), given the point's parameters and grid.
struct SeriesRateValue {
  double rate_log10 = 0, rate_log10_stderr = 0;
};
using SeriesRate = std::function<SeriesRateValue(const Parameters&, const Grid&, const Series&)>;

// Throws InputError when o.fit_runs is set and `series_rate` is empty.
RateMap rate_map(const Parameters& base, const Grid& g, const RateMapOptions& o,
                 const SeriesRate& series_rate = {});

}  // namespace selfcharge::turing
