#pragma once
// The analyze plots (gnuplot PNGs): row profiles with the chosen level and the
// excluded noisy region (Fig. 7b), h(t) with the fit, its band and residuals (Fig. 7c).
#include <filesystem>
#include <string>
#include <vector>

#include "selfcharge/fit/exp_decay.hpp"
#include "selfcharge/imaging/imaging.hpp"

namespace selfcharge::pipeline {
void plot_profiles(const std::filesystem::path& png, const imaging::RowProfiles& p,
                   const imaging::LevelChoice& level, double to_unit, const std::string& unit,
                   const std::vector<double>& t);
void plot_height_fit(const std::filesystem::path& png, const std::vector<double>& t,
                     const std::vector<double>& h, const std::vector<double>& herr,
                     const fit::ExpDecayResult& fr, const std::string& unit);
// a(level) with its 95% intervals, the chosen level marked.
void plot_level_sensitivity(const std::filesystem::path& png, const imaging::LevelSensitivity& v);
}  // namespace selfcharge::pipeline
