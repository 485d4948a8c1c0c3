// The batched field kernels (sim/dem/src/field_kernels.hpp, internal) against
// central differences of their own lower derivatives: the gradient against
// the field, the Hessian against the gradient, for charges, dipoles and
// octupole-order multipoles; the one-source-many-targets kernels against
// those and against Coulomb's law.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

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

TEST(FieldKernels, OnePointChargeOrDipoleAtManyTargetsMatchesTheBatchedKernels) {
  // add_charge_at_targets (a point charge at an offset s from the targets'
  // reference, weighted) and dipole_at_targets against the per-target
  // kernels of the same source (a monopole, a dipole), which the tests above
  // check against their own derivatives; and the charge against Coulomb's
  // field and potential directly. Targets at 1–20 source radii in all
  // directions, a zero weight leaving its slot untouched.
  const double kq = 3.7e-2, s[3] = {2.5e-4, -1.0e-4, 4.0e-4}, kp[3] = {1.3e-6, -2.2e-6, 0.7e-6};
  TargetBatch t;
  std::vector<std::array<double, 3>> rs;
  for (int k = 0; k < 40; ++k) {
    const double a = 0.7 * k, b = 1.3 * k + 0.4, len = 5e-4 * (1.0 + 0.5 * k);
    rs.push_back({len * std::cos(a) * std::sin(b), len * std::sin(a) * std::sin(b), len * std::cos(b)});
    t.push(rs.back()[0], rs.back()[1], rs.back()[2], k == 7 ? 0.0 : 1.0);
  }
  std::vector<double> acc(20 * t.cap, 0.0), dip(9 * t.cap, -1.0);
  add_charge_at_targets(kq, s, t, acc.data());
  dipole_at_targets(kp, t, dip.data());
  const double zero_d[3] = {0, 0, 0}, zero_s[6] = {0, 0, 0, 0, 0, 0}, zero_o[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  for (std::size_t k = 0; k < rs.size(); ++k) {
    const double rc[3] = {rs[k][0] - s[0], rs[k][1] - s[1], rs[k][2] - s[2]};
    const std::array<double, 20> q = multipole_at(rc, kq, zero_d, zero_s, zero_o);
    const std::array<double, 20> p = dipole_at(rs[k].data(), kp);
    const double w = k == 7 ? 0.0 : 1.0;
    // Each block (field, gradient, potential, Hessian) to 1e-12 of its own
    // size: a component that cancels to ~0 is compared at its block's scale.
    auto scale = [](const std::array<double, 20>& v, int c) {
      const int lo = c < 3 ? 0 : c < 9 ? 3 : c < 10 ? 9 : 10, hi = c < 3 ? 3 : c < 9 ? 9 : c < 10 ? 10 : 20;
      double m = 0;
      for (int i = lo; i < hi; ++i) m = std::max(m, std::abs(v[static_cast<std::size_t>(i)]));
      return m;
    };
    for (int c = 0; c < 20; ++c) {
      const double got = acc[static_cast<std::size_t>(c) * t.cap + k];
      EXPECT_NEAR(got, w * q[static_cast<std::size_t>(c)], 1e-12 * scale(q, c))
          << "charge, target " << k << ", column " << c;
    }
    for (int c = 0; c < 9; ++c) {
      const double got = dip[static_cast<std::size_t>(c) * t.cap + k];
      EXPECT_NEAR(got, p[static_cast<std::size_t>(c)], 1e-12 * scale(p, c))
          << "dipole, target " << k << ", column " << c;
    }
    // Coulomb: E = kq r / r³, φ = kq / r.
    const double r2 = rc[0] * rc[0] + rc[1] * rc[1] + rc[2] * rc[2], r = std::sqrt(r2);
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(acc[static_cast<std::size_t>(c) * t.cap + k], w * kq * rc[c] / (r2 * r), 1e-12 * kq / r2);
    EXPECT_NEAR(acc[9 * t.cap + k], w * kq / r, 1e-12 * kq / r);
  }
}
