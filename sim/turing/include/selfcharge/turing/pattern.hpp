#pragma once
// What the dispersion relation says about a run before it is run: the
// fastest-growing wavelength of the continuum model (and so the grid spacing
// that resolves it), when the non-normal transient of the 2 × 2 modes is
// over, and the wavelength a computed pattern actually has.
//
// Continuum: J(κ²) = [[A − Dp κ², A], [−B, −B − Dc κ²]] for κ² ≥ 0 (no grid);
// its largest real eigenvalue λ1(κ²) is positive on the Turing band
// 0 < κ² < κc² = (A Dc − B Dp)/(Dp Dc) and peaks at κ*², the fastest
// wavelength 2π/κ*. Nothing here fits or writes.
#include <vector>

#include "selfcharge/turing/model.hpp"

namespace selfcharge::turing {

struct ContinuumFastest {
  // True when A·Dc − B·Dp > 0 and Dp, Dc > 0: a finite band of growing
  // wavelengths with an interior maximum. Otherwise the fastest mode is
  // κ = 0 (or there is none) and the wavelength is infinite.
  bool finite = false;
  double kappa2 = 0;      // κ*², 1/length²
  double wavelength = 0;  // 2π/κ*, length (+inf when !finite)
  double rate_ln = 0;     // λ1(κ*²), 1/model time unit
  double band_kappa2 = 0; // κc², the upper edge of the growing band
};
// Golden-section search of λ1(κ²) on [0, κc²] (λ1 is unimodal there: it is
// the larger root of a quadratic whose coefficients are polynomials of
// degree ≤ 2 in κ²; checked against a dense scan in the tests).
ContinuumFastest continuum_fastest(const Parameters& p);

// Grid spacing putting `cells_per_wavelength` cells across the continuum
// fastest wavelength; `fallback` when there is no finite one.
double resolved_dx(const Parameters& p, double cells_per_wavelength, double fallback = 1.0);

// When the non-normal transient is over, for the paper's random initial
// condition (P, C independent, the same variance in every cell). Each grid
// mode is c1 e^{λ1 t} v1 + c2 e^{λ2 t} v2; for independent P̂, Ĉ of equal
// variance the expected |c_i|² is ‖w_i‖² (w_i the left eigenvector, the row
// of V⁻¹, V = [v1 v2] with unit columns). The C-part of the decaying
// components, summed over all modes,
//   E2(t) = Σ_k |v2,C|² ‖w2‖² e^{2 λ2 t},
// against that of the growing ones, E1(t) = Σ_k |v1,C|² ‖w1‖² e^{2 λ1 t},
// is the transient's share of mean|C|²; the transient is over at the first
// output-independent time with E2/E1 ≤ energy_ratio (and stays below it).
// Complex pairs have no decaying partner and count in E1. Returns 0 when
// the ratio starts below the bound.
struct TransientEnd {
  double t = 0;              // model time units
  double energy_ratio = 0;   // the bound used
  double ratio_at_zero = 0;  // E2/E1 at t = 0
};
TransientEnd transient_end(const Parameters& p, const Grid& g, double energy_ratio);

// E2(t)/E1(t) of transient_end() at one time (exposed for tests).
double transient_energy_ratio(const Parameters& p, const Grid& g, double t);

// Power-weighted mean κ² of a field (its mean removed): the Rayleigh quotient
// (u, −∇²_h u)_W / (u, u)_W of the discrete 7-point Laplacian with the grid's
// z rule, W the layer weights. Equal to Σ κ_k² |û_k|² / Σ |û_k|² over the
// grid's eigenmodes, without a transform. 0 for a constant field.
double pattern_kappa2(const Grid& g, const std::vector<double>& u);
// 2π / sqrt(pattern_kappa2), +inf for a constant field.
double pattern_wavelength(const Grid& g, const std::vector<double>& u);

}  // namespace selfcharge::turing
