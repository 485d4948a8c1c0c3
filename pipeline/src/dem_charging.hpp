#pragma once
// Height-resolved bed and charging observables of each DEM frame (paper
// Figs. 3–4 and the bed-state table of docs/dem.md), and their analysis at
// the end of a run: the growth rate of log10 q̄ with its uncertainty, the
// most-charged and fastest-charging layers, R_cg, spectra, breathing.
#include <span>
#include <string>
#include <vector>

#include "selfcharge/dem/run.hpp"
#include "selfcharge/io/json.hpp"

namespace selfcharge::pipeline {

// One frame's observables. Slices are one mean diameter D̄ thick from the
// floor (slice k covers [k D̄, (k+1) D̄); the top slice also holds every grain
// above it).
struct FrameObservables {
  double t_s = 0;
  std::int64_t phase = 0;
  double q_bar_C = 0;
  double polarisation_Cm = 0;  // |Σ_i p_i|, permanent + induced dipoles
  double p99_top_m = 0;        // 99th percentile of grain tops z_i + R_i
  double dense_top_m = 0;      // top of the highest slice, contiguous from the floor, with solid fraction >= 0.3
  std::vector<double> abs_q_C;       // Σ|q_i| per slice (Fig. 3a, c)
  std::vector<double> grains;        // grains per slice
  std::vector<double> mass_kg;       // Σ m_i per slice
  std::vector<double> nearest_m;     // Σ of nearest-neighbour distances per slice
  std::vector<double> solid_fraction;
  std::vector<double> temperature_m2_s2;  // granular temperature <|v − <v>|²>/3 per slice
  std::vector<double> contacts;      // touching grain pairs per slice (by the pair's midpoint)
};

std::size_t observable_slices(const dem::DemConfig& cfg);
FrameObservables frame_observables(const dem::DemRun& run, std::size_t slices);

// Per-grain dipole p_i = Σ_k q_ik R_d,i a_ik (+ the induced dipole when the
// charge model is on), 3 per grain, for the H5MD frames and the XDMF.
std::vector<double> grain_polarisation_Cm(const dem::DemRun& run);

// The charging part of summary.json (CONTRACT.md keys) and the figures.
struct ChargingAnalysis {
  io::Json summary;         // merged into summary.json
  io::Json bed_state;       // "bed_state" (generated beds)
  std::vector<double> fit_t, fit_log10;  // fitted line for q_bar.png
};
ChargingAnalysis analyse_charging(const dem::DemRun& run, std::span<const dem::Sample> samples,
                                  std::span<const FrameObservables> frames);

// q_bar.png, charge_by_height.png, spectra.png, snapshot.png in `dir`.
void plot_charging(const std::filesystem::path& dir, const dem::DemRun& run,
                   std::span<const dem::Sample> samples, std::span<const FrameObservables> frames,
                   const ChargingAnalysis& a);

}  // namespace selfcharge::pipeline
