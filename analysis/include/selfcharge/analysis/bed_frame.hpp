#pragma once
// Height-resolved bed and charging observables of one DEM frame (paper
// Figs. 3–4 and the bed-state table of docs/dem.md), computed from what the
// run hands out; the simulation never sees them.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "selfcharge/dem/run.hpp"

namespace selfcharge::analysis {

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

// R_cg of the slices [lo, hi] of a frame, from their sums (grains, Σ|q|,
// mass, nearest-neighbour distances) at gravity g; NaN without grains or
// gravity.
double layers_coulomb_gravity_ratio(const FrameObservables& f, std::size_t lo, std::size_t hi, double g_m_s2);

}  // namespace selfcharge::analysis
