// The far refresh (far cache and its rate from the far pass) and the near_far
// evaluation (near zone now + far cache), and the held forces applied between.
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

void ElectrostaticsTerm::Impl::refresh(const GrainState& s, std::uint64_t step) {
  const std::size_t n = s.size(), w = stride();
  const double lx = model.lx_m, ly = model.ly_m;
  const int nit = model.dipole_iterations;
  const Geometry g = make_geometry(s, model);
  build_near_list(g);
  list_flip_pairs(g);
  auto near = [&](std::size_t i, auto&& emit) {
    for (auto e = st.near_offset[i]; e < st.near_offset[i + 1]; ++e) {
      emit(near_entry(st.near_source[static_cast<std::size_t>(e)], g, lx, ly));
    }
  };
  // The full chain at the refresh, split into near (exact sources) and far
  // (per-grain multipoles: charges to quadrupole, induced dipoles exact)
  // parts; the far parts are cached.
  st.far.assign(w * n, 0.0);
  auto put3 = [&](std::size_t i, std::size_t o, const Vec3& v) {
    st.far[w * i + o] = v.x; st.far[w * i + o + 1] = v.y; st.far[w * i + o + 2] = v.z;
  };
  auto put6 = [&](std::size_t i, std::size_t o, const Sym3& v) {
    double* p = &st.far[w * i + o];
    p[0] = v.xx; p[1] = v.yy; p[2] = v.zz; p[3] = v.xy; p[4] = v.xz; p[5] = v.yz;
  };
  for (std::size_t i = 0; i < n; ++i) put3(i, FarRow::kCentre, g.x[i]);
  const std::vector<Multipole> mp = charge_multipoles(g);
  std::vector<Vec3> e0_far, etot_far;
  std::vector<Sym3> g0_far, gtot_far;
  std::vector<double> phi_far;
  // Cell hierarchy: kLevels levels, each cell 2×2×2 of the next; the finest
  // cells about far_cell_rel · D̄ (or larger, to fit the box).
  constexpr int kLevels = 3;
  const double h = opt.far_cell_rel * 2.0 * radius_mean;
  double zlo = g.x.empty() ? 0.0 : g.x[0].z, zhi = zlo;
  for (const Vec3& v : g.x) { zlo = std::min(zlo, v.z); zhi = std::max(zhi, v.z); }
  const int span = 1 << (kLevels - 1);
  const int ncx = std::max(1, static_cast<int>(std::floor(lx / (span * h)))),
            ncy = std::max(1, static_cast<int>(std::floor(ly / (span * h)))),
            ncz = std::max(1, static_cast<int>(std::ceil((zhi - zlo) / (span * h))));
  const double hzf = std::max((zhi - zlo) * (1.0 + 1e-12) / (span * ncz), 1e-300);
  std::vector<CellGrid> levels;
  for (int l = 0; l < kLevels; ++l)
    levels.push_back(make_cell_grid(g.x, lx, ly, span * ncx, span * ncy, span * ncz, zlo, hzf, span >> l));
  const double cut = st.near_cutoff_m, theta = opt.far_theta;
  std::vector<Hess> htot_far, hf;
  far_pass_cells(levels, g.x, mp, false, lx, ly, cut, theta, e0_far, g0_far, &phi_far, htot_far);
  etot_far = e0_far;
  gtot_far = g0_far;
  for (std::size_t i = 0; i < n; ++i) {
    put3(i, 3, e0_far[i]);
    put6(i, 6, g0_far[i]);
  }
  if (polarisable(model)) {
    std::vector<Vec3> e0n;
    std::vector<Sym3> g0n;
    centre_field_from_charges(g, near, e0n, g0n);
    std::vector<Vec3> inc(n), ef;
    std::vector<Sym3> gf;
    for (std::size_t i = 0; i < n; ++i) inc[i] = model.alpha[i] * (e0n[i] + e0_far[i]);
    // Far field of the total dipole p = Σ_b p'_b: the sweeps' far fields
    // plus that of the last increment (the secondary increments are not
    // small: touching neighbours make αT ~ 0.1–0.3, and leaving their far
    // fields out measured 2e-2 against the direct sum).
    for (int b = 0; b <= nit; ++b) {
      const auto ub = static_cast<std::size_t>(b);
      {
        std::vector<Multipole> dp(n);
        for (std::size_t i = 0; i < n; ++i) dp[i].d = kE * inc[i];
        // The secondary increments are smaller (αT ~ 0.1–0.3): a wider opening;
        // the primary dipoles' opening is an option (far_dipole_theta_rel).
        const double th = std::min(1.0, (b == 0 ? opt.far_dipole_theta_rel : 2.0) * theta);
        far_pass_cells(levels, g.x, dp, true, lx, ly, cut, th, ef, gf, nullptr, hf);
      }
      for (std::size_t i = 0; i < n; ++i) {
        etot_far[i] += ef[i];
        gtot_far[i] += gf[i];
        for (int c = 0; c < 10; ++c) htot_far[i].c[c] += hf[i].c[c];
      }
      if (b == nit) break;
      std::vector<Vec3> en;
      std::vector<Sym3> gn;
      centre_field_from_dipoles(g, inc, near, en, gn);
      for (std::size_t i = 0; i < n; ++i) {
        put3(i, FarRow::stage_e(ub), ef[i]);
        put6(i, FarRow::stage_grad(ub), gf[i]);
        inc[i] = model.alpha[i] * (en[i] + ef[i]);
      }
    }
  }
  const std::size_t o = FarRow::totals(nit);
  for (std::size_t i = 0; i < n; ++i) {
    put3(i, o, etot_far[i]);
    put6(i, o + FarRow::kTotalGradE, gtot_far[i]);
    st.far[w * i + o + FarRow::kTotalPhi] = phi_far[i];
    for (std::size_t c = 0; c < 10; ++c) st.far[w * i + o + FarRow::kTotalHess + c] = htot_far[i].c[c];
  }
  st.far_rate.clear();
  if (opt.far_rate) {
    // The same far pass over the charges' moment rates (v and ω of the
    // state: velocity Verlet's half-step values, O(dt) off) gives ∂/∂t of
    // E⁰, ∇E⁰, φ⁰ and H far at the fixed centres; the targets' own motion is
    // the Taylor step. The dipoles' far fields keep no rate.
    std::vector<Multipole> mr(n);
    for (std::size_t i = 0; i < n; ++i)
      mr[i] = multipole_rate_of(g.kq[i], g.off[i], s.velocity_m_s[i], s.angular_velocity_rad_s[i]);
    std::vector<Vec3> er;
    std::vector<Sym3> gr;
    std::vector<double> phr;
    std::vector<Hess> hr;
    far_pass_cells(levels, g.x, mr, false, lx, ly, cut, std::min(1.0, opt.far_rate_theta_rel * theta), er, gr,
                   &phr, hr);
    st.far_rate.assign(w * n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      double* r = &st.far_rate[w * i];
      const double e3[3] = {er[i].x, er[i].y, er[i].z};
      const double g6[6] = {gr[i].xx, gr[i].yy, gr[i].zz, gr[i].xy, gr[i].xz, gr[i].yz};
      for (std::size_t k = 0; k < 3; ++k) r[FarRow::kE0 + k] = r[o + FarRow::kTotalE + k] = e3[k];
      for (std::size_t k = 0; k < 6; ++k) r[FarRow::kGradE0 + k] = r[o + FarRow::kTotalGradE + k] = g6[k];
      r[o + FarRow::kTotalPhi] = phr[i];
      for (std::size_t c = 0; c < 10; ++c) r[o + FarRow::kTotalHess + c] = hr[i].c[c];
    }
  }
  st.cache_valid = 1;
  st.last_refresh_step = step;
  ++st.refreshes;
}

void ElectrostaticsTerm::Impl::evaluate_near_far(const GrainState& s, std::vector<Vec3>& f,
                                                 std::vector<Vec3>& t, double tau) {
  const std::size_t n = s.size(), w = stride();
  // The far cache as applied now (with its rate).
  std::vector<double> far_now;
  const double* F = far_rows_now(tau, 0, n, far_now);
  const int nit = model.dipole_iterations;
  const double lx = model.lx_m, ly = model.ly_m;
  const std::vector<Vec3> u = unwrapped(s);
  const Geometry g = make_geometry(s, model, &u);
  auto near = [&](std::size_t i, auto&& emit) {
    for (auto e = st.near_offset[i]; e < st.near_offset[i + 1]; ++e) {
      emit(near_entry(st.near_source[static_cast<std::size_t>(e)], g, lx, ly));
    }
  };
  auto get3 = [&](std::size_t i, std::size_t o) {
    return Vec3{F[w * i + o], F[w * i + o + 1], F[w * i + o + 2]};
  };
  auto get6 = [&](std::size_t i, std::size_t o) {
    const double* p = &F[w * i + o];
    return Sym3{p[0], p[1], p[2], p[3], p[4], p[5]};
  };
  std::vector<Vec3> dx(n);
  for (std::size_t i = 0; i < n; ++i) dx[i] = u[i] - get3(i, FarRow::kCentre);
  std::vector<Vec3> e0;
  std::vector<Sym3> g0;
  std::vector<std::vector<Sym3>> gm;
  Induction ind;
  const bool pol = polarisable(model);
  if (pol) {
    ind = induce(
        g, model, near, e0, g0, gm,
        [&](std::vector<Vec3>& e, std::vector<Sym3>& gr) {
          for (std::size_t i = 0; i < n; ++i) {
            const Sym3 gf = get6(i, FarRow::kGradE0);
            e[i] += get3(i, FarRow::kE0) + mul(gf, dx[i]);
            gr[i] += gf;
          }
        },
        [&](int b, std::vector<Vec3>& e, std::vector<Sym3>& gr) {
          const auto ub = static_cast<std::size_t>(b);
          for (std::size_t i = 0; i < n; ++i) {
            const Sym3 gf = get6(i, FarRow::stage_grad(ub));
            e[i] += get3(i, FarRow::stage_e(ub)) + mul(gf, dx[i]);
            gr[i] += gf;
          }
        });
  } else {
    ind.total.assign(n, Vec3{});
  }
  std::vector<double> uq;
  charge_forces(g, ind.total, model.softening_m * model.softening_m, near, f, t, uq);
  double en = 0;
  const std::size_t o = FarRow::totals(nit);
  for (std::size_t i = 0; i < n; ++i) {
    // Far zone on the target's charges (Taylor about the cached centre).
    std::array<double, 6> qi;
    for (int k = 0; k < 6; ++k) qi[k] = g.kq[i][k] / kE;
    const FarOnCharges fc = far_on_charges(&F[w * i + o], qi, g.off[i], dx[i], opt.far_target_quadrupole);
    f[i] += fc.f;
    t[i] += fc.t;
    // ½ Σ_k q φ_far(r_k) ≈ ½ (Q (φ − E⁰_far·Δx) − d·E⁰_far [− ½ Σ_k q s_k·∇E⁰_far s_k]).
    const Vec3 e0f = get3(i, FarRow::kE0);
    double uf = fc.q * (F[w * i + o + FarRow::kTotalPhi] - dot(e0f, dx[i])) - dot(fc.d, e0f);
    if (opt.far_target_quadrupole) uf += far_quadrupole_energy(&F[w * i + FarRow::kGradE0], qi, g.off[i]);
    en += uq[i] + 0.5 * uf;
  }
  if (pol) {
    add_dipole_forces(g0, gm, ind, f);
    for (std::size_t i = 0; i < n; ++i) en -= 0.5 * dot(ind.total[i], e0[i]);
    st.near_fields.resize(9 * n);
    for (std::size_t i = 0; i < n; ++i) {
      Sym3 gt = g0[i];
      for (const auto& gb : gm) gt += gb[i];
      const double v[9] = {e0[i].x, e0[i].y, e0[i].z, gt.xx, gt.yy, gt.zz, gt.xy, gt.xz, gt.yz};
      std::copy(v, v + 9, st.near_fields.begin() + static_cast<long>(9 * i));
    }
  } else {
    st.near_fields.clear();
  }
  dipoles = ind.total;
  energy = en;
}

double ElectrostaticsTerm::Impl::applied(std::uint64_t step, std::size_t n, std::span<Vec3> f,
                                        std::span<Vec3> t, bool add) const {
  const double* h = st.held.data();
  // held + a · slope per grain (the held forces' rate, or the difference of
  // the last two evaluations), or the held forces alone (slope null).
  auto apply = [&](double a, auto&& slope, bool sloped) {
    double v[6];
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t k = 0; k < 6; ++k) v[k] = sloped ? h[6 * i + k] + a * slope(6 * i + k) : h[6 * i + k];
      const Vec3 fi{v[0], v[1], v[2]}, ti{v[3], v[4], v[5]};
      if (add) { f[i] += fi; t[i] += ti; } else { f[i] = fi; t[i] = ti; }
    }
  };
  if (!st.held_rate.empty() && step >= st.last_near_step) {
    const double a = static_cast<double>(step - st.last_near_step);
    apply(a, [&](std::size_t c) { return st.held_rate[c]; }, true);
    return st.held_energy_J + a * st.held_rate_energy_J;
  }
  const bool ex = opt.near_extrapolate && st.prev_valid && step > st.last_near_step &&
                  st.last_near_step > st.prev_near_step;
  if (!ex) {
    apply(0.0, [](std::size_t) { return 0.0; }, false);
    return st.held_energy_J;
  }
  const double a = static_cast<double>(step - st.last_near_step) /
                   static_cast<double>(st.last_near_step - st.prev_near_step);
  apply(a, [&](std::size_t c) { return st.held[c] - st.held_prev[c]; }, true);
  return st.held_energy_J + a * (st.held_energy_J - st.held_prev_energy_J);
}

}  // namespace selfcharge::dem
