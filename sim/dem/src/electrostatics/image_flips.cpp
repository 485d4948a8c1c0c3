// Nearest-image flips between far refreshes (far_image_flips).
//
// The 3×3 sum takes grain j, seen from i, at the nearest image of their
// separation plus the nine lattice shifts. When the separation crosses ±L/2
// in x or y the nearest image jumps by one box length, and with it the whole
// window: the copies at one end of it leave and copies at the other end
// enter. The reference (the direct sum) jumps with it; a far cache made at the
// last refresh does not, and the flips since the refresh were the largest
// part of its error just before the next one (docs/charging.md). Every pair
// that can flip before the next refresh is listed at the refresh: a grain
// moves at most far_max_displacement_rel · R̄ (beyond, a refresh is forced),
// so only pairs whose separation lies within twice that (and a margin) of
// ±L/2 can. Each step the listed pairs' present nearest images are compared
// with the ones their far fields carry; for a flipped pair, the copies that
// left are subtracted and the copies that entered added, as multipoles
// (charges to octupole, the last induced dipole) at both grains' cached
// centres: into their far rows (the permanent charges' part into E⁰, the
// dipole's into the first induction stage, both into the totals) and, through
// the row, into their held forces and the held energy.
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "../field_kernels.hpp"
#include "far_tree.hpp"
#include "geometry.hpp"
#include "multipole.hpp"
#include "term_impl.hpp"

namespace selfcharge::dem {

using namespace es;

namespace {

constexpr std::uint64_t kFlipCheckSteps = 4;

// The nearest image's lattice offset from separation d, coded (kx + 2) · 5 + (ky + 2).
std::int64_t image_code(const Vec3& d, double lx, double ly) {
  const long kx = -std::lround(std::nearbyint(d.x / lx)), ky = -std::lround(std::nearbyint(d.y / ly));
  return (kx + 2) * 5 + (ky + 2);
}

}  // namespace

void ElectrostaticsTerm::Impl::list_flip_pairs(const Geometry& g) {
  st.flip_pair.clear();
  st.flip_shift.clear();
  st.flip_margin_m.clear();
  st.flip_reach_m = 0;
  if (!opt.far_image_flips) return;
  const std::size_t n = g.n;
  const double lx = model.lx_m, ly = model.ly_m;
  // Relative motion before a forced refresh, with room for the step that
  // crosses the limit.
  const double m = 2.5 * max_disp;
  // With a near zone reaching within m of L/2 a flipping copy could be near:
  // not followed (the cutoff is far below L/2 in every bed measured).
  if (st.near_cutoff_m + m >= 0.5 * std::min(lx, ly)) return;
  struct Entry {
    double margin;
    std::int64_t pair, code;
  };
  std::vector<Entry> band;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const Vec3 d = g.x[j] - g.x[i];
      const Vec3 w = min_image(d, lx, ly);
      const double mu = std::min(std::abs(std::abs(w.x) - 0.5 * lx), std::abs(std::abs(w.y) - 0.5 * ly));
      if (mu < m) band.push_back({mu, static_cast<std::int64_t>(i * n + j), image_code(d, lx, ly)});
    }
  // By margin: a pair cannot flip before the grains' relative displacement
  // since the refresh reaches its margin, so each check reads a prefix.
  std::stable_sort(band.begin(), band.end(), [](const Entry& a, const Entry& b) { return a.margin < b.margin; });
  for (const Entry& e : band) {
    st.flip_margin_m.push_back(e.margin);
    st.flip_pair.push_back(e.pair);
    st.flip_shift.push_back(e.code);
  }
}

void ElectrostaticsTerm::Impl::follow_image_flips(const GrainState& s, std::uint64_t step) {
  if (!opt.far_image_flips || !st.cache_valid || st.flip_pair.empty()) return;
  const std::size_t n = s.size(), w = stride();
  const double lx = model.lx_m, ly = model.ly_m;
  // Every kFlipCheckSteps steps from the refresh: a flip reaches the far
  // cache at most that many steps late (measured: docs/charging.md).
  if (step < st.last_refresh_step || (step - st.last_refresh_step) % kFlipCheckSteps != 0) return;
  const std::vector<Vec3> u = unwrapped(s);
  // The pairs whose margin the grains' largest displacement since the
  // refresh (twice: both grains) can have used up.
  double dmax2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 d = u[i] - far_centre(i);
    dmax2 = std::max(dmax2, dot(d, d));
  }
  // The largest since the refresh: a pair that flipped and came back needs
  // its check as much as one flipping now.
  st.flip_reach_m = std::max(st.flip_reach_m, 2.0 * std::sqrt(dmax2));
  const double reach = st.flip_reach_m;
  const auto end = static_cast<std::size_t>(
      std::upper_bound(st.flip_margin_m.begin(), st.flip_margin_m.end(), reach) - st.flip_margin_m.begin());
  // Flipped pairs, in list order (the order of the sums below).
  std::vector<char> flag(end, 0);
  const long le = static_cast<long>(end);
#pragma omp parallel for schedule(static) if (end >= 4096)
  for (long lk = 0; lk < le; ++lk) {
    const auto k = static_cast<std::size_t>(lk);
    const auto p = static_cast<std::size_t>(st.flip_pair[k]);
    const std::size_t i = p / n, j = p % n;
    flag[k] = image_code(u[j] - u[i], lx, ly) != st.flip_shift[k];
  }
  std::vector<std::size_t> flipped;
  for (std::size_t k = 0; k < end; ++k)
    if (flag[k]) flipped.push_back(k);
  if (flipped.empty()) return;
  timings.image_flips += static_cast<std::int64_t>(flipped.size());
  const Geometry g = make_geometry(s, model, &u);
  const std::size_t o = FarRow::totals(model.dipole_iterations);
  auto offset = [&](std::int64_t code) { return std::array<int, 2>{static_cast<int>(code / 5) - 2, static_cast<int>(code % 5) - 2}; };
  kernels::MultipoleBatch mb;
  kernels::DipoleBatch db;
  double du = 0;
  for (const std::size_t k : flipped) {
    const auto p = static_cast<std::size_t>(st.flip_pair[k]);
    const std::size_t a = p / n, b = p % n;
    const std::int64_t now = image_code(u[b] - u[a], lx, ly);
    const auto o_old = offset(st.flip_shift[k]), o_new = offset(now);
    // Target t sees source src with the pair's offsets (negated for t = b).
    for (int side = 0; side < 2; ++side) {
      const std::size_t t = side == 0 ? a : b, src = side == 0 ? b : a;
      const int sg = side == 0 ? 1 : -1;
      const Vec3 ct = far_centre(t);
      const Multipole mq = multipole_of(g.kq[src], g.off[src]), mq_neg = minus(Multipole{}, mq);
      const Vec3 kp = kE * dipoles[src];
      mb.clear();
      db.clear();
      // The window before (sign −1) and now (+1); copies in both cancel.
      for (int which = 0; which < 2; ++which) {
        const auto& on = which == 0 ? o_old : o_new;
        const auto& other = which == 0 ? o_new : o_old;
        for (int sx = -1; sx <= 1; ++sx)
          for (int sy = -1; sy <= 1; ++sy) {
            const int cx = sg * on[0] + sx, cy = sg * on[1] + sy;
            if (std::abs(cx - sg * other[0]) <= 1 && std::abs(cy - sg * other[1]) <= 1) continue;
            const Vec3 r = ct - (u[src] + Vec3{cx * lx, cy * ly, 0.0});
            push(mb, r, which == 0 ? mq_neg : mq);
            const double sgn = which == 0 ? -1.0 : 1.0;
            if (kp.x != 0.0 || kp.y != 0.0 || kp.z != 0.0)
              db.push(r.x, r.y, r.z, sgn * kp.x, sgn * kp.y, sgn * kp.z);
          }
      }
      double oq[20] = {}, op[20] = {};
      kernels::add_multipole_field_grad(mb, oq);
      if (db.size() > 0) kernels::add_dipole_field_grad_hess(db, op);
      double* f = &st.far[w * t];
      const std::size_t st0 = FarRow::stage_e(0);
      for (std::size_t c = 0; c < 3; ++c) {
        f[FarRow::kE0 + c] += oq[c];
        if (st0 + 9 <= o) f[st0 + c] += op[c];
        f[o + c] += oq[c] + op[c];
      }
      for (std::size_t c = 0; c < 6; ++c) {
        f[FarRow::kGradE0 + c] += oq[3 + c];
        if (st0 + 9 <= o) f[st0 + 3 + c] += op[3 + c];
        f[o + 3 + c] += oq[3 + c] + op[3 + c];
      }
      f[o + FarRow::kTotalPhi] += oq[9];
      for (std::size_t c = 0; c < 10; ++c) f[o + FarRow::kTotalHess + c] += oq[10 + c] + op[10 + c];
      if (st.held.size() == 6 * n) {
        double row[20];
        for (std::size_t c = 0; c < 20; ++c) row[c] = oq[c] + op[c];
        std::array<double, 6> qi;
        for (int c = 0; c < 6; ++c) qi[c] = g.kq[t][c] / kE;
        const Vec3 dx = u[t] - ct;
        const FarOnCharges fc = far_on_charges(row, qi, g.off[t], dx, opt.far_target_quadrupole);
        const double v[6] = {fc.f.x, fc.f.y, fc.f.z, fc.t.x, fc.t.y, fc.t.z};
        for (std::size_t c = 0; c < 6; ++c) {
          st.held[6 * t + c] += v[c];
          if (st.prev_valid) st.held_prev[6 * t + c] += v[c];
        }
        // This side's half of the pair's ΔU_qq.
        const Vec3 eq{oq[0], oq[1], oq[2]};
        double ut = fc.q * (oq[9] - dot(eq, dx)) - dot(fc.d, eq);
        if (opt.far_target_quadrupole) ut += far_quadrupole_energy(oq + 3, qi, g.off[t]);
        du += 0.5 * ut;
      }
    }
    st.flip_shift[k] = now;
  }
  st.held_energy_J += du;
  if (st.prev_valid) st.held_prev_energy_J += du;
}

}  // namespace selfcharge::dem
