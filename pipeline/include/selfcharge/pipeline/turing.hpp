#pragma once
// The turing job (docs/design.md §5, paper Eq. 4, Figs. 5–6): one run of the
// linear reaction–diffusion model (exact spectral solver or the paper's
// Euler scheme), its growth rate and dispersion relation, the non-normal
// transient and, optionally, the rate map over (A, A − B). Writes
// summary.json (docs/contract.md keys), turing.h5, rate_map.h5 and the figures.
#include <cstdint>
#include <string>

#include "selfcharge/fit/growth_rate.hpp"
#include "selfcharge/io/json.hpp"
#include "selfcharge/pipeline/job.hpp"
#include "selfcharge/turing/model.hpp"
#include "selfcharge/turing/rate_map.hpp"
#include "selfcharge/turing/solvers.hpp"
#include "selfcharge/turing/transient.hpp"

namespace selfcharge::pipeline {

// The growth rate of one Turing run that does not depend on when the run
// ends (docs/turing.md, "The run's rate"):
//
//  1. The fit starts when the non-normal transient of the 2 × 2 modes is
//     over (turing::transient_end: the decaying eigen-components hold at most
//     `energy_ratio` of mean|C|², which shifts log10 C̄ by ≤ 0.002 decades
//     at the default 1e−2).
//  2. After it, C̄ is a superposition of the growing modes. When many modes
//     sit in the flat top of the dispersion curve (a shell |κ| ≈ κ* in 3-D)
//     C̄ ~ e^{λ t} t^{−ν} with ν = 1/4 (Laplace's method on the shell), so the
//     slope of log10 C̄ approaches λ/ln 10 only like 1/t and any straight-line
//     fit depends on the window. The fit is therefore
//         log10 C̄ = a + r t − ν log10 t,
//     linear least squares in (a, r, ν) (ν free: 0 when one mode dominates,
//     1/4 for the shell, other values where the top sits at the grid's edge);
//     r estimates the asymptotic rate λ/ln 10.
//  3. Its uncertainty combines the least-squares error with 3 × the shift of
//     r when only the later half of the window is fitted (a deterministic
//     curve has no noise; what is uncertain is how much the estimate still
//     moves with the window; 3: the bias falls like 1/(window centre)).
//  A run shorter than twice the transient time is "run_too_short": no rate.
struct AsymptoticRate {
  bool found = false;
  std::string status;          // "ok", "run_too_short"
  double t_transient = 0;      // start of the fit window by the rule above
  double min_t_end = 0;        // the shortest run that would give a rate (2 t_transient)
  double t_begin = 0, t_end = 0;
  std::size_t points = 0;
  double rate_log10 = 0;          // r, decades per model time unit
  double rate_log10_stderr = 0;   // combined (below)
  double rate_log10_lsq_stderr = 0;
  double rate_log10_late = 0;     // r from the later half of the window (NaN: too few points)
  double nu = 0;                  // exponent of t^{−ν} in C̄
  double intercept_log10 = 0;     // a
  double rms_log10 = 0;
};

AsymptoticRate fit_asymptotic_rate(const turing::Series& s, double t_transient, std::size_t min_points = 10);


enum class TuringSolver { kExact, kEuler };
const char* to_string(TuringSolver s);
TuringSolver turing_solver_from_string(const std::string& s);  // InputError naming {solver}

struct TuringOptions {
  OutputOptions output;
  turing::Parameters parameters;  // A, B, Dp, Dc (paper Fig. 5b defaults)
  // nx, ny, nz, dx, z_boundary. dx = 0 (the default) means "resolved":
  // cells_per_wavelength cells across the continuum fastest wavelength of
  // the parameters (turing::resolved_dx; dx = 1 when there is none). The
  // paper gives no dx; with dx = 1 the Fig. 5b wavelength spans 2.1 cells
  // and pattern.png is grid-scale noise (docs/turing.md, Patterns).
  turing::Grid grid{.dx = 0.0};
  double cells_per_wavelength = 8;
  TuringSolver solver = TuringSolver::kExact;
  turing::EulerOptions euler;     // dt, allow_unstable (Euler only)
  turing::RunOptions run;         // t_end, n_out, snapshot_times
  std::uint64_t seed = 1;         // of the initial P, C
  double amplitude = 0.025;       // initial P, C uniform in [−amplitude, amplitude] (paper)
  // The paper's Fig. 6c rate ("slope of a fit of linear regions of log10 C̄
  // vs. time"), kept beside the run's rate as `linear_region`: it depends
  // on where the run ends. Its tolerances also bound the transient (below).
  fit::GrowthRateOptions rate_fit;
  // The run's rate (fit_asymptotic_rate) starts when the transient holds at
  // most this share of mean|C|² (1e−2 shifts log10 C̄ by ≤ 0.002 decades,
  // a tenth of the linear-region tolerance).
  double transient_energy_ratio = 1e-2;
  // The fitted and dispersion rates "agree" when they differ by at most
  // agreement_z standard errors of the fit.
  double agreement_z = 1.96;
  // Measured against predicted wavelength over A (Figs. 5b, c: the
  // wavelength falls as A grows), A − B held at the run's: scan_n runs of
  // the exact solver on the run's grid from scan_A_min to scan_A_max
  // (both 0: 0.4 A to 2 A). scan_n = 0: no scan, no wavelength.png.
  double scan_A_min = 0, scan_A_max = 0;
  int scan_n = 7;
  turing::TransientOptions transient;
  bool map = false;               // also the rate map (rate_map.h5, rate_map.png)
  turing::RateMapOptions map_options;
  bool IsValid(std::string* error) const;
};

// The grid a run uses: options.grid with dx resolved when it is 0.
turing::Grid resolved_grid(const TuringOptions& options);

// The fitted rate against the dispersion rate, and why they differ.
struct RateAgreement {
  bool agree = false;
  double rel_diff = 0;     // (fit − dispersion)/dispersion (NaN: no fit or no growth)
  double diff_sigmas = 0;  // |fit − dispersion| / stderr
  // "agree", "run_too_short", "transient" (the later half of the window
  // agrees: the window still starts inside the transient), "oscillatory"
  // (complex top eigenvalues: C̄ is not one exponential), "euler_diverged",
  // "unexplained". The linear model does not saturate; saturation is a
  // DEM reason only.
  std::string reason;
  std::string sentence;
};
RateAgreement rate_agreement(const AsymptoticRate& fit, double rate_dispersion_ln, bool oscillatory,
                             bool diverged, double z);

struct TuringResult {
  AsymptoticRate rate;   // of this run's C̄(t)
  fit::GrowthRate linear_region;
  RateAgreement agreement;
  double rate_dispersion_ln = 0;
  bool onset = false;
  io::Json summary;
};

TuringResult run_turing(const TuringOptions& options, const JobContext& context);

// Slope of log10 C̄(t) over its longest linear region (up to the first
// non-positive or non-finite C̄).
fit::GrowthRate fit_series_rate(const turing::Series& s, const fit::GrowthRateOptions& o);

}  // namespace selfcharge::pipeline
