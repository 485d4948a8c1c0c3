#pragma once
// The fit object of docs/contract.md ("fit" in analyze's summary.json and the
// output of `selfcharge fit --json`), from a fit::ExpDecayResult.
#include "selfcharge/fit/exp_decay.hpp"
#include "selfcharge/io/json.hpp"

namespace selfcharge::pipeline {

// Contract keys first (converged, a_per_s, a_stderr, a_ci95, h0, h1,
// h0_stderr, h1_stderr, rss, r2, dof, durbin_watson, warnings), then the
// extra keys of the fit engine (profile interval, AICc, bootstrap, …).
// Non-finite numbers become null (nlohmann's rule).
io::Json fit_to_json(const fit::ExpDecayResult& r);

}  // namespace selfcharge::pipeline
