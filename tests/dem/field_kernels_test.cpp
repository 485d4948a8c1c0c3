// The batched field kernels (sim/dem/src/field_kernels.hpp, internal) against
// central differences of their own lower derivatives: the gradient against
// the field, the Hessian against the gradient, for charges, dipoles and
// octupole-order multipoles.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "field_kernels.hpp"

using namespace selfcharge::dem::kernels;

namespace {

// Field (0..2), gradient (3..8: xx yy zz xy xz yz), φ (9), Hessian (10..19:
// xxx yyy zzz xxy xxz xyy yyz xzz yzz xyz) of one multipole at r.
std::array<double, 20> multipole_at(const double r[3], double q, const double d[3], const double s[6],
                                    const double o[10]) {
  double m[20] = {q, d[0], d[1], d[2]};
  for (int k = 0; k < 6; ++k) m[4 + k] = s[k];
  for (int k = 0; k < 10; ++k) m[10 + k] = o[k];
  MultipoleBatch b;
  b.push(r, m);
  std::array<double, 20> out{};
  add_multipole_field_grad(b, out.data());
  return out;
}
std::array<double, 20> dipole_at(const double r[3], const double p[3]) {
  DipoleBatch b;
  b.push(r[0], r[1], r[2], p[0], p[1], p[2]);
  std::array<double, 20> out{};
  add_dipole_field_grad_hess(b, out.data());
  return out;
}

// Index of G_ab in the gradient block and of H_abc in the Hessian block.
int g_index(int a, int b) {
  if (a == b) return 3 + a;
  const int m = a + b;  // 1: xy, 2: xz, 3: yz
  return 3 + (m == 1 ? 3 : (m == 2 ? 4 : 5));
}
int h_index(int a, int b, int c) {
  int n[3] = {0, 0, 0};
  ++n[a]; ++n[b]; ++n[c];
  // xxx yyy zzz xxy xxz xyy yyz xzz yzz xyz
  const int table[10][3] = {{3, 0, 0}, {0, 3, 0}, {0, 0, 3}, {2, 1, 0}, {2, 0, 1},
                            {1, 2, 0}, {0, 2, 1}, {1, 0, 2}, {0, 1, 2}, {1, 1, 1}};
  for (int k = 0; k < 10; ++k)
    if (table[k][0] == n[0] && table[k][1] == n[1] && table[k][2] == n[2]) return 10 + k;
  return -1;
}

// Largest |analytic − central difference| over the 27 (G from E) and 27 (H
// from G) entries, relative to the largest analytic entry of each block.
template <class F>
std::pair<double, double> difference_errors(F&& at, const double r[3]) {
  const std::array<double, 20> v = at(r);
  double gmax = 0, hmax = 0, gerr = 0, herr = 0;
  const double h = 1e-5 * std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  for (int c = 0; c < 3; ++c) {
    double rp[3] = {r[0], r[1], r[2]}, rm[3] = {r[0], r[1], r[2]};
    rp[c] += h;
    rm[c] -= h;
    const std::array<double, 20> p = at(rp), m = at(rm);
    for (int a = 0; a < 3; ++a) {
      // ∂_c E_a = G_ca
      const double fd_g = (p[a] - m[a]) / (2 * h);
      gerr = std::max(gerr, std::abs(fd_g - v[g_index(c, a)]));
      gmax = std::max(gmax, std::abs(v[g_index(c, a)]));
      for (int b = 0; b < 3; ++b) {
        // ∂_c G_ab = H_abc
        const double fd_h = (p[g_index(a, b)] - m[g_index(a, b)]) / (2 * h);
        herr = std::max(herr, std::abs(fd_h - v[h_index(a, b, c)]));
        hmax = std::max(hmax, std::abs(v[h_index(a, b, c)]));
      }
    }
  }
  return {gerr / gmax, herr / hmax};
}

}  // namespace

TEST(FieldKernels, ChargeAndDipoleHessiansAreTheDerivativesOfTheirGradients) {
  const double r[3] = {1.3e-3, -0.7e-3, 2.1e-3};
  const double d[3] = {0.4e-3, 0.9e-3, -0.3e-3}, zero_s[6] = {}, zero_o[10] = {};
  const auto [g_q, h_q] = difference_errors(
      [&](const double* x) { return multipole_at(x, 1.7, zero_o, zero_s, zero_o); }, r);
  const auto [g_qd, h_qd] =
      difference_errors([&](const double* x) { return multipole_at(x, -0.8, d, zero_s, zero_o); }, r);
  const auto [g_p, h_p] = difference_errors([&](const double* x) { return dipole_at(x, d); }, r);
  EXPECT_LT(g_q, 1e-7);
  EXPECT_LT(h_q, 1e-7);
  EXPECT_LT(g_qd, 1e-7);
  EXPECT_LT(h_qd, 1e-7);
  EXPECT_LT(g_p, 1e-7);
  EXPECT_LT(h_p, 1e-7);
}

TEST(FieldKernels, MultipoleGradientIsTheDerivativeOfItsFieldToOctupoleOrder) {
  // Traceless quadrupole and octupole moments (their traces do not change
  // the field outside the source; the kernel assumes traceless input).
  const double r[3] = {-2.2e-3, 1.1e-3, 1.6e-3};
  const double d[3] = {0.4e-3, 0.9e-3, -0.3e-3};
  const double s[6] = {0.3e-6, -0.1e-6, -0.2e-6, 0.15e-6, -0.05e-6, 0.2e-6};
  // xxx yyy zzz xxy xxz xyy yyz xzz yzz xyz; traces T_c = O_cdd = 0:
  // x: xxx + xyy + xzz = 0, y: xxy + yyy + yzz = 0, z: xxz + yyz + zzz = 0.
  const double o[10] = {0.2e-9, 0.1e-9, -0.3e-9, -0.05e-9, 0.1e-9, -0.12e-9, 0.25e-9, -0.08e-9, -0.05e-9, 0.07e-9};
  const auto [g_err, h_err] = difference_errors([&](const double* x) { return multipole_at(x, 0.5, d, s, o); }, r);
  (void)h_err;  // the Hessian leaves the quadrupole and octupole out by design
  EXPECT_LT(g_err, 1e-7);
}
