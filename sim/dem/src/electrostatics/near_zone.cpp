// The near zone: the near list (grain images within the cutoff) and the
// inner zone of close pairs whose forces are followed between evaluations.
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "selfcharge/core/error.hpp"
#include "selfcharge/dem/charge.hpp"
#include "direct_sum.hpp"
#include "far_tree.hpp"
#include "geometry.hpp"
#include "multipole.hpp"
#include "term_impl.hpp"

namespace selfcharge::dem {

using namespace es;

// Near list: (j, image) with centre distance below the cutoff, in the order
// of the direct sum, images stored as total lattice shifts so that the list
// stays valid while grains cross cell faces; the far zone is its complement.
void ElectrostaticsTerm::Impl::build_near_list(const Geometry& g) {
  const std::size_t n = g.n;
  const double lx = model.lx_m, ly = model.ly_m, cut2 = st.near_cutoff_m * st.near_cutoff_m;
  st.near_offset.assign(n + 1, 0);
  st.near_source.clear();
  // With the cutoff below half a box length only the nearest image itself can
  // be near (every other copy is at least L/2 away in x or y): one test per
  // pair, the same expression and order as the general loop below.
  const bool nearest_only = st.near_cutoff_m < 0.5 * std::min(lx, ly);
  // The pair test and code of the nearest image (the same expression on
  // every path).
  auto near_code = [&](std::size_t i, std::size_t j, std::int64_t& code) {
    const Vec3 raw = g.x[j] - g.x[i];
    const Vec3 d = min_image(raw, lx, ly);
    const Vec3 r = d + Vec3{0 * lx, 0 * ly, 0.0};
    if (!(dot(r, r) < cut2)) return false;
    const int wx = static_cast<int>(std::lround((d.x - raw.x) / lx)),
              wy = static_cast<int>(std::lround((d.y - raw.y) / ly));
    code = static_cast<std::int64_t>(j) * 25 + (wx + 2) * 5 + (wy + 2);
    return true;
  };
  const double cut = st.near_cutoff_m;
  const int ncx = cut > 0 ? static_cast<int>(std::floor(lx / cut)) : 0,
            ncy = cut > 0 ? static_cast<int>(std::floor(ly / cut)) : 0;
  if (nearest_only && ncx >= 3 && ncy >= 3 && n > 0) {
    // The far zone's cell grid (far_tree.hpp) with cells at least the cutoff
    // wide: a target's candidates are the grains of its 3 × 3 × 3 cells (x, y
    // periodic), tested as in the loop below and taken in ascending j, so the
    // list is the same.
    double zlo = g.x[0].z, zhi = zlo;
    for (const Vec3& v : g.x) { zlo = std::min(zlo, v.z); zhi = std::max(zhi, v.z); }
    const int ncz = std::max(1, static_cast<int>(std::floor((zhi - zlo) / cut)));
    const double hz = std::max((zhi - zlo) * (1.0 + 1e-12) / ncz, 1e-300);
    const CellGrid cg = make_cell_grid(g.x, lx, ly, ncx, ncy, ncz, zlo, hz, 1);
    std::vector<std::vector<std::int64_t>> lists(n);
    const long ncell = static_cast<long>(cg.centre.size());
#pragma omp parallel if (n >= kParallelTargets)
    {
      std::vector<std::uint32_t> cand;
#pragma omp for schedule(static)
      for (long lc = 0; lc < ncell; ++lc) {
        const int cx = static_cast<int>(lc % ncx), cy = static_cast<int>((lc / ncx) % ncy),
                  cz = static_cast<int>(lc / (static_cast<long>(ncx) * ncy));
        cand.clear();
        for (int dz = -1; dz <= 1; ++dz) {
          const int z = cz + dz;
          if (z < 0 || z >= ncz) continue;
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const std::size_t c =
                  (static_cast<std::size_t>(z) * ncy + (cy + dy + ncy) % ncy) * ncx + (cx + dx + ncx) % ncx;
              cand.insert(cand.end(), cg.by_x.begin() + cg.start[c], cg.by_x.begin() + cg.start[c + 1]);
            }
        }
        std::sort(cand.begin(), cand.end());
        for (std::uint32_t k = cg.start[static_cast<std::size_t>(lc)]; k < cg.start[static_cast<std::size_t>(lc) + 1]; ++k) {
          const std::size_t i = cg.by_x[k];
          auto& out = lists[i];
          for (const std::uint32_t j : cand) {
            std::int64_t code;
            if (j != i && near_code(i, j, code)) out.push_back(code);
          }
        }
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      st.near_source.insert(st.near_source.end(), lists[i].begin(), lists[i].end());
      st.near_offset[i + 1] = static_cast<std::int64_t>(st.near_source.size());
    }
    return;
  }
  if (nearest_only) {
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) {
        std::int64_t code;
        if (j != i && near_code(i, j, code)) st.near_source.push_back(code);
      }
      st.near_offset[i + 1] = static_cast<std::int64_t>(st.near_source.size());
    }
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const Vec3 raw = g.x[j] - g.x[i];
      const Vec3 d = min_image(raw, lx, ly);
      const int wx = static_cast<int>(std::lround((d.x - raw.x) / lx)),
                wy = static_cast<int>(std::lround((d.y - raw.y) / ly));
      for (int sx = -1; sx <= 1; ++sx)
        for (int sy = -1; sy <= 1; ++sy) {
          if (j == i && sx == 0 && sy == 0) continue;
          const Vec3 r = d + Vec3{sx * lx, sy * ly, 0.0};
          if (dot(r, r) < cut2)
            st.near_source.push_back(static_cast<std::int64_t>(j) * 25 + (wx + sx + 2) * 5 + (wy + sy + 2));
        }
    }
    st.near_offset[i + 1] = static_cast<std::int64_t>(st.near_source.size());
  }
}

void ElectrostaticsTerm::Impl::hold_inner(const GrainState& s) {
  inner_cache = InnerCache{};
  st.inner_offset.clear();
  st.inner_source.clear();
  st.inner_geometry.clear();
  if (!(opt.near_inner_rel > 0)) return;
  const std::size_t n = s.size();
  const double lx = model.lx_m, ly = model.ly_m;
  const double r2 = std::pow(opt.near_inner_rel * 2.0 * radius_mean, 2);
  const std::vector<Vec3> u = unwrapped(s);
  const Geometry g = make_geometry(s, model, &u);
  st.inner_offset.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    for (auto e = st.near_offset[i]; e < st.near_offset[i + 1]; ++e) {
      const std::int64_t code = st.near_source[static_cast<std::size_t>(e)];
      const Vec3 d = near_entry(code, g, lx, ly).c - g.x[i];
      if (dot(d, d) < r2) st.inner_source.push_back(code);
    }
    st.inner_offset[i + 1] = static_cast<std::int64_t>(st.inner_source.size());
  }
  st.inner_geometry.resize(21 * n);
  for (std::size_t i = 0; i < n; ++i) {
    double* r = &st.inner_geometry[21 * i];
    r[0] = g.x[i].x; r[1] = g.x[i].y; r[2] = g.x[i].z;
    for (int k = 0; k < 6; ++k) {
      r[3 + 3 * k] = g.off[i][k].x; r[4 + 3 * k] = g.off[i][k].y; r[5 + 3 * k] = g.off[i][k].z;
    }
  }
}

// One target's inner forces in geometry g with dipoles p: on its charges
// from the inner sources' charges and dipoles (force, torque, ½ Σ q φ), and
// on its dipole from their charges ((p·∇)E⁰ and E⁰ at the centre).
ElectrostaticsTerm::Impl::InnerForces ElectrostaticsTerm::Impl::inner_target(
    const Geometry& g, std::size_t i, const std::vector<Vec3>& p, kernels::ChargeBatch& cb,
    kernels::DipoleBatch& db) const {
  const double lx = model.lx_m, ly = model.ly_m, eps2 = model.softening_m * model.softening_m;
  InnerForces o;
  cb.clear();
  db.clear();
  for (auto e = st.inner_offset[i]; e < st.inner_offset[i + 1]; ++e) {
    const Source src = near_entry(st.inner_source[static_cast<std::size_t>(e)], g, lx, ly);
    push_charges(cb, g.kq[src.j], g.off[src.j], src.c);
    const Vec3 kp = kE * p[src.j];
    if (kp.x != 0.0 || kp.y != 0.0 || kp.z != 0.0) db.push(src.c.x, src.c.y, src.c.z, kp.x, kp.y, kp.z);
  }
  if (cb.size() == 0 && db.size() == 0) return o;
  for (int k = 0; k < 6; ++k)
    if (g.kq[i][k] != 0.0) add_domain_force(g, i, k, cb, db, eps2, o.f, o.t, o.u);
  const Vec3 pi = p[i];
  if (cb.size() > 0 && (pi.x != 0.0 || pi.y != 0.0 || pi.z != 0.0)) {
    double fg[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    const double at[3] = {g.x[i].x, g.x[i].y, g.x[i].z};
    kernels::add_charge_field_grad(at, cb, fg);
    o.f += mul(Sym3{fg[3], fg[4], fg[5], fg[6], fg[7], fg[8]}, pi);
    o.u -= 0.5 * dot(pi, Vec3{fg[0], fg[1], fg[2]});
  }
  return o;
}

// F_inner(now) − F_inner(at the near evaluation), both with the present
// charges and dipoles: what the grains' motion since then changed in the
// inner pairs' forces (the held forces and their charge corrections already
// carry the present charges at the evaluation's positions, to first order
// in Δq's position). The evaluation's side is kept per target and redone
// only for targets whose own or inner sources' charges or dipoles changed.
// Returns the energy change of the same pairs.
double ElectrostaticsTerm::Impl::add_inner_change(const GrainState& s, std::span<Vec3> f,
                                                  std::span<Vec3> t) const {
  if (!inner_on()) return 0.0;
  const std::size_t n = s.size();
  const std::vector<Vec3> u = unwrapped(s);
  const Geometry now = make_geometry(s, model, &u);
  // The evaluation's side: redo the targets touched by a change since it was
  // last made (all of them after a new near evaluation).
  InnerCache& c = inner_cache;
  std::vector<std::uint32_t> redo;
  if (c.then.size() != n) {
    c.then.assign(n, InnerForces{});
    c.q.assign(n, {});
    c.p.assign(n, Vec3{});
    for (std::size_t i = 0; i < n; ++i) redo.push_back(static_cast<std::uint32_t>(i));
  } else {
    std::vector<char> mark(n, 0);
    for (std::size_t j = 0; j < n; ++j) {
      const Vec3& pj = dipoles[j];
      if (s.charges_C[j] == c.q[j] && pj.x == c.p[j].x && pj.y == c.p[j].y && pj.z == c.p[j].z) continue;
      mark[j] = 1;
      for (auto e = st.inner_offset[j]; e < st.inner_offset[j + 1]; ++e)
        mark[static_cast<std::size_t>(st.inner_source[static_cast<std::size_t>(e)] / 25)] = 1;
    }
    for (std::size_t i = 0; i < n; ++i)
      if (mark[i]) redo.push_back(static_cast<std::uint32_t>(i));
  }
  if (!redo.empty()) {
    Geometry then = now;
    for (std::size_t i = 0; i < n; ++i) {
      const double* r = &st.inner_geometry[21 * i];
      then.x[i] = {r[0], r[1], r[2]};
      for (int k = 0; k < 6; ++k) then.off[i][k] = {r[3 + 3 * k], r[4 + 3 * k], r[5 + 3 * k]};
    }
    const long lr = static_cast<long>(redo.size());
#pragma omp parallel if (redo.size() >= kParallelTargets)
    {
      kernels::ChargeBatch cb;
      kernels::DipoleBatch db;
#pragma omp for schedule(static)
      for (long li = 0; li < lr; ++li) {
        const std::size_t i = redo[static_cast<std::size_t>(li)];
        c.then[i] = inner_target(then, i, dipoles, cb, db);
      }
    }
    for (const std::uint32_t i : redo) {
      c.q[i] = s.charges_C[i];
      c.p[i] = dipoles[i];
    }
  }
  std::vector<double> du(n, 0.0);
  const long ln = static_cast<long>(n);
#pragma omp parallel if (n >= kParallelTargets)
  {
    kernels::ChargeBatch cb;
    kernels::DipoleBatch db;
#pragma omp for schedule(static)
    for (long li = 0; li < ln; ++li) {
      const auto i = static_cast<std::size_t>(li);
      if (st.inner_offset[i] == st.inner_offset[i + 1]) continue;
      const InnerForces a = inner_target(now, i, dipoles, cb, db), &b = c.then[i];
      f[i] += a.f - b.f;
      t[i] += a.t - b.t;
      du[i] = a.u - b.u;
    }
  }
  double sum = 0;
  for (double v : du) sum += v;
  return sum;
}

}  // namespace selfcharge::dem
