#pragma once
// PNG figures of `selfcharge turing` (gnuplot via io::render_png):
//   mean_abs_C.png  log10 C̄(t) with the fitted linear region (paper Fig. 6a, b)
//   pattern.png     height-averaged C map and a vertical x–z slice (Fig. 5b, c)
//   transient.png   the diffusion-free non-normal transient (Fig. 5a)
//   rate_map.png    rates over (A, A − B), no-growth region violet (Fig. 6c)
#include <filesystem>
#include <string>

#include "selfcharge/fit/growth_rate.hpp"
#include "selfcharge/turing/rate_map.hpp"
#include "selfcharge/turing/solvers.hpp"
#include "selfcharge/turing/transient.hpp"

namespace selfcharge::pipeline {

void plot_turing_growth(const std::filesystem::path& png, const turing::RunResult& r,
                        const fit::GrowthRate& fit, double rate_dispersion_ln,
                        const turing::Series* exact_reference, const std::string& title);
void plot_turing_pattern(const std::filesystem::path& png, const turing::Grid& g,
                         const turing::Snapshot& s, const std::string& title);
void plot_turing_transient(const std::filesystem::path& png, const turing::TransientResult& tr,
                           const turing::TransientOptions& o);
void plot_turing_rate_map(const std::filesystem::path& png, const turing::RateMap& m,
                          const std::string& title);

}  // namespace selfcharge::pipeline
