#include "selfcharge/pipeline/fit_json.hpp"

namespace selfcharge::pipeline {

io::Json fit_to_json(const fit::ExpDecayResult& r) {
  io::Json j;
  j["converged"] = r.converged;
  j["a_per_s"] = r.a_per_s;
  j["a_stderr"] = r.a_stderr;
  j["a_ci95"] = {r.a_ci95[0], r.a_ci95[1]};
  j["h0"] = r.h0;
  j["h1"] = r.h1;
  j["h0_stderr"] = r.h0_stderr;
  j["h1_stderr"] = r.h1_stderr;
  j["rss"] = r.rss;
  j["r2"] = r.r2;
  j["dof"] = r.dof;
  j["durbin_watson"] = r.durbin_watson;
  j["warnings"] = r.warnings;
  // Extra keys (allowed by the contract: "plus any extra keys").
  j["a_ci95_method"] = r.a_ci95_method;
  j["a_ci95_wald"] = {r.a_ci95_wald[0], r.a_ci95_wald[1]};
  j["a_ci95_profile"] = {r.a_ci95_profile[0], r.a_ci95_profile[1]};
  j["s"] = r.s;
  j["aicc"] = r.aicc;
  j["lag1_autocorrelation"] = r.lag1_autocorrelation;
  j["n"] = r.n;
  j["t_ref_s"] = r.t_ref;
  j["h1_at_t_ref"] = r.h1_at_t_ref;
  j["covariance_a_h0_h1"] = r.covariance;
  j["loss"] = r.loss;
  if (r.loss != "squared") j["loss_scale"] = r.loss_scale;
  j["weighted"] = r.weighted;
  j["polish"] = r.polish;
  j["iterations"] = r.iterations;
  j["bootstrap"] = r.bootstrap;
  if (r.bootstrap) {
    j["bootstrap_replicates"] = r.bootstrap_replicates;
    j["bootstrap_block_length"] = r.bootstrap_block_length;
    j["a_stderr_bootstrap"] = r.a_stderr_bootstrap;
    j["a_ci95_bootstrap"] = {r.a_ci95_bootstrap[0], r.a_ci95_bootstrap[1]};
    j["a_ci95_bootstrap_percentile"] = {r.a_ci95_bootstrap_percentile[0],
                                        r.a_ci95_bootstrap_percentile[1]};
  }
  return j;
}

}  // namespace selfcharge::pipeline
