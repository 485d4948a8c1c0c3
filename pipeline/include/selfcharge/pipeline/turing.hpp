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

enum class TuringSolver { kExact, kEuler };
const char* to_string(TuringSolver s);
TuringSolver turing_solver_from_string(const std::string& s);  // InputError naming {solver}

struct TuringOptions {
  OutputOptions output;
  turing::Parameters parameters;  // A, B, Dp, Dc (paper Fig. 5b defaults)
  turing::Grid grid;              // nx, ny, nz, dx, z_boundary
  TuringSolver solver = TuringSolver::kExact;
  turing::EulerOptions euler;     // dt, allow_unstable (Euler only)
  turing::RunOptions run;         // t_end, n_out, snapshot_times
  std::uint64_t seed = 1;         // of the initial P, C
  double amplitude = 0.025;       // initial P, C uniform in [−amplitude, amplitude] (paper)
  // Growth rate of C̄(t): slope of log10 C̄ over its longest linear region
  // (paper Fig. 6c "slope of a fit of linear regions of log10 C̄ vs. time").
  fit::GrowthRateOptions rate_fit;
  turing::TransientOptions transient;
  bool map = false;               // also the rate map (rate_map.h5, rate_map.png)
  turing::RateMapOptions map_options;
  bool IsValid(std::string* error) const;
};

struct TuringResult {
  fit::GrowthRate rate;  // of this run's C̄(t)
  double rate_dispersion_ln = 0;
  bool onset = false;
  io::Json summary;
};

TuringResult run_turing(const TuringOptions& options, const JobContext& context);

// Slope of log10 C̄(t) over its longest linear region (up to the first
// non-positive or non-finite C̄).
fit::GrowthRate fit_series_rate(const turing::Series& s, const fit::GrowthRateOptions& o);

}  // namespace selfcharge::pipeline
