#pragma once
// The analyze plots (gnuplot PNGs): row profiles with the chosen level and the
// excluded noisy region (Fig. 7b), h(t) with the fit, its band and residuals (Fig. 7c).
#include <filesystem>
#include <string>
#include <vector>

#include "selfcharge/fit/exp_decay.hpp"
#include "selfcharge/imaging/imaging.hpp"

namespace selfcharge::pipeline {
// The gnuplot scripts of the figures (run_analyze draws them with io::FigureQueue).
std::string profiles_script(const imaging::RowProfiles& p, const imaging::LevelChoice& level,
                            double to_unit, const std::string& unit, const std::vector<double>& t);
std::string height_fit_script(const std::vector<double>& t, const std::vector<double>& h,
                              const std::vector<double>& herr, const fit::ExpDecayResult& fr,
                              const std::string& unit);
// a(level) with its 95% intervals, the chosen level marked; empty when no
// level gave a fit (no figure).
std::string level_sensitivity_script(const imaging::LevelSensitivity& v);
}  // namespace selfcharge::pipeline
