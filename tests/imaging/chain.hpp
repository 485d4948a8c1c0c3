#pragma once
// The analysis chain of `selfcharge analyze` at library level, for tests that
// check heights and rates against a synthetic video's truth: superpose ->
// plate -> row profiles -> level -> crossing heights -> fit_exp_decay.
#include <cmath>
#include <string>
#include <vector>

#include "selfcharge/fit/exp_decay.hpp"
#include "selfcharge/imaging/imaging.hpp"

namespace selfcharge::imaging::testing {

struct Chain {
  SuperpositionSet set;
  RowProfiles profiles;
  LevelChoice level;
  std::vector<double> t, h, e;
  fit::ExpDecayResult fit;
};

inline RateFit rate_fit() {
  return [](std::span<const double> t, std::span<const double> h, std::span<const double> e) {
    const auto r = fit::fit_exp_decay(t, h, e);
    RateEstimate est;
    est.ok = r.converged;
    est.a_per_s = r.a_per_s;
    est.a_stderr = r.a_stderr;
    est.a_ci95 = r.a_ci95;
    return est;
  };
}

// `first` drops the windows before it from the fit (e.g. a decay start).
inline Chain run_chain(const std::string& input, const SuperpositionOptions& so, std::size_t first = 0) {
  Chain c;
  c.set = superpose(input, so);
  Image mean = c.set.images.front();
  for (std::size_t k = 1; k < c.set.images.size(); ++k)
    for (std::size_t i = 0; i < mean.pixels.size(); ++i) mean.pixels[i] += c.set.images[k].pixels[i];
  const double plate = detect_plate_row(mean, Roi{});
  c.profiles = row_profiles(c.set, Roi{}, plate);
  c.level = choose_level(c.profiles);
  const auto hs = crossing_heights(c.profiles, c.level.value);
  for (std::size_t k = first; k < hs.size(); ++k) {
    c.t.push_back(c.set.t_mid_s[k]);
    c.h.push_back(hs[k].height_px);
    c.e.push_back(hs[k].stderr_px);
  }
  c.fit = fit::fit_exp_decay(c.t, c.h, c.e);
  return c;
}

// χ²/dof of the fit with the heights' own standard errors.
inline double chi2_per_dof(const Chain& c) {
  double s = 0;
  for (std::size_t i = 0; i < c.h.size(); ++i) s += std::pow(c.fit.residuals[i] / c.e[i], 2);
  return s / c.fit.dof;
}

}  // namespace selfcharge::imaging::testing
