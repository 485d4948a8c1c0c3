#pragma once
// Multipole algebra of the charge model: the symmetric field-gradient tensor,
// the traceless quadrupole and octupole, a grain's multipole of its six domain
// charges and its rate, translations (shifted) and the kernels' moment layout.
// The field of a multipole and its derivatives are summed over batches by
// kernels::add_multipole_field_grad (field_kernels.cpp).
#include <array>

#include "../field_kernels.hpp"
#include "selfcharge/dem/vec3.hpp"

namespace selfcharge::dem::es {

// Symmetric 3×3 tensor (field gradients ∂_a E_b, symmetric as E is curl-free).
struct Sym3 {
  double xx = 0, yy = 0, zz = 0, xy = 0, xz = 0, yz = 0;
  Sym3& operator+=(const Sym3& o) {
    xx += o.xx; yy += o.yy; zz += o.zz; xy += o.xy; xz += o.xz; yz += o.yz;
    return *this;
  }
};
inline Vec3 mul(const Sym3& g, const Vec3& v) {
  return {g.xx * v.x + g.xy * v.y + g.xz * v.z, g.xy * v.x + g.yy * v.y + g.yz * v.z,
          g.xz * v.x + g.yz * v.y + g.zz * v.z};
}

// A grain's sources about its centre as a multipole: k_e Q, k_e D and the
// traceless second moment k_e S (S_ab = Σ q s_a s_b − δ_ab tr/3); the
// potential is kQ/r + kD·r/r³ + 3/2 r·S·r/r⁵ (r = target − centre).
// Traceless symmetric third moment (octupole): xxx yyy zzz xxy xxz xyy yyz xzz yzz xyz.
struct Oct {
  double c[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
};
constexpr int kOctIdx[10][3] = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {0, 0, 1}, {0, 0, 2},
                                {0, 1, 1}, {1, 1, 2}, {0, 2, 2}, {1, 2, 2}, {0, 1, 2}};
inline double comp(const Vec3& v, int k) { return k == 0 ? v.x : (k == 1 ? v.y : v.z); }
inline double comp(const Sym3& s, int a, int b) {
  if (a == b) return a == 0 ? s.xx : (a == 1 ? s.yy : s.zz);
  const int m = a + b;  // 1: xy, 2: xz, 3: yz
  return m == 1 ? s.xy : (m == 2 ? s.xz : s.yz);
}
// Traceless projection O_abc = M_abc − (δ_ab T_c + δ_ac T_b + δ_bc T_a)/5, T_c = M_cdd.
inline Oct traceless(const Oct& m) {
  const double tx = m.c[0] + m.c[5] + m.c[7], ty = m.c[3] + m.c[1] + m.c[8], tz = m.c[4] + m.c[6] + m.c[2];
  Oct o = m;
  o.c[0] -= 0.6 * tx; o.c[1] -= 0.6 * ty; o.c[2] -= 0.6 * tz;
  o.c[3] -= 0.2 * ty; o.c[4] -= 0.2 * tz; o.c[5] -= 0.2 * tx;
  o.c[6] -= 0.2 * tz; o.c[7] -= 0.2 * tx; o.c[8] -= 0.2 * ty;
  return o;
}
struct Multipole {
  double q = 0;
  Vec3 d{};
  Sym3 s{};
  Oct o{};
};
// Field Hessian H_abc = ∂_a ∂_b E_c (fully symmetric), in kOctIdx order.
using Hess = Oct;
// (H·v)_ab = Σ_c H_abc v_c.
inline Sym3 hdot(const Hess& h, const Vec3& v) {
  const double* c = h.c;
  return Sym3{c[0] * v.x + c[3] * v.y + c[4] * v.z, c[5] * v.x + c[1] * v.y + c[6] * v.z,
              c[7] * v.x + c[8] * v.y + c[2] * v.z, c[3] * v.x + c[5] * v.y + c[9] * v.z,
              c[4] * v.x + c[9] * v.y + c[7] * v.z, c[9] * v.x + c[6] * v.y + c[8] * v.z};
}
// Σ_ab H_abc s_a s_b.
inline Vec3 hss(const Hess& h, const Vec3& s) { return mul(hdot(h, s), s); }
// Field, gradient and potential of a multipole at r = target − centre:
//   E = A r − D/r³ − 3 S r/r⁵,  A = Q/r³ + 3 (D·r)/r⁵ + 15/2 (r·S·r)/r⁷,
//   ∂_d E_c = A δ − B r_c r_d + w_c r_d + w_d r_c − 3 S_cd/r⁵,
//   B = 3Q/r⁵ + 15 (D·r)/r⁷ + 105/2 (r·S·r)/r⁹,  w = 3 D/r⁵ + 15 S r/r⁷.
//   With the traceless octupole O (potential 5/2 O:rrr/r⁷), v = O:rr:
//   A += 35/2 O:rrr/r⁹, B += 315/2 O:rrr/r¹¹, w += 105/2 v/r⁹,
//   E −= 15/2 v/r⁷, ∂_d E_c −= 15 (O·r)_cd/r⁷.
// (kernels::add_multipole_field_grad, field_kernels.cpp, sums these over a batch.)

// m's quadrupole and octupole from the raw second and third moments.
inline void set_traceless(Multipole& m, Sym3 s, const Oct& o3) {
  const double tr3 = (s.xx + s.yy + s.zz) / 3.0;
  s.xx -= tr3; s.yy -= tr3; s.zz -= tr3;
  m.s = s;
  m.o = traceless(o3);
}

// Multipole (×k_e) of six domain charges kq at offsets off about the centre.
Multipole multipole_of(const std::array<double, 6>& kq, const std::array<Vec3, 6>& off);

// Time derivative of multipole_of's moments (about the grain's centre held
// fixed) when each charge moves with u_k = v + ω × s_k: ḋ = Σ q u,
// Ṡ = tl Σ q (u s + s u), Ȯ = tl Σ q (u s s + s u s + s s u) (traceless
// projections are linear, so they commute with d/dt). The centre's own
// translation is in u: a monopole moving with v is a dipole rate Q v.
Multipole multipole_rate_of(const std::array<double, 6>& kq, const std::array<Vec3, 6>& off, const Vec3& v,
                            const Vec3& omega);

// Multipole of m about a centre displaced by −δ from the grain (the source
// sits at δ from the new centre): q, d + q δ, S + traceless(d δᵀ + δ dᵀ + q δ δᵀ).
inline Multipole shifted(const Multipole& m, const Vec3& dl) {
  Multipole o;
  o.q = m.q;
  o.d = m.d + m.q * dl;
  Sym3 s{};
  s.xx = 2 * m.d.x * dl.x + m.q * dl.x * dl.x;
  s.yy = 2 * m.d.y * dl.y + m.q * dl.y * dl.y;
  s.zz = 2 * m.d.z * dl.z + m.q * dl.z * dl.z;
  s.xy = m.d.x * dl.y + m.d.y * dl.x + m.q * dl.x * dl.y;
  s.xz = m.d.x * dl.z + m.d.z * dl.x + m.q * dl.x * dl.z;
  s.yz = m.d.y * dl.z + m.d.z * dl.y + m.q * dl.y * dl.z;
  const double tr3 = (s.xx + s.yy + s.zz) / 3.0;
  s.xx -= tr3; s.yy -= tr3; s.zz -= tr3;
  s += m.s;
  o.s = s;
  // Third moment: O + tl(q δδδ + Σ₃ δδd + Σ₃ δS) (S traceless suffices: pure
  // traces project to zero).
  Oct t;
  for (int c = 0; c < 10; ++c) {
    const int a = kOctIdx[c][0], b = kOctIdx[c][1], k = kOctIdx[c][2];
    const double da = comp(dl, a), db = comp(dl, b), dk = comp(dl, k);
    t.c[c] = m.q * da * db * dk + da * db * comp(m.d, k) + da * comp(m.d, b) * dk + comp(m.d, a) * db * dk +
             da * comp(m.s, b, k) + db * comp(m.s, a, k) + dk * comp(m.s, a, b);
  }
  t = traceless(t);
  for (int c = 0; c < 10; ++c) o.o.c[c] = m.o.c[c] + t.c[c];
  return o;
}
inline void add_to(Multipole& a, const Multipole& b) {
  a.q += b.q;
  a.d += b.d;
  a.s += b.s;
  for (int c = 0; c < 10; ++c) a.o.c[c] += b.o.c[c];
}
inline Multipole minus(const Multipole& a, const Multipole& b) {
  Multipole o;
  o.q = a.q - b.q;
  o.d = a.d - b.d;
  o.s = Sym3{a.s.xx - b.s.xx, a.s.yy - b.s.yy, a.s.zz - b.s.zz,
             a.s.xy - b.s.xy, a.s.xz - b.s.xz, a.s.yz - b.s.yz};
  for (int c = 0; c < 10; ++c) o.o.c[c] = a.o.c[c] - b.o.c[c];
  return o;
}

// A multipole as the kernels take it: q, d, s (xx yy zz xy xz yz), o.
inline std::array<double, 20> moments(const Multipole& m) {
  return {m.q,      m.d.x,    m.d.y,    m.d.z,    m.s.xx,   m.s.yy,   m.s.zz,
          m.s.xy,   m.s.xz,   m.s.yz,   m.o.c[0], m.o.c[1], m.o.c[2], m.o.c[3],
          m.o.c[4], m.o.c[5], m.o.c[6], m.o.c[7], m.o.c[8], m.o.c[9]};
}
// Appends m at r (target − centre, or the centre itself for GrainSources).
inline void push(kernels::MultipoleBatch& b, const Vec3& r, const Multipole& m) {
  const double rv[3] = {r.x, r.y, r.z};
  b.push(rv, moments(m).data());
}

}  // namespace selfcharge::dem::es
