#pragma once
// The direct sum over all grains and their 3 × 3 periodic images: centre
// fields, the induction chain, forces and torques on the domain charges and
// on the induced dipoles. It is the reference every faster method is measured
// against (evaluate_direct), and near_far runs the same templates over its
// near list.
#include <vector>

#include "geometry.hpp"
#include "multipole.hpp"

namespace selfcharge::dem::es {

// Field and gradient at every target's centre: fill(i, batch) gathers the
// target's sources, sum(i, batch, out) runs the kernel (E, then ∇E).
template <class Batch, class Fill, class Sum>
void centre_fields(const Geometry& g, std::vector<Vec3>& e, std::vector<Sym3>& gr, Fill&& fill, Sum&& sum) {
  e.assign(g.n, Vec3{});
  gr.assign(g.n, Sym3{});
  const long ln = static_cast<long>(g.n);
#pragma omp parallel if (g.n >= kParallelTargets)
  {
    Batch b;
#pragma omp for schedule(static)
    for (long li = 0; li < ln; ++li) {
      const auto i = static_cast<std::size_t>(li);
      b.clear();
      fill(i, b);
      double o[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
      sum(i, b, o);
      e[i] = Vec3{o[0], o[1], o[2]};
      gr[i] = Sym3{o[3], o[4], o[5], o[6], o[7], o[8]};
    }
  }
}

// The chain of induction (centre fields) for one set of sources per target,
// given the dipole increments; `sources(i, emit)` enumerates them.
template <class Sources>
void centre_field_from_charges(const Geometry& g, Sources&& sources, std::vector<Vec3>& e,
                               std::vector<Sym3>& gr) {
  centre_fields<kernels::ChargeBatch>(
      g, e, gr,
      [&](std::size_t i, kernels::ChargeBatch& cb) {
        sources(i, [&](const Source& src) { push_charges(cb, g.kq[src.j], g.off[src.j], src.c); });
      },
      [&](std::size_t i, const kernels::ChargeBatch& cb, double* o) {
        const double at[3] = {g.x[i].x, g.x[i].y, g.x[i].z};
        kernels::add_charge_field_grad(at, cb, o);
      });
}

template <class Sources>
void centre_field_from_dipoles(const Geometry& g, const std::vector<Vec3>& p, Sources&& sources,
                               std::vector<Vec3>& e, std::vector<Sym3>& gr) {
  centre_fields<kernels::DipoleBatch>(
      g, e, gr,
      [&](std::size_t i, kernels::DipoleBatch& db) {
        sources(i, [&](const Source& src) {
          const Vec3 kp = kE * p[src.j], r = g.x[i] - src.c;
          db.push(r.x, r.y, r.z, kp.x, kp.y, kp.z);
        });
      },
      [&](std::size_t, const kernels::DipoleBatch& db, double* o) { kernels::add_dipole_field_grad(db, o); });
}

// The force and torque on domain k of target i from a batch of charges (cb)
// and dipoles (db), and its half of the pair energy ½ q φ, added to f, t, u.
inline void add_domain_force(const Geometry& g, std::size_t i, int k, const kernels::ChargeBatch& cb,
                             const kernels::DipoleBatch& db, double eps2, Vec3& f, Vec3& t, double& u) {
  const Vec3 atv = g.x[i] + g.off[i][k];
  const double at[3] = {atv.x, atv.y, atv.z};
  double o[4] = {0, 0, 0, 0};
  kernels::add_soft_charge_and_dipole_field(at, cb, eps2, db, o);
  const double q = g.kq[i][k] / kE;
  const Vec3 fk = q * Vec3{o[0], o[1], o[2]};
  f += fk;
  t += cross(g.off[i][k], fk);
  u += 0.5 * q * o[3];
}

// Pass C: forces and torques on the permanent charges, and ½ Σ q φ_qq. The
// sources of a target are gathered into flat arrays first and the kernels are
// SIMD reductions (field_kernels.hpp).
template <class Sources>
void charge_forces(const Geometry& g, const std::vector<Vec3>& p, double eps2, Sources&& sources,
                   std::vector<Vec3>& f, std::vector<Vec3>& t, std::vector<double>& u) {
  f.assign(g.n, Vec3{});
  t.assign(g.n, Vec3{});
  u.assign(g.n, 0.0);
  const long ln = static_cast<long>(g.n);
#pragma omp parallel if (g.n >= kParallelTargets)
  {
    kernels::ChargeBatch cb;
    kernels::DipoleBatch db;
#pragma omp for schedule(static)
    for (long li = 0; li < ln; ++li) {
      const auto i = static_cast<std::size_t>(li);
      int active[6], na = 0;
      for (int k = 0; k < 6; ++k)
        if (g.kq[i][k] != 0.0) active[na++] = k;
      if (na == 0) continue;
      cb.clear();
      db.clear();
      sources(i, [&](const Source& src) {
        push_charges(cb, g.kq[src.j], g.off[src.j], src.c);
        const Vec3 kp = kE * p[src.j];
        if (kp.x != 0.0 || kp.y != 0.0 || kp.z != 0.0) db.push(src.c.x, src.c.y, src.c.z, kp.x, kp.y, kp.z);
      });
      Vec3 fi{}, ti{};
      double ui = 0;
      for (int a = 0; a < na; ++a) add_domain_force(g, i, active[a], cb, db, eps2, fi, ti, ui);
      f[i] = fi;
      t[i] = ti;
      u[i] = ui;
    }
  }
}

// p'_0 = α E⁰, p'_{m+1} = α E_dip[p'_m]; returns the increments.
struct Induction {
  std::vector<std::vector<Vec3>> inc;  // p'_0 .. p'_n
  std::vector<Vec3> total;             // p = Σ p'_m
};

// Dipole forces: G⁰ p + Σ_b G_b (Σ_{a ≤ n−1−b} p'_a), added to f.
void add_dipole_forces(const std::vector<Sym3>& g0, const std::vector<std::vector<Sym3>>& gm,
                       const Induction& ind, std::vector<Vec3>& f);

bool polarisable(const ElectrostaticsModel& m);
// The induction chain over one source set: E⁰, G⁰ then n sweeps.
template <class Sources, class AddFarE0, class AddFarEm>
Induction induce(const Geometry& g, const ElectrostaticsModel& m, Sources&& sources,
                 std::vector<Vec3>& e0, std::vector<Sym3>& g0, std::vector<std::vector<Sym3>>& gm,
                 AddFarE0&& add_far_e0, AddFarEm&& add_far_em) {
  const std::size_t n = g.n;
  const int nit = m.dipole_iterations;
  centre_field_from_charges(g, sources, e0, g0);
  add_far_e0(e0, g0);
  Induction ind;
  ind.inc.assign(static_cast<std::size_t>(nit) + 1, std::vector<Vec3>(n));
  for (std::size_t i = 0; i < n; ++i) ind.inc[0][i] = m.alpha[i] * e0[i];
  gm.assign(static_cast<std::size_t>(nit), {});
  for (int b = 0; b < nit; ++b) {
    std::vector<Vec3> eb;
    centre_field_from_dipoles(g, ind.inc[static_cast<std::size_t>(b)], sources, eb,
                              gm[static_cast<std::size_t>(b)]);
    add_far_em(b, eb, gm[static_cast<std::size_t>(b)]);
    for (std::size_t i = 0; i < n; ++i) ind.inc[static_cast<std::size_t>(b) + 1][i] = m.alpha[i] * eb[i];
  }
  ind.total.assign(n, Vec3{});
  for (const auto& v : ind.inc)
    for (std::size_t i = 0; i < n; ++i) ind.total[i] += v[i];
  return ind;
}

}  // namespace selfcharge::dem::es
