#pragma once
// The analyze plots (gnuplot PNGs): row profiles with the chosen level and the
// excluded noisy region (Fig. 7b), h(t) with the fit, its band and residuals (Fig. 7c).
#include <filesystem>
#include <string>
#include <vector>

#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/fit/exp_decay.hpp"
#include "selfcharge/imaging/imaging.hpp"

namespace selfcharge::pipeline {
// Each leaves its PNG and .gp script under temporary names in `staged`
// (io::render_png_staged); run_analyze commits them with the other outputs.
void plot_profiles(const std::filesystem::path& png, const imaging::RowProfiles& p,
                   const imaging::LevelChoice& level, double to_unit, const std::string& unit,
                   const std::vector<double>& t, std::vector<AtomicFile>& staged);
void plot_height_fit(const std::filesystem::path& png, const std::vector<double>& t,
                     const std::vector<double>& h, const std::vector<double>& herr,
                     const fit::ExpDecayResult& fr, const std::string& unit,
                     std::vector<AtomicFile>& staged);
// a(level) with its 95% intervals, the chosen level marked.
void plot_level_sensitivity(const std::filesystem::path& png, const imaging::LevelSensitivity& v,
                            std::vector<AtomicFile>& staged);
}  // namespace selfcharge::pipeline
