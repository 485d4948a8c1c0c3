#pragma once
// The dem job's figures (a missing gnuplot only warns).
//  - plot_run: kinetic_energy.png, bed_height.png (every run);
//  - plot_charging: q_bar.png (Fig. 2a: log10 q̄ with the fitted line),
//    charge_by_height.png (Fig. 3a, c), r_cg.png (Fig. 3b, d), spectra.png
//    (Fig. 4), snapshot.png (Fig. 1), for a charging run.
#include <filesystem>
#include <span>

#include "selfcharge/analysis/charging.hpp"
#include "selfcharge/dem/run.hpp"

namespace selfcharge::pipeline {

void plot_run(const std::filesystem::path& dir, const dem::DemRun& run, std::span<const dem::Sample> samples);
void plot_charging(const std::filesystem::path& dir, const dem::DemRun& run,
                   std::span<const dem::Sample> samples, std::span<const analysis::FrameObservables> frames,
                   const analysis::ChargingAnalysis& a);

}  // namespace selfcharge::pipeline
