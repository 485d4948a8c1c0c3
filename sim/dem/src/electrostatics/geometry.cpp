// The geometry of an evaluation and the grains' charge multipoles.
#include "geometry.hpp"

#include <omp.h>

#include <cmath>

#include "selfcharge/dem/charge.hpp"

namespace selfcharge::dem::es {

Geometry make_geometry(const GrainState& s, const ElectrostaticsModel& m, const std::vector<Vec3>* centres) {
  Geometry g;
  g.n = s.size();
  g.x = centres ? *centres : s.position_m;
  g.off.resize(g.n);
  g.kq.resize(g.n);
  g.ksum_dip.resize(g.n);
  g.kQ.resize(g.n);
  const long n = static_cast<long>(g.n);
#pragma omp parallel for schedule(static) if (g.n >= kParallelTargets)
  for (long li = 0; li < n; ++li) {
    const auto i = static_cast<std::size_t>(li);
    Vec3 d{};
    double q = 0;
    // Domains 2a and 2a + 1 lie on opposite body axes (+x −x +y −y +z −z):
    // rotate() is linear, so the second is the first negated, bit for bit.
    for (int a = 0; a < 3; ++a) {
      g.off[i][2 * a] = m.rd_m[i] * rotate(s.orientation[i], domain_axis_body(2 * a));
      g.off[i][2 * a + 1] = -g.off[i][2 * a];
    }
    for (int k = 0; k < 6; ++k) {
      g.kq[i][k] = kE * s.charges_C[i][k];
      d += g.kq[i][k] * g.off[i][k];
      q += g.kq[i][k];
    }
    g.ksum_dip[i] = d;
    g.kQ[i] = q;
  }
  return g;
}

bool any_charge(const GrainState& s) {
  for (const auto& q : s.charges_C)
    for (double v : q)
      if (v != 0.0) return true;
  return false;
}

double sum_abs_charge(const GrainState& s) {
  double a = 0;
  for (const auto& q : s.charges_C)
    for (double v : q) a += std::abs(v);
  return a;
}

std::vector<Multipole> charge_multipoles(const Geometry& g) {
  std::vector<Multipole> mp(g.n);
  for (std::size_t i = 0; i < g.n; ++i) {
    mp[i] = multipole_of(g.kq[i], g.off[i]);
    // Net charge and dipole as the geometry sums them (same order, same bits).
    mp[i].q = g.kQ[i];
    mp[i].d = g.ksum_dip[i];
  }
  return mp;
}

}  // namespace selfcharge::dem::es
