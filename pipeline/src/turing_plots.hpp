#pragma once
// PNG figures of `selfcharge turing` (gnuplot via io::render_png):
//   mean_abs_C.png  log10 C̄(t) with the fitted linear region (paper Fig. 6a, b)
//   pattern.png     height-averaged C map and a vertical x–z slice (Fig. 5b, c)
//   transient.png   the diffusion-free non-normal transient (Fig. 5a)
//   wavelength.png  measured pattern wavelength against A, with the dispersion prediction (Figs. 5b, c)
//   rate_map.png    rates over (A, A − B), no-growth region violet (Fig. 6c)
#include <filesystem>
#include <string>

#include "selfcharge/fit/growth_rate.hpp"
#include "selfcharge/pipeline/turing.hpp"
#include "selfcharge/turing/rate_map.hpp"
#include "selfcharge/turing/solvers.hpp"
#include "selfcharge/turing/transient.hpp"

namespace selfcharge::pipeline {

void plot_turing_growth(const std::filesystem::path& png, const turing::RunResult& r,
                        const AsymptoticRate& fit, const fit::GrowthRate& linear_region, double rate_dispersion_ln,
                        const turing::Series* exact_reference, const std::string& title);
void plot_turing_pattern(const std::filesystem::path& png, const turing::Grid& g,
                         const turing::Snapshot& s, const std::string& title);
void plot_turing_transient(const std::filesystem::path& png, const turing::TransientResult& tr,
                           const turing::TransientOptions& o);
// Measured pattern wavelength against A (points) with the grid's fastest
// mode and the continuum fastest wavelength (lines); the run's A marked,
// the 4-cell resolution limit dashed.
void plot_turing_wavelength(const std::filesystem::path& png, const std::vector<double>& A,
                            const std::vector<double>& measured, const std::vector<double>& predicted_grid,
                            const std::vector<double>& predicted_continuum, double dx, double A_run,
                            const std::string& title);
void plot_turing_rate_map(const std::filesystem::path& png, const turing::RateMap& m,
                          const std::string& title);

}  // namespace selfcharge::pipeline
