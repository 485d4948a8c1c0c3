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

// One multipole at r (target − centre): field, gradient, potential and the
// Hessian of its monopole and dipole (the formula in the header), written
// once for both loop shapes below (inlined, so each stays one SIMD loop).
struct MpOut {
  double ex, ey, ez, gxx, gyy, gzz, gxy, gxz, gyz, ph, h0, h1, h2, h3, h4, h5, h6, h7, h8, h9;
};
struct Moments {
  double q, px, py, pz, sxx, syy, szz, sxy, sxz, syz, o0, o1, o2, o3, o4, o5, o6, o7, o8, o9;
};
inline __attribute__((always_inline)) MpOut multipole_pair(double rx, double ry, double rz, const Moments& M) {
  const double q = M.q, px = M.px, py = M.py, pz = M.pz;
  const double sxx = M.sxx, syy = M.syy, szz = M.szz, sxy = M.sxy, sxz = M.sxz, syz = M.syz;
  const double r2 = rx * rx + ry * ry + rz * rz, inv_r = 1.0 / std::sqrt(r2), u = inv_r * inv_r;
  const double i3 = inv_r * u, i5 = i3 * u, i7 = i5 * u, i9 = i7 * u, i11 = i9 * u;
  const double srx = sxx * rx + sxy * ry + sxz * rz, sry = sxy * rx + syy * ry + syz * rz,
               srz = sxz * rx + syz * ry + szz * rz;
  const double oxx = M.o0 * rx + M.o3 * ry + M.o4 * rz, oyy = M.o5 * rx + M.o1 * ry + M.o6 * rz,
               ozz = M.o7 * rx + M.o8 * ry + M.o2 * rz, oxy = M.o3 * rx + M.o5 * ry + M.o9 * rz,
               oxz = M.o4 * rx + M.o9 * ry + M.o7 * rz, oyz = M.o9 * rx + M.o6 * ry + M.o8 * rz;
  const double vx = oxx * rx + oxy * ry + oxz * rz, vy = oxy * rx + oyy * ry + oyz * rz,
               vz = oxz * rx + oyz * ry + ozz * rz;
  const double pr = px * rx + py * ry + pz * rz, srr = srx * rx + sry * ry + srz * rz,
               orrr = vx * rx + vy * ry + vz * rz;
  const double A = q * i3 + 3.0 * pr * i5 + 7.5 * srr * i7 + 17.5 * orrr * i9;
  const double B = 3.0 * q * i5 + 15.0 * pr * i7 + 52.5 * srr * i9 + 157.5 * orrr * i11;
  const double c5 = 3.0 * i5, c7 = 15.0 * i7, c9 = 52.5 * i9, e7 = 7.5 * i7;
  const double wx = c5 * px + c7 * srx + c9 * vx, wy = c5 * py + c7 * sry + c9 * vy,
               wz = c5 * pz + c7 * srz + c9 * vz;
  MpOut v;
  v.ex = A * rx - i3 * px - c5 * srx - e7 * vx;
  v.ey = A * ry - i3 * py - c5 * sry - e7 * vy;
  v.ez = A * rz - i3 * pz - c5 * srz - e7 * vz;
  v.gxx = A - B * rx * rx + 2.0 * wx * rx - c5 * sxx - c7 * oxx;
  v.gyy = A - B * ry * ry + 2.0 * wy * ry - c5 * syy - c7 * oyy;
  v.gzz = A - B * rz * rz + 2.0 * wz * rz - c5 * szz - c7 * ozz;
  v.gxy = -B * rx * ry + wx * ry + wy * rx - c5 * sxy - c7 * oxy;
  v.gxz = -B * rx * rz + wx * rz + wz * rx - c5 * sxz - c7 * oxz;
  v.gyz = -B * ry * rz + wy * rz + wz * ry - c5 * syz - c7 * oyz;
  v.ph = q * inv_r + pr * i3 + 1.5 * srr * i5 + 2.5 * orrr * i7;
  const double C1 = 15.0 * q * i7 + 105.0 * pr * i9, C2 = -3.0 * q * i5 - 15.0 * pr * i7, C3 = 3.0 * i5,
               C4 = -15.0 * i7;
  v.h0 = C1 * rx * rx * rx + 3.0 * (C2 * rx + C3 * px + C4 * px * rx * rx);
  v.h1 = C1 * ry * ry * ry + 3.0 * (C2 * ry + C3 * py + C4 * py * ry * ry);
  v.h2 = C1 * rz * rz * rz + 3.0 * (C2 * rz + C3 * pz + C4 * pz * rz * rz);
  v.h3 = C1 * rx * rx * ry + C2 * ry + C3 * py + C4 * (2.0 * px * rx * ry + py * rx * rx);
  v.h4 = C1 * rx * rx * rz + C2 * rz + C3 * pz + C4 * (2.0 * px * rx * rz + pz * rx * rx);
  v.h5 = C1 * rx * ry * ry + C2 * rx + C3 * px + C4 * (px * ry * ry + 2.0 * py * rx * ry);
  v.h6 = C1 * ry * ry * rz + C2 * rz + C3 * pz + C4 * (2.0 * py * ry * rz + pz * ry * ry);
  v.h7 = C1 * rx * rz * rz + C2 * rx + C3 * px + C4 * (px * rz * rz + 2.0 * pz * rx * rz);
  v.h8 = C1 * ry * rz * rz + C2 * ry + C3 * py + C4 * (py * rz * rz + 2.0 * pz * ry * rz);
  v.h9 = C1 * rx * ry * rz + C4 * (px * ry * rz + py * rx * rz + pz * rx * ry);
  return v;
}

SELFCHARGE_SIMD_CLONES void add_multipole_field_grad(const MultipoleBatch& b, double out[20]) {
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
    const Moments M{Q[m],   DX[m],  DY[m],  DZ[m],  SXX[m], SYY[m], SZZ[m], SXY[m], SXZ[m], SYZ[m],
                    O0[m],  O1[m],  O2[m],  O3[m],  O4[m],  O5[m],  O6[m],  O7[m],  O8[m],  O9[m]};
    const MpOut v = multipole_pair(RX[m], RY[m], RZ[m], M);
    ex += v.ex; ey += v.ey; ez += v.ez;
    gxx += v.gxx; gyy += v.gyy; gzz += v.gzz; gxy += v.gxy; gxz += v.gxz; gyz += v.gyz;
    ph += v.ph;
    h0 += v.h0; h1 += v.h1; h2 += v.h2; h3 += v.h3; h4 += v.h4;
    h5 += v.h5; h6 += v.h6; h7 += v.h7; h8 += v.h8; h9 += v.h9;
  }
  out[0] += ex; out[1] += ey; out[2] += ez;
  out[3] += gxx; out[4] += gyy; out[5] += gzz; out[6] += gxy; out[7] += gxz; out[8] += gyz;
  out[9] += ph;
  out[10] += h0; out[11] += h1; out[12] += h2; out[13] += h3; out[14] += h4;
  out[15] += h5; out[16] += h6; out[17] += h7; out[18] += h8; out[19] += h9;
}

// Round to nearest, ties to even, as std::nearbyint in the default mode
// (|v| < 2^51), written so that it vectorises.
inline __attribute__((always_inline)) double round_even(double v) {
  return (v + 6755399441055744.0) - 6755399441055744.0;
}

template <bool kDipolesOnly>
inline __attribute__((always_inline)) void nearest_images(const double at[3], const GrainSources& src,
                                                          std::size_t self, double lx, double ly, double cut2,
                                                          double out[20]) {
  const std::size_t n = src.size();
  const double *X = src.col(0), *Y = src.col(1), *Z = src.col(2), *Q = src.col(3);
  const double *DX = src.col(4), *DY = src.col(5), *DZ = src.col(6);
  const double *SXX = src.col(7), *SYY = src.col(8), *SZZ = src.col(9), *SXY = src.col(10),
               *SXZ = src.col(11), *SYZ = src.col(12);
  const double *O0 = src.col(13), *O1 = src.col(14), *O2 = src.col(15), *O3 = src.col(16),
               *O4 = src.col(17), *O5 = src.col(18), *O6 = src.col(19), *O7 = src.col(20),
               *O8 = src.col(21), *O9 = src.col(22);
  const double ax = at[0], ay = at[1], az = at[2];
  double ex = 0, ey = 0, ez = 0, gxx = 0, gyy = 0, gzz = 0, gxy = 0, gxz = 0, gyz = 0, ph = 0;
  double h0 = 0, h1 = 0, h2 = 0, h3 = 0, h4 = 0, h5 = 0, h6 = 0, h7 = 0, h8 = 0, h9 = 0;
#pragma omp simd reduction(+ : ex, ey, ez, gxx, gyy, gzz, gxy, gxz, gyz, ph, h0, h1, h2, h3, h4, h5, h6, h7, h8, h9)
  for (std::size_t m = 0; m < n; ++m) {
    double dx = X[m] - ax, dy = Y[m] - ay;
    const double dz = Z[m] - az;
    dx -= lx * round_even(dx / lx);
    dy -= ly * round_even(dy / ly);
    const double d2 = dx * dx + dy * dy + dz * dz;
    const bool far = m != self && !(d2 < cut2);
    const double w = far ? 1.0 : 0.0;
    // r = target − source; a slot left out gets a harmless one box length.
    const double rx = far ? -dx : lx, ry = far ? -dy : 0.0, rz = far ? -dz : 0.0;
    const Moments M = kDipolesOnly
                          ? Moments{0, DX[m], DY[m], DZ[m], 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}
                          : Moments{Q[m],  DX[m],  DY[m],  DZ[m],  SXX[m], SYY[m], SZZ[m], SXY[m], SXZ[m], SYZ[m],
                                    O0[m], O1[m],  O2[m],  O3[m],  O4[m],  O5[m],  O6[m],  O7[m],  O8[m],  O9[m]};
    const MpOut v = multipole_pair(rx, ry, rz, M);
    ex += w * v.ex; ey += w * v.ey; ez += w * v.ez;
    gxx += w * v.gxx; gyy += w * v.gyy; gzz += w * v.gzz; gxy += w * v.gxy; gxz += w * v.gxz; gyz += w * v.gyz;
    ph += w * v.ph;
    h0 += w * v.h0; h1 += w * v.h1; h2 += w * v.h2; h3 += w * v.h3; h4 += w * v.h4;
    h5 += w * v.h5; h6 += w * v.h6; h7 += w * v.h7; h8 += w * v.h8; h9 += w * v.h9;
  }
  out[0] += ex; out[1] += ey; out[2] += ez;
  out[3] += gxx; out[4] += gyy; out[5] += gzz; out[6] += gxy; out[7] += gxz; out[8] += gyz;
  out[9] += ph;
  out[10] += h0; out[11] += h1; out[12] += h2; out[13] += h3; out[14] += h4;
  out[15] += h5; out[16] += h6; out[17] += h7; out[18] += h8; out[19] += h9;
}

SELFCHARGE_SIMD_CLONES void add_nearest_images(const double at[3], const GrainSources& src, std::size_t self,
                                               double lx, double ly, double cut2, bool dipoles_only,
                                               double out[20]) {
  if (dipoles_only) nearest_images<true>(at, src, self, lx, ly, cut2, out);
  else nearest_images<false>(at, src, self, lx, ly, cut2, out);
}

SELFCHARGE_SIMD_CLONES void add_multipole_at_targets(const double m[20], const TargetBatch& t, double* out) {
  const std::size_t n = t.size(), stride = t.cap;
  const double *RX = t.col(0), *RY = t.col(1), *RZ = t.col(2), *W = t.col(3);
  const Moments M{m[0],  m[1],  m[2],  m[3],  m[4],  m[5],  m[6],  m[7],  m[8],  m[9],
                  m[10], m[11], m[12], m[13], m[14], m[15], m[16], m[17], m[18], m[19]};
  double* o = out;
#pragma omp simd
  for (std::size_t k = 0; k < n; ++k) {
    const MpOut v = multipole_pair(RX[k], RY[k], RZ[k], M);
    const double w = W[k];
    o[k] += w * v.ex; o[stride + k] += w * v.ey; o[2 * stride + k] += w * v.ez;
    o[3 * stride + k] += w * v.gxx; o[4 * stride + k] += w * v.gyy; o[5 * stride + k] += w * v.gzz;
    o[6 * stride + k] += w * v.gxy; o[7 * stride + k] += w * v.gxz; o[8 * stride + k] += w * v.gyz;
    o[9 * stride + k] += w * v.ph;
    o[10 * stride + k] += w * v.h0; o[11 * stride + k] += w * v.h1; o[12 * stride + k] += w * v.h2;
    o[13 * stride + k] += w * v.h3; o[14 * stride + k] += w * v.h4; o[15 * stride + k] += w * v.h5;
    o[16 * stride + k] += w * v.h6; o[17 * stride + k] += w * v.h7; o[18 * stride + k] += w * v.h8;
    o[19 * stride + k] += w * v.h9;
  }
}

// E = 3 (p·r) r / r⁵ − p / r³, ∂_a E_b = 3 (p_a r_b + p_b r_a + (p·r) δ_ab) / r⁵ − 15 (p·r) r_a r_b / r⁷,
// and with kHess the Hessian (the header's formula with q = 0) into out[10..19].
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

// One point charge k_e q at offset s from the targets' reference (r − s is
// target − charge): its field, gradient, potential and Hessian (the header's
// formula with p = 0: C1 = 15 q/r⁷, C2 = −3 q/r⁵), w times, into out's 20
// columns of stride t.cap (the layout of add_multipole_at_targets).
SELFCHARGE_SIMD_CLONES void add_charge_at_targets(double kq, const double s[3], const TargetBatch& t,
                                                  double* out) {
  const std::size_t n = t.size(), c = t.cap;
  const double *RX = t.col(0), *RY = t.col(1), *RZ = t.col(2), *W = t.col(3);
  const double sx = s[0], sy = s[1], sz = s[2];
  double* o = out;
#pragma omp simd
  for (std::size_t k = 0; k < n; ++k) {
    const double rx = RX[k] - sx, ry = RY[k] - sy, rz = RZ[k] - sz;
    const double r2 = rx * rx + ry * ry + rz * rz, inv_r = 1.0 / std::sqrt(r2), u = inv_r * inv_r;
    const double wq = W[k] * kq, i3 = inv_r * u, i5 = i3 * u, i7 = i5 * u;
    const double A = wq * i3, B = 3.0 * wq * i5, C1 = 15.0 * wq * i7, C2 = -B;
    o[k] += A * rx; o[c + k] += A * ry; o[2 * c + k] += A * rz;
    o[3 * c + k] += A - B * rx * rx; o[4 * c + k] += A - B * ry * ry; o[5 * c + k] += A - B * rz * rz;
    o[6 * c + k] -= B * rx * ry; o[7 * c + k] -= B * rx * rz; o[8 * c + k] -= B * ry * rz;
    o[9 * c + k] += wq * inv_r;
    o[10 * c + k] += C1 * rx * rx * rx + 3.0 * C2 * rx;
    o[11 * c + k] += C1 * ry * ry * ry + 3.0 * C2 * ry;
    o[12 * c + k] += C1 * rz * rz * rz + 3.0 * C2 * rz;
    o[13 * c + k] += C1 * rx * rx * ry + C2 * ry;
    o[14 * c + k] += C1 * rx * rx * rz + C2 * rz;
    o[15 * c + k] += C1 * rx * ry * ry + C2 * rx;
    o[16 * c + k] += C1 * ry * ry * rz + C2 * rz;
    o[17 * c + k] += C1 * rx * rz * rz + C2 * rx;
    o[18 * c + k] += C1 * ry * rz * rz + C2 * ry;
    o[19 * c + k] += C1 * rx * ry * rz;
  }
}

// One point dipole k_e p at every target of t (r = target − dipole): its
// field E = 3 (p·r) r/r⁵ − p/r³ into out's columns 0..2 and its gradient
// ∂_a E_b = 3 (p_a r_b + p_b r_a + (p·r) δ_ab)/r⁵ − 15 (p·r) r_a r_b/r⁷ into
// 3..8 (xx yy zz xy xz yz), stride t.cap; overwritten, w ignored.
SELFCHARGE_SIMD_CLONES void dipole_at_targets(const double kp[3], const TargetBatch& t, double* out) {
  const std::size_t n = t.size(), c = t.cap;
  const double *RX = t.col(0), *RY = t.col(1), *RZ = t.col(2);
  const double px = kp[0], py = kp[1], pz = kp[2];
  double* o = out;
#pragma omp simd
  for (std::size_t k = 0; k < n; ++k) {
    const double rx = RX[k], ry = RY[k], rz = RZ[k];
    const double r2 = rx * rx + ry * ry + rz * rz, ir2 = 1.0 / r2, ir3 = ir2 / std::sqrt(r2), ir5 = ir3 * ir2;
    const double pr = px * rx + py * ry + pz * rz, e = 3.0 * pr * ir5;
    o[k] = e * rx - ir3 * px; o[c + k] = e * ry - ir3 * py; o[2 * c + k] = e * rz - ir3 * pz;
    const double a = 3.0 * ir5, b = 15.0 * pr * ir5 * ir2;
    o[3 * c + k] = a * (2.0 * px * rx + pr) - b * rx * rx;
    o[4 * c + k] = a * (2.0 * py * ry + pr) - b * ry * ry;
    o[5 * c + k] = a * (2.0 * pz * rz + pr) - b * rz * rz;
    o[6 * c + k] = a * (px * ry + py * rx) - b * rx * ry;
    o[7 * c + k] = a * (px * rz + pz * rx) - b * rx * rz;
    o[8 * c + k] = a * (py * rz + pz * ry) - b * ry * rz;
  }
}

}  // namespace selfcharge::dem::kernels
