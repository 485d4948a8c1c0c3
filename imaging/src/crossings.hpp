#pragma once
// The level-independent part of crossing_heights(), private to imaging: the
// automatic level choice tries 60 candidate levels and the level sensitivity
// 13, each on the same profiles, and the Gaussian smoothing of each window's
// mean profile and of its leave-one-frame-out profiles (the jackknife) does
// not depend on the level. Computed once, the candidates only search and fit
// crossings (the same numbers as crossing_heights(), which calls these).
#include <cstddef>
#include <vector>

#include "selfcharge/imaging/imaging.hpp"

namespace selfcharge::imaging::detail {

struct SmoothedProfiles {
  double smooth_rows = 0;                   // CrossingOptions::smooth_rows used
  std::vector<std::vector<double>> mean;    // [k]: window k's profile, smoothed
  std::vector<std::size_t> start;           // [k]: bed_peak_index of window k's profile
  // [k]: frames x rows, the smoothed profile of window k without frame i in
  // row i (windows of fewer than 3 frames: empty).
  std::vector<std::vector<double>> loo;
};

SmoothedProfiles smooth_profiles(const RowProfiles& p, double smooth_rows);

// crossing_heights(p, level, o) with the smoothing precomputed by
// smooth_profiles(p, o.smooth_rows).
std::vector<CrossingHeight> crossing_heights(const RowProfiles& p, const SmoothedProfiles& sp,
                                             double level, const CrossingOptions& o);

}  // namespace selfcharge::imaging::detail
