#pragma once
// Dispersion relation of the *discretised* model. The FFT in x, y and the
// DCT in z (see model.hpp, ZBoundary) diagonalise the discrete Laplacian;
// each mode with −∇²-eigenvalue κ² evolves by the 2 × 2 system
//
//   d/dt (P̂, Ĉ) = J(κ²) (P̂, Ĉ),   J(κ²) = [[A − Dp κ², A], [−B, −B − Dc κ²]]
//
// (docs/design.md §5). det J = κ² (B Dp − A Dc + Dp Dc κ²), so det J(0) = 0: the
// k = 0 mode holds the conserved B·P + A·C (eigenvalue 0) and the
// homogeneous mode A − B. A small κ² > 0 has det J < 0, hence a positive
// real eigenvalue, exactly when A·Dc − B·Dp > 0: the Turing onset quoted in
// the paper (continuous problem; on a finite grid the smallest κ² must also
// lie inside the unstable band, see Dispersion::onset_discrete).
#include <complex>
#include <vector>

#include "selfcharge/turing/model.hpp"

namespace selfcharge::turing {

// 2 × 2 real matrix [[a, b], [c, d]] with its determinant and half the
// difference of its diagonal supplied separately, because for J(κ²) both are
// known in closed form without the cancellation a·d − b·c suffers.
struct Mat2 {
  double a = 0, b = 0, c = 0, d = 0;
  double det = 0;        // a·d − b·c
  double half_diff = 0;  // (a − d) / 2
};
Mat2 mode_matrix(const Parameters& p, double kappa2);
// A general matrix (det and half_diff computed from the entries).
Mat2 make_mat2(double a, double b, double c, double d);

struct Eigen2 {
  // Eigenvalues; lambda1 has the larger real part. Complex pair when the
  // discriminant is negative.
  std::complex<double> lambda1, lambda2;
};
// Stable formulas: the root without cancellation first, the other as det/root.
Eigen2 eigenvalues(const Mat2& m);

// e^{tM}, t ≥ 0, in the overflow-safe form of docs/design.md §5:
//   real λ1 ≥ λ2:   e^{λ1 t} [I + t φ1((λ2 − λ1) t) (M − λ1 I)],  φ1(z) = (e^z − 1)/z
//   complex μ ± iβ: e^{μ t} [cos(βt) I + (sin(βt)/β) (M − μ I)]
// (Putzer's two-term formula, Putzer 1966, Amer. Math. Monthly 73, 2). The
// exponentials only ever have the argument of the result's own growth, and
// φ1 ≤ 1 for the non-positive argument, so nothing overflows that the
// result does not.
struct Mat2Value {
  double a, b, c, d;
};
Mat2Value expm2(const Mat2& m, double t);

// κ² of the grid mode at FFT/DCT array position (mx, my, mz), the
// −∇²_h eigenvalue: 4/dx² [sin²(π mx/nx) + sin²(π my/ny) + sin²(π mz/(2nz))]
// (kCellMirror; mz/(2(nz−1)) for kNodeMirror). Position and frequency give
// the same sin², so halfcomplex positions need no unfolding.
double kappa2(const Grid& g, int mx, int my, int mz);

// Paper's onset predicate: A·Dc − B·Dp > 0 (Turing) or A > B (homogeneous
// growth at rate A − B).
bool onset_predicate(const Parameters& p);

struct Dispersion {
  // Largest real part of all eigenvalues of all grid modes (natural log, per
  // time unit), docs/contract.md "rate_dispersion". It is ≥ 0 always: the k = 0
  // mode carries the conserved eigenvalue 0.
  double rate = 0;
  // Largest real part over everything except that neutral eigenvalue (the
  // k = 0 mode then contributes A − B): negative means every disturbance
  // except the conserved mean decays.
  double rate_nontrivial = 0;
  // Array position and κ² of the mode that attains rate_nontrivial, and
  // whether its eigenvalues are a complex pair (oscillatory growth).
  int mx = 0, my = 0, mz = 0;
  double kappa2 = 0;
  bool oscillatory = false;
  bool onset_paper = false;     // onset_predicate()
  bool onset_discrete = false;  // rate_nontrivial > 0 on this grid
  // Second-largest distinct growth rate over modes with κ² different from
  // the fastest's; rate_nontrivial − rate_next tells how fast the
  // fastest mode takes over.
  double rate_next = 0;
};
Dispersion dispersion(const Parameters& p, const Grid& g);

// One distinct grid mode (m and n − m of a periodic direction share κ²):
// its κ² and the largest real part of the eigenvalues of J(κ²) (k = 0: the
// larger of 0 and A − B).
struct ModeRate {
  int mx = 0, my = 0, mz = 0;
  double kappa2 = 0;
  double rate = 0;
  bool oscillatory = false;
};
std::vector<ModeRate> dispersion_modes(const Parameters& p, const Grid& g);

// Explicit Euler u ← u + dt·M u is stable when every decaying eigenvalue λ of
// the discrete operator (Re λ < 0, reaction and diffusion together) keeps
// |1 + dt λ| ≤ 1, i.e. dt ≤ −2 Re λ / |λ|². Returns the minimum of those
// bounds over all grid modes; +infinity when no eigenvalue decays.
// Diffusion-free k = 0 mode alone: 2 / (B − A) (docs/design.md §5).
double euler_dt_limit(const Parameters& p, const Grid& g);

}  // namespace selfcharge::turing
