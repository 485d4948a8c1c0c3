#pragma once
// The non-normal transient of the paper's Fig. 5a: Eq. (4) without the
// diffusive terms, dP/dt = A(P + C), dC/dt = −B(P + C), started from a
// 6 × 6 grid of points (P_i, C_i) in [−1e−6, 1e−6]², observed through
// S(t) = Σ_i sqrt(P_i² + C_i²). The matrix J = [[A, A], [−B, −B]] has
// eigenvalues 0 and A − B, so for B > A the exact S(t) dips (the points turn
// towards the slow eigendirection (1, −1)) and then levels off at the
// projection onto it, S(∞) = Σ_i √2 |B P_i + A C_i| / (B − A); it does not
// grow exponentially (docs/design.md §5: report what the mathematics gives).
//
// Non-normality measures of J (Trefethen & Embree, "Spectra and
// Pseudospectra", 2005, ch. 14–15):
//   numerical abscissa ω(J) = λ_max((J + Jᵀ)/2) = d/dt ‖e^{tJ}‖ at t = 0+,
//   Kreiss constant K(J) = sup_{Re z > 0} Re z ‖(z − J)⁻¹‖, with the Kreiss
//   matrix theorem K ≤ sup_t ‖e^{tJ}‖ ≤ e·N·K (N = 2).
#include <string>
#include <vector>

namespace selfcharge::turing {

struct TransientOptions {
  double A = 2.25;  // paper: "A = 2.25, B = 6.25 for convenience"
  double B = 6.25;
  int points_per_axis = 6;  // 6 × 6 = the paper's 36 points
  double half_width = 1e-6;  // points on [−w, w]² including the corners
  double t_end = 3.0;        // model time units (the dip is at t ≈ 0.06)
  int n_out = 600;
  bool IsValid(std::string* error) const;
};

struct TransientResult {
  std::vector<double> t;
  std::vector<double> sum_norm;   // Σ sqrt(P² + C²)
  std::vector<double> sum_abs_P;  // Σ |P|
  std::vector<double> sum_abs_C;  // Σ |C|
  double t_min = 0;               // time of the smallest sum_norm on the grid of t
  double min_ratio = 1;           // min sum_norm / sum_norm(0)
  double plateau_predicted = 0;   // S(∞) from the projection (B > A only, else NaN)
  double numerical_abscissa = 0;  // ω(J)
  double kreiss_constant = 0;     // K(J)
  double kreiss_re = 0, kreiss_im = 0;  // where the sup was attained (z)
  double max_norm_expm = 0;       // sup over the output times of ‖e^{tJ}‖₂
  double lambda1 = 0, lambda2 = 0;  // eigenvalues of J (real for this J)
};

TransientResult nonnormal_transient(const TransientOptions& o);

// Building blocks, exposed for tests.
double numerical_abscissa(double a, double b, double c, double d);
double norm2(double a, double b, double c, double d);  // spectral norm of a 2 × 2
// Kreiss constant by a log-spaced search over the right half-plane followed
// by a local refinement; `re`, `im` receive the maximiser.
double kreiss_constant(double a, double b, double c, double d, double* re = nullptr,
                       double* im = nullptr);

}  // namespace selfcharge::turing
