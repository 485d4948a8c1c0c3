#pragma once
// The analysis of a charging DEM run at its end, as typed results: the
// growth rate of log10 q̄ with its uncertainty, the spectra of q̄ and Δz and
// the breathing (paper Fig. 4), the bed by height over the charging window
// (the most-charged and fastest-charging layers), and R_cg per frame for the
// whole bed and the fastest-charging layers (Figs. 3b, d). No files, no
// JSON: the dem job writes these (pipeline/src/dem/).
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "selfcharge/analysis/bed_frame.hpp"
#include "selfcharge/analysis/spectrum.hpp"
#include "selfcharge/dem/run.hpp"
#include "selfcharge/fit/growth_rate.hpp"

namespace selfcharge::analysis {

// The growth rate of log10 q̄ over the charging window (agitation). `rule`
// says which window was fitted; `fallback` when no linear region passed the
// linearity and minimum-change rules and the whole window was fitted.
struct ChargeGrowth {
  fit::GrowthRate rate;
  std::string rule;
  bool fallback = false;
  std::vector<double> line_t, line_log10;  // the fitted line's end points (empty when not found)
};

// Averages over the frames of the charging window, per one-diameter slice.
struct BedByHeight {
  double slice_m = 0;
  double dense_top_m = 0, p99_height_m = 0;
  std::size_t most_charged_slice = 0;
  std::size_t fastest_slice = 0;
  bool fastest_found = false;             // some slice's charge has a finite growth rate
  std::vector<double> abs_charge_C, grains, solid_fraction, granular_temperature_m2_s2, contacts;
  std::vector<double> charge_growth_log10_per_s;  // NaN where a slice had < 1 grain on average
};

// The growth rate read as collision frequency × gain per collision, over the
// fit window of the growth rate (found: a window was fitted and holds >= 2
// samples).
struct TouchDecomposition {
  bool found = false;
  // First touches a grain takes part in, per second: 2 Δ(first touches) / (N Δt)
  // (each first touch is one pair, two grains).
  double touches_per_grain_per_s = 0;
  // Share of the contact starts that were re-touches (no neutralisation):
  // Δ re-touches / (Δ first touches + Δ re-touches); NaN without any.
  double retouch_fraction = 0;
  // Decades of q̄ per grain-touch: rate_log10 / touches_per_grain_per_s.
  double log10_gain_per_touch = 0;
};

struct ChargingAnalysis {
  ChargeGrowth growth;
  TouchDecomposition touches;
  Spectrum q_bar_spectrum, delta_z_spectrum;
  double spectrum_resolution_Hz = 0;
  Breathing breathing;
  // From the frames (false when the run has no frame in its charging window).
  bool has_bed = false;
  BedByHeight bed;
  std::size_t layers_lo = 0, layers_hi = 0;  // the fastest-charging layers: three slices about the fastest
  std::vector<double> r_cg_bed, r_cg_layers;  // per frame (every frame, settling included)
};

// samples: the run's time series; frames: its frame observables (phase set);
// sample_interval_s: the series' spacing; gravity_m_s2: |g|; slice_m: the
// frames' slice thickness (one mean diameter).
// grains: N.
ChargingAnalysis analyse_charging(std::span<const dem::Sample> samples, std::span<const FrameObservables> frames,
                                  double sample_interval_s, double gravity_m_s2, double slice_m, std::size_t grains);

// The growth rate of log10 q̄ (ly) over t: the linear region that changes it
// most, or the whole window when no region passes (fallback).
ChargeGrowth fit_charge_growth(const std::vector<double>& t, const std::vector<double>& ly);

// The decomposition over [t_begin, t_end] of the samples (agitation only).
TouchDecomposition touch_decomposition(std::span<const dem::Sample> samples, double t_begin, double t_end,
                                       double rate_log10_per_s, std::size_t grains);

// log10 q̄ of the agitation at a coarse spacing: the first sample at or after
// each multiple of interval_s since the first kick (t_s counts from the first
// kick). The record a rate map keeps of each point's run, small enough to
// commit (150 rows for 1.5 s at 10 ms).
struct CoarseSeries {
  double interval_s = 0;
  std::vector<double> t_s, log10_q_bar_C;
};
CoarseSeries coarse_log10_q_bar(std::span<const dem::Sample> samples, double first_kick_s, double interval_s);

}  // namespace selfcharge::analysis
