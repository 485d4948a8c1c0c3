// Batched field kernels (field_kernels.hpp): the electrostatics' hot loops as
// SIMD reductions over structure-of-arrays sources. Measured on the
// 1000-grain bed: bench/dem/electrostatics_benchmark.cpp, docs/charging.md.
#include "field_kernels.hpp"

#include <cmath>

namespace selfcharge::dem::kernels {

// The baseline x86-64 build has SSE2 only (two doubles per vector); the
// machine this project runs on has AVX-512 (eight). GCC's target_clones
// compiles each kernel three times and an ifunc picks one at load time.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SELFCHARGE_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define SELFCHARGE_SIMD_CLONES
#endif

SELFCHARGE_SIMD_CLONES void add_multipole_field_grad(const MultipoleBatch& b, double out[10]) {
  const std::size_t n = b.size();
  const double *RX = b.col(0), *RY = b.col(1), *RZ = b.col(2), *Q = b.col(3);
  const double *DX = b.col(4), *DY = b.col(5), *DZ = b.col(6);
  const double *SXX = b.col(7), *SYY = b.col(8), *SZZ = b.col(9), *SXY = b.col(10),
               *SXZ = b.col(11), *SYZ = b.col(12);
  const double *O0 = b.col(13), *O1 = b.col(14), *O2 = b.col(15), *O3 = b.col(16),
               *O4 = b.col(17), *O5 = b.col(18), *O6 = b.col(19), *O7 = b.col(20),
               *O8 = b.col(21), *O9 = b.col(22);
  double ex = 0, ey = 0, ez = 0, gxx = 0, gyy = 0, gzz = 0, gxy = 0, gxz = 0, gyz = 0, ph = 0;
  double h0 = 0, h1 = 0, h2 = 0, h3 = 0, h4 = 0, h5 = 0, h6 = 0, h7 = 0, h8 = 0, h9 = 0;
#pragma omp simd reduction(+ : ex, ey, ez, gxx, gyy, gzz, gxy, gxz, gyz, ph, h0, h1, h2, h3, h4, h5, h6, h7, h8, h9)
  for (std::size_t m = 0; m < n; ++m) {
    const double rx = RX[m], ry = RY[m], rz = RZ[m];
    const double r2 = rx * rx + ry * ry + rz * rz, inv_r = 1.0 / std::sqrt(r2), u = inv_r * inv_r;
    const double i3 = inv_r * u, i5 = i3 * u, i7 = i5 * u, i9 = i7 * u, i11 = i9 * u;
    const double srx = SXX[m] * rx + SXY[m] * ry + SXZ[m] * rz, sry = SXY[m] * rx + SYY[m] * ry + SYZ[m] * rz,
                 srz = SXZ[m] * rx + SYZ[m] * ry + SZZ[m] * rz;
    const double oxx = O0[m] * rx + O3[m] * ry + O4[m] * rz, oyy = O5[m] * rx + O1[m] * ry + O6[m] * rz,
                 ozz = O7[m] * rx + O8[m] * ry + O2[m] * rz, oxy = O3[m] * rx + O5[m] * ry + O9[m] * rz,
                 oxz = O4[m] * rx + O9[m] * ry + O7[m] * rz, oyz = O9[m] * rx + O6[m] * ry + O8[m] * rz;
    const double vx = oxx * rx + oxy * ry + oxz * rz, vy = oxy * rx + oyy * ry + oyz * rz,
                 vz = oxz * rx + oyz * ry + ozz * rz;
    const double pr = DX[m] * rx + DY[m] * ry + DZ[m] * rz, srr = srx * rx + sry * ry + srz * rz,
                 orrr = vx * rx + vy * ry + vz * rz, q = Q[m];
    const double A = q * i3 + 3.0 * pr * i5 + 7.5 * srr * i7 + 17.5 * orrr * i9;
    const double B = 3.0 * q * i5 + 15.0 * pr * i7 + 52.5 * srr * i9 + 157.5 * orrr * i11;
    const double c5 = 3.0 * i5, c7 = 15.0 * i7, c9 = 52.5 * i9, e7 = 7.5 * i7;
    const double wx = c5 * DX[m] + c7 * srx + c9 * vx, wy = c5 * DY[m] + c7 * sry + c9 * vy,
                 wz = c5 * DZ[m] + c7 * srz + c9 * vz;
    ex += A * rx - i3 * DX[m] - c5 * srx - e7 * vx;
    ey += A * ry - i3 * DY[m] - c5 * sry - e7 * vy;
    ez += A * rz - i3 * DZ[m] - c5 * srz - e7 * vz;
    gxx += A - B * rx * rx + 2.0 * wx * rx - c5 * SXX[m] - c7 * oxx;
    gyy += A - B * ry * ry + 2.0 * wy * ry - c5 * SYY[m] - c7 * oyy;
    gzz += A - B * rz * rz + 2.0 * wz * rz - c5 * SZZ[m] - c7 * ozz;
    gxy += -B * rx * ry + wx * ry + wy * rx - c5 * SXY[m] - c7 * oxy;
    gxz += -B * rx * rz + wx * rz + wz * rx - c5 * SXZ[m] - c7 * oxz;
    gyz += -B * ry * rz + wy * rz + wz * ry - c5 * SYZ[m] - c7 * oyz;
    ph += q * inv_r + pr * i3 + 1.5 * srr * i5 + 2.5 * orrr * i7;
    // Field Hessian from the monopole and dipole (hessian_terms).
    const double C1 = 15.0 * q * i7 + 105.0 * pr * i9, C2 = -3.0 * q * i5 - 15.0 * pr * i7, C3 = 3.0 * i5,
                 C4 = -15.0 * i7;
    const double px = DX[m], py = DY[m], pz = DZ[m];
    h0 += C1 * rx * rx * rx + 3.0 * (C2 * rx + C3 * px + C4 * px * rx * rx);
    h1 += C1 * ry * ry * ry + 3.0 * (C2 * ry + C3 * py + C4 * py * ry * ry);
    h2 += C1 * rz * rz * rz + 3.0 * (C2 * rz + C3 * pz + C4 * pz * rz * rz);
    h3 += C1 * rx * rx * ry + C2 * ry + C3 * py + C4 * (2.0 * px * rx * ry + py * rx * rx);
    h4 += C1 * rx * rx * rz + C2 * rz + C3 * pz + C4 * (2.0 * px * rx * rz + pz * rx * rx);
    h5 += C1 * rx * ry * ry + C2 * rx + C3 * px + C4 * (px * ry * ry + 2.0 * py * rx * ry);
    h6 += C1 * ry * ry * rz + C2 * rz + C3 * pz + C4 * (2.0 * py * ry * rz + pz * ry * ry);
    h7 += C1 * rx * rz * rz + C2 * rx + C3 * px + C4 * (px * rz * rz + 2.0 * pz * rx * rz);
    h8 += C1 * ry * rz * rz + C2 * ry + C3 * py + C4 * (py * rz * rz + 2.0 * pz * ry * rz);
    h9 += C1 * rx * ry * rz + C4 * (px * ry * rz + py * rx * rz + pz * rx * ry);
  }
  out[0] += ex; out[1] += ey; out[2] += ez;
  out[3] += gxx; out[4] += gyy; out[5] += gzz; out[6] += gxy; out[7] += gxz; out[8] += gyz;
  out[9] += ph;
  out[10] += h0; out[11] += h1; out[12] += h2; out[13] += h3; out[14] += h4;
  out[15] += h5; out[16] += h6; out[17] += h7; out[18] += h8; out[19] += h9;
}

// E = 3 (p·r) r / r⁵ − p / r³, ∂_a E_b = 3 (p_a r_b + p_b r_a + (p·r) δ_ab) / r⁵ − 15 (p·r) r_a r_b / r⁷,
// and with kHess the Hessian (hessian_terms with q = 0) into out[10..19].
template <bool kHess>
inline __attribute__((always_inline)) void dipole_batch(const DipoleBatch& b, double* out) {
  const std::size_t n = b.size();
  const double *RX = b.col(0), *RY = b.col(1), *RZ = b.col(2);
  const double *PX = b.col(3), *PY = b.col(4), *PZ = b.col(5);
  double ex = 0, ey = 0, ez = 0, gxx = 0, gyy = 0, gzz = 0, gxy = 0, gxz = 0, gyz = 0;
  double h0 = 0, h1 = 0, h2 = 0, h3 = 0, h4 = 0, h5 = 0, h6 = 0, h7 = 0, h8 = 0, h9 = 0;
#pragma omp simd reduction(+ : ex, ey, ez, gxx, gyy, gzz, gxy, gxz, gyz, h0, h1, h2, h3, h4, h5, h6, h7, h8, h9)
  for (std::size_t m = 0; m < n; ++m) {
    const double rx = RX[m], ry = RY[m], rz = RZ[m], px = PX[m], py = PY[m], pz = PZ[m];
    const double r2 = rx * rx + ry * ry + rz * rz, inv_r = 1.0 / std::sqrt(r2), i3 = inv_r / r2,
                 i5 = i3 / r2, i7 = i5 / r2;
    const double pr = px * rx + py * ry + pz * rz, c = 3.0 * pr * i5;
    ex += c * rx - i3 * px; ey += c * ry - i3 * py; ez += c * rz - i3 * pz;
    const double a = 3.0 * i5, d = 15.0 * pr * i7;
    gxx += a * (2 * px * rx + pr) - d * rx * rx;
    gyy += a * (2 * py * ry + pr) - d * ry * ry;
    gzz += a * (2 * pz * rz + pr) - d * rz * rz;
    gxy += a * (px * ry + py * rx) - d * rx * ry;
    gxz += a * (px * rz + pz * rx) - d * rx * rz;
    gyz += a * (py * rz + pz * ry) - d * ry * rz;
    if constexpr (kHess) {
      const double C1 = 105.0 * pr * i7 / r2, C2 = -d, C3 = a, C4 = -15.0 * i7;
      h0 += C1 * rx * rx * rx + 3.0 * (C2 * rx + C3 * px + C4 * px * rx * rx);
      h1 += C1 * ry * ry * ry + 3.0 * (C2 * ry + C3 * py + C4 * py * ry * ry);
      h2 += C1 * rz * rz * rz + 3.0 * (C2 * rz + C3 * pz + C4 * pz * rz * rz);
      h3 += C1 * rx * rx * ry + C2 * ry + C3 * py + C4 * (2.0 * px * rx * ry + py * rx * rx);
      h4 += C1 * rx * rx * rz + C2 * rz + C3 * pz + C4 * (2.0 * px * rx * rz + pz * rx * rx);
      h5 += C1 * rx * ry * ry + C2 * rx + C3 * px + C4 * (px * ry * ry + 2.0 * py * rx * ry);
      h6 += C1 * ry * ry * rz + C2 * rz + C3 * pz + C4 * (2.0 * py * ry * rz + pz * ry * ry);
      h7 += C1 * rx * rz * rz + C2 * rx + C3 * px + C4 * (px * rz * rz + 2.0 * pz * rx * rz);
      h8 += C1 * ry * rz * rz + C2 * ry + C3 * py + C4 * (py * rz * rz + 2.0 * pz * ry * rz);
      h9 += C1 * rx * ry * rz + C4 * (px * ry * rz + py * rx * rz + pz * rx * ry);
    }
  }
  out[0] += ex; out[1] += ey; out[2] += ez;
  out[3] += gxx; out[4] += gyy; out[5] += gzz; out[6] += gxy; out[7] += gxz; out[8] += gyz;
  if constexpr (kHess) {
    out[10] += h0; out[11] += h1; out[12] += h2; out[13] += h3; out[14] += h4;
    out[15] += h5; out[16] += h6; out[17] += h7; out[18] += h8; out[19] += h9;
  }
}
SELFCHARGE_SIMD_CLONES void add_dipole_field_grad(const DipoleBatch& b, double out[9]) {
  dipole_batch<false>(b, out);
}
SELFCHARGE_SIMD_CLONES void add_dipole_field_grad_hess(const DipoleBatch& b, double out[20]) {
  dipole_batch<true>(b, out);
}

SELFCHARGE_SIMD_CLONES void add_charge_field_grad(const double at[3], const ChargeBatch& b, double out[9]) {
  const std::size_t n = b.size();
  const double *x = b.col(0), *y = b.col(1), *z = b.col(2), *kq = b.col(3);
  const double ax = at[0], ay = at[1], az = at[2];
  double ex = 0, ey = 0, ez = 0, gxx = 0, gyy = 0, gzz = 0, gxy = 0, gxz = 0, gyz = 0;
#pragma omp simd reduction(+ : ex, ey, ez, gxx, gyy, gzz, gxy, gxz, gyz)
  for (std::size_t m = 0; m < n; ++m) {
    const double rx = ax - x[m], ry = ay - y[m], rz = az - z[m];
    const double r2 = rx * rx + ry * ry + rz * rz, inv_r = 1.0 / std::sqrt(r2), inv_r3 = inv_r / r2;
    const double a = kq[m] * inv_r3, c3 = 3.0 * a / r2;
    ex += a * rx; ey += a * ry; ez += a * rz;
    gxx += a - c3 * rx * rx; gyy += a - c3 * ry * ry; gzz += a - c3 * rz * rz;
    gxy -= c3 * rx * ry; gxz -= c3 * rx * rz; gyz -= c3 * ry * rz;
  }
  out[0] += ex; out[1] += ey; out[2] += ez;
  out[3] += gxx; out[4] += gyy; out[5] += gzz; out[6] += gxy; out[7] += gxz; out[8] += gyz;
}

SELFCHARGE_SIMD_CLONES void add_soft_charge_and_dipole_field(const double at[3], const ChargeBatch& q,
                                                             double eps2, const DipoleBatch& d,
                                                             double out[4]) {
  const std::size_t nq = q.size(), nd = d.size();
  const double *qx = q.col(0), *qy = q.col(1), *qz = q.col(2), *qk = q.col(3);
  const double *dx = d.col(0), *dy = d.col(1), *dz = d.col(2), *px = d.col(3), *py = d.col(4),
               *pz = d.col(5);
  const double ax = at[0], ay = at[1], az = at[2];
  double ex = 0, ey = 0, ez = 0, ph = 0;
#pragma omp simd reduction(+ : ex, ey, ez, ph)
  for (std::size_t m = 0; m < nq; ++m) {
    const double rx = ax - qx[m], ry = ay - qy[m], rz = az - qz[m];
    const double s2 = rx * rx + ry * ry + rz * rz + eps2, inv = 1.0 / std::sqrt(s2);
    ph += qk[m] * inv;
    const double c = qk[m] * inv / s2;
    ex += c * rx; ey += c * ry; ez += c * rz;
  }
  double fx = 0, fy = 0, fz = 0;
#pragma omp simd reduction(+ : fx, fy, fz)
  for (std::size_t m = 0; m < nd; ++m) {
    const double rx = ax - dx[m], ry = ay - dy[m], rz = az - dz[m];
    const double r2 = rx * rx + ry * ry + rz * rz, inv_r = 1.0 / std::sqrt(r2), inv_r3 = inv_r / r2,
                 inv_r5 = inv_r3 / r2;
    const double pr = px[m] * rx + py[m] * ry + pz[m] * rz, c = 3.0 * pr * inv_r5;
    fx += c * rx - inv_r3 * px[m]; fy += c * ry - inv_r3 * py[m]; fz += c * rz - inv_r3 * pz[m];
  }
  out[0] += ex + fx; out[1] += ey + fy; out[2] += ez + fz;
  out[3] += ph;
}

}  // namespace selfcharge::dem::kernels
