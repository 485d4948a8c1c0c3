#include "selfcharge/turing/transient.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <sstream>

#include "selfcharge/turing/dispersion.hpp"

namespace selfcharge::turing {

namespace {
bool fail(std::string* error, const std::string& msg) {
  if (error) *error = msg;
  return false;
}
}  // namespace

bool TransientOptions::IsValid(std::string* error) const {
  for (double v : {A, B})
    if (!std::isfinite(v) || v < 0) return fail(error, "{transient.A} and {transient.B} must be finite and >= 0");
  if (points_per_axis < 2) return fail(error, "transient needs >= 2 points per axis");
  if (!std::isfinite(half_width) || !(half_width > 0))
    return fail(error, "transient half-width must be > 0");
  if (!std::isfinite(t_end) || !(t_end > 0)) return fail(error, "{transient.t_end} must be > 0");
  if (n_out < 2) return fail(error, "transient needs n_out >= 2");
  return true;
}

double numerical_abscissa(double a, double b, double c, double d) {
  // λ_max of the symmetric part [[a, (b+c)/2], [(b+c)/2, d]].
  return 0.5 * (a + d) + std::hypot(0.5 * (a - d), 0.5 * (b + c));
}

double norm2(double a, double b, double c, double d) {
  // Singular values of a real 2 × 2: (√((a+d)² + (c−b)²) ± √((a−d)² + (b+c)²)) / 2.
  return 0.5 * (std::hypot(a + d, c - b) + std::hypot(a - d, b + c));
}

namespace {
// ‖(z − J)⁻¹‖₂ = 1 / σ_min(z − J); for a complex 2 × 2 M,
// σ_min² = 2|det M|² / (F + sqrt(F² − 4|det M|²)), F = ‖M‖_F² (no cancellation).
double resolvent_norm(double a, double b, double c, double d, std::complex<double> z) {
  const std::complex<double> m11 = z - a, m12 = -b, m21 = -c, m22 = z - d;
  const double F = std::norm(m11) + std::norm(m12) + std::norm(m21) + std::norm(m22);
  const double det2 = std::norm(m11 * m22 - m12 * m21);
  const double disc = std::max(0.0, F * F - 4.0 * det2);
  const double smin2 = 2.0 * det2 / (F + std::sqrt(disc));
  return smin2 > 0 ? 1.0 / std::sqrt(smin2) : std::numeric_limits<double>::infinity();
}
}  // namespace

double kreiss_constant(double a, double b, double c, double d, double* re, double* im) {
  // Real J: the resolvent norm is symmetric in Im z, search Im z ≥ 0.
  const double scale = std::max({norm2(a, b, c, d), 1e-300});
  auto f = [&](double lx, double y) {
    const double x = std::exp(lx);
    return x * resolvent_norm(a, b, c, d, {x, y});
  };
  const double lx_lo = std::log(scale * 1e-9), lx_hi = std::log(scale * 1e9);
  double best = -1, blx = lx_lo, by = 0;
  const int nx = 240, ny = 200;
  for (int i = 0; i <= nx; ++i) {
    const double lx = lx_lo + (lx_hi - lx_lo) * i / nx;
    for (int j = 0; j <= ny; ++j) {
      const double y = j == 0 ? 0.0 : scale * std::exp(std::log(1e-9) + std::log(1e18) * (j - 1) / (ny - 1));
      const double v = f(lx, y);
      if (v > best) best = v, blx = lx, by = y;
    }
  }
  // Compass search in (log x, y) from the best grid point.
  double hx = (lx_hi - lx_lo) / nx, hy = std::max(by, scale) * 0.1;
  for (int it = 0; it < 400 && (hx > 1e-13 || hy > 1e-13 * scale); ++it) {
    bool moved = false;
    const double cand[4][2] = {{blx + hx, by}, {blx - hx, by}, {blx, by + hy}, {blx, std::max(0.0, by - hy)}};
    for (const auto& cd : cand) {
      if (cd[0] < lx_lo || cd[0] > lx_hi) continue;
      const double v = f(cd[0], cd[1]);
      if (v > best) best = v, blx = cd[0], by = cd[1], moved = true;
    }
    if (!moved) hx *= 0.5, hy *= 0.5;
  }
  if (re) *re = std::exp(blx);
  if (im) *im = by;
  return best;
}

TransientResult nonnormal_transient(const TransientOptions& o) {
  TransientResult r;
  const double A = o.A, B = o.B;
  // The diffusion-free k = 0 matrix of Eq. (4): J = [[A, A], [−B, −B]].
  const Mat2 J = make_mat2(A, A, -B, -B);
  const Eigen2 ev = eigenvalues(J);
  r.lambda1 = ev.lambda1.real();
  r.lambda2 = ev.lambda2.real();
  const int n = o.points_per_axis;
  std::vector<double> P0, C0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      P0.push_back(-o.half_width + 2.0 * o.half_width * i / (n - 1));
      C0.push_back(-o.half_width + 2.0 * o.half_width * j / (n - 1));
    }
  r.max_norm_expm = 0;
  for (int k = 0; k <= o.n_out; ++k) {
    const double t = o.t_end * k / o.n_out;
    const Mat2Value E = expm2(J, t);
    double sn = 0, sp = 0, sc = 0;
    for (std::size_t i = 0; i < P0.size(); ++i) {
      const double p = E.a * P0[i] + E.b * C0[i], c = E.c * P0[i] + E.d * C0[i];
      sn += std::hypot(p, c);
      sp += std::fabs(p);
      sc += std::fabs(c);
    }
    r.t.push_back(t);
    r.sum_norm.push_back(sn);
    r.sum_abs_P.push_back(sp);
    r.sum_abs_C.push_back(sc);
    r.max_norm_expm = std::max(r.max_norm_expm, norm2(E.a, E.b, E.c, E.d));
  }
  const auto it = std::min_element(r.sum_norm.begin(), r.sum_norm.end());
  r.t_min = r.t[static_cast<std::size_t>(it - r.sum_norm.begin())];
  r.min_ratio = *it / r.sum_norm.front();
  if (B > A) {
    // Null vector (1, −1), left null vector (B, A): u(∞) = (B P + A C)/(B − A) · (1, −1).
    double s = 0;
    for (std::size_t i = 0; i < P0.size(); ++i) s += std::fabs(B * P0[i] + A * C0[i]);
    r.plateau_predicted = std::sqrt(2.0) * s / (B - A);
  } else {
    r.plateau_predicted = std::numeric_limits<double>::quiet_NaN();
  }
  r.numerical_abscissa = numerical_abscissa(J.a, J.b, J.c, J.d);
  r.kreiss_constant = kreiss_constant(J.a, J.b, J.c, J.d, &r.kreiss_re, &r.kreiss_im);
  return r;
}

}  // namespace selfcharge::turing
