#pragma once
// Spectra of a run's time series and the breathing the paper's Fig. 4 shows.
#include <cstddef>
#include <span>
#include <vector>

namespace selfcharge::analysis {

// One-sided power spectrum of a uniformly sampled series (mean removed,
// Hann window, |DFT|² normalised so Σ P = variance): frequencies k/(n dt),
// k = 0..n/2. A plain O(n²) DFT: series are a few thousand points.
struct Spectrum {
  std::vector<double> frequency_Hz, power;
  double peak_frequency_Hz = 0;  // largest power above the lowest two bins
  double peak_fraction = 0;      // that bin's share of the total power
};
Spectrum power_spectrum(std::span<const double> y, double dt_s);

// Breathing (paper Fig. 4: the charge and the bed's expansion oscillate
// together): both series detrended by a least-squares line (a growing or
// saturating q̄ would otherwise put its trend into the lowest bins), then
// one frequency with at least three periods in the window (bin k >= 3), a
// local maximum of the spectrum, holds >= 10% of the power of both, the same
// bin (±1). relative_amplitude:
// the q̄ oscillation's amplitude √(2P) over the mean of q̄.
struct Breathing {
  bool detected = false;
  double period_s = 0, relative_amplitude = 0;
};
Breathing detect_breathing(std::span<const double> q_bar, std::span<const double> delta_z, double dt_s);

// Block means of y down to at most `max_points` (spectra are O(n²)); *block
// gets the block length.
std::vector<double> block_mean(std::span<const double> y, std::size_t max_points, std::size_t* block);

}  // namespace selfcharge::analysis
