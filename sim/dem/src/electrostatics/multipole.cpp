// A grain's multipole (×k_e) of its six domain charges and its time derivative.
#include "multipole.hpp"

namespace selfcharge::dem::es {

Multipole multipole_of(const std::array<double, 6>& kq, const std::array<Vec3, 6>& off) {
  Multipole m;
  Sym3 s{};
  Oct o3;
  for (int k = 0; k < 6; ++k) {
    const double q = kq[k];
    if (q == 0.0) continue;
    const Vec3& v = off[k];
    m.q += q;
    m.d += q * v;
    s.xx += q * v.x * v.x; s.yy += q * v.y * v.y; s.zz += q * v.z * v.z;
    s.xy += q * v.x * v.y; s.xz += q * v.x * v.z; s.yz += q * v.y * v.z;
    for (int c = 0; c < 10; ++c)
      o3.c[c] += q * comp(v, kOctIdx[c][0]) * comp(v, kOctIdx[c][1]) * comp(v, kOctIdx[c][2]);
  }
  set_traceless(m, s, o3);
  return m;
}

Multipole multipole_rate_of(const std::array<double, 6>& kq, const std::array<Vec3, 6>& off, const Vec3& v,
                            const Vec3& omega) {
  Multipole m;
  Sym3 s{};
  Oct o3;
  for (int k = 0; k < 6; ++k) {
    const double q = kq[k];
    if (q == 0.0) continue;
    const Vec3& p = off[k];
    const Vec3 u = v + cross(omega, p);
    m.d += q * u;
    s.xx += 2 * q * u.x * p.x; s.yy += 2 * q * u.y * p.y; s.zz += 2 * q * u.z * p.z;
    s.xy += q * (u.x * p.y + u.y * p.x); s.xz += q * (u.x * p.z + u.z * p.x); s.yz += q * (u.y * p.z + u.z * p.y);
    for (int c = 0; c < 10; ++c) {
      const int a = kOctIdx[c][0], b = kOctIdx[c][1], e = kOctIdx[c][2];
      o3.c[c] += q * (comp(u, a) * comp(p, b) * comp(p, e) + comp(p, a) * comp(u, b) * comp(p, e) +
                      comp(p, a) * comp(p, b) * comp(u, e));
    }
  }
  set_traceless(m, s, o3);
  return m;
}

}  // namespace selfcharge::dem::es
