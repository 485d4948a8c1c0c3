#pragma once
// The far zone: a two-level cell grid over the grain centres with prefix sums
// of their multipoles, the far pass that takes every target's far zone
// through cell multipoles (exact grain by grain where a cell is too close),
// and the cached far field acting on a target's charges.
#include <cstdint>
#include <vector>

#include "geometry.hpp"
#include "multipole.hpp"

namespace selfcharge::dem::es {

// A cell grid over the (wrapped) grain centres at a refresh. Each cell keeps
// its grains sorted by x and, separately, by y, with prefix sums of their
// multipoles about the cell centre, so that the part of a cell on either
// side of the seam of a target's 3×3 window (x_i ± L/2 in the wrapped frame)
// is one multipole too.
struct CellGrid {
  int nx = 1, ny = 1, nz = 1;
  double hx = 0, hy = 0, hz = 0, z0 = 0;
  std::vector<Vec3> centre;            // per cell
  std::vector<double> radius;          // largest |δ| of its grains
  std::vector<double> dmin_x, dmax_x, dmin_y, dmax_y;
  std::vector<std::uint32_t> start;    // per cell, into the orders (n_cells + 1)
  std::vector<std::uint32_t> by_x, by_y;  // grain indices
  std::vector<double> dx_sorted, dy_sorted;  // δ.x along by_x, δ.y along by_y
};

// Grid of (nfx/div) × (nfy/div) × (nfz/div) cells over the box (x, y) and
// the centres' z range [z0, z0 + nfz·hzf); the index is computed on the fine
// grid (div = 1) and divided, so that coarse cells are exact unions of fine
// ones.
CellGrid make_cell_grid(const std::vector<Vec3>& x, double lx, double ly, int nfx, int nfy, int nfz,
                        double z0, double hzf, int div);

// Multipoles of a grid's cells: prefix sums along both orders about the
// cell centres, and each cell's total.
struct CellMoments {
  std::vector<Multipole> px, py, total;
};
CellMoments cell_moments(const CellGrid& cg, const std::vector<Vec3>& w, const std::vector<Multipole>& mp);

// The far zone of every target on a two-level grid (`coarse` cells are unions
// of 2×2×2 `fine` ones). A cell is cut, if needed, into its parts on either
// side of the target's 3×3 window seam (x_i ± L/2 in the wrapped frame), each
// with one wrap of its grains' nearest images; a part's copy acts through its
// multipole (to octupole) when it is at least max(radius/θ, cutoff + radius)
// away. A coarse copy that fails for any part is taken fine cell by fine
// cell; a fine copy that fails, grain by grain with each grain's own nearest
// image exactly as in the direct sum, keeping the copies at least the cutoff
// away (the complement of the near list). Cells cut along both axes go grain
// by grain.
void far_pass_cells(const std::vector<CellGrid>& levels, const std::vector<Vec3>& x,
                    const std::vector<Multipole>& mp, bool dipoles_only, double lx, double ly, double cut,
                    double theta, std::vector<Vec3>& e, std::vector<Sym3>& gr, std::vector<double>* phi,
                    std::vector<Hess>& hess);

// The cached far field (one grain's row of the far cache from the totals on:
// E, ∇E, φ⁰, H) acting on charges q_k (C) at offsets s_k from a centre that
// moved by dx since the refresh: Taylor about the cached centre, to the
// target's dipole (first order) or quadrupole (second order).
struct FarOnCharges {
  Vec3 f, t, e_at;  // force, torque, field at the centre
  double q = 0;     // net charge
  Vec3 d;           // dipole Σ q s
};
inline FarOnCharges far_on_charges(const double* row, const std::array<double, 6>& q,
                                   const std::array<Vec3, 6>& off, const Vec3& dx, bool quadrupole) {
  const Vec3 e{row[0], row[1], row[2]};
  const Sym3 gr{row[3], row[4], row[5], row[6], row[7], row[8]};
  FarOnCharges r;
  for (int k = 0; k < 6; ++k) {
    r.q += q[k];
    r.d += q[k] * off[k];
  }
  if (!quadrupole) {
    r.e_at = e + mul(gr, dx);
    r.f = r.q * r.e_at + mul(gr, r.d);
    r.t = cross(r.d, r.e_at);
    for (int k = 0; k < 6; ++k)
      if (q[k] != 0.0) r.t += q[k] * cross(off[k], mul(gr, off[k]));
    return r;
  }
  Hess h;
  for (int c = 0; c < 10; ++c) h.c[c] = row[10 + c];
  r.e_at = e + mul(gr, dx) + 0.5 * hss(h, dx);
  Sym3 g_at = gr;
  g_at += hdot(h, dx);
  r.f = r.q * r.e_at + mul(g_at, r.d);
  r.t = cross(r.d, r.e_at);
  for (int k = 0; k < 6; ++k)
    if (q[k] != 0.0) {
      const Vec3 hk = hss(h, off[k]);
      r.f += (0.5 * q[k]) * hk;
      r.t += q[k] * cross(off[k], mul(g_at, off[k]) + 0.5 * hk);
    }
  return r;
}

// −½ Σ_k q_k s_k·∇E⁰ s_k: the target quadrupole's share of ½ Σ_k q_k φ⁰(r_k)
// (g0: the cached ∇E⁰, xx yy zz xy xz yz).
inline double far_quadrupole_energy(const double* g0, const std::array<double, 6>& q,
                                    const std::array<Vec3, 6>& off) {
  const Sym3 gr{g0[0], g0[1], g0[2], g0[3], g0[4], g0[5]};
  double u = 0;
  for (int k = 0; k < 6; ++k)
    if (q[k] != 0.0) u -= 0.5 * q[k] * dot(off[k], mul(gr, off[k]));
  return u;
}

}  // namespace selfcharge::dem::es
