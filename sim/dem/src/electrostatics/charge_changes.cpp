// Held forces after neutralisations: the charge–charge corrections, the
// induced dipoles followed, and the far cache told of the changed sources.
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

void ElectrostaticsTerm::Impl::hold_charges(const GrainState& s) {
  st.held_charges_C.resize(6 * s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int k = 0; k < 6; ++k) st.held_charges_C[6 * i + static_cast<std::size_t>(k)] = s.charges_C[i][k];
}

// ΔF_i = Σ_k [q'_ik E'(r_ik) − q_ik E(r_ik)] over i's near sources at the
// present positions, with E' − E the field of the changed sources' Δq:
// for a changed target, Δq_ik times the field of its sources as held (their
// old charges and the last induced dipoles) plus its far zone through ΔQ and
// Δd; for every target, q'_ik times the field of the changed sources' Δq.
// The same correction goes into the previous evaluation's forces so that
// the extrapolation's slope is unchanged. The energy gets the change of
// U_qq to the same order.
void ElectrostaticsTerm::Impl::correct_for_charge_changes(const GrainState& s, bool far_only, double tau) {
  const std::size_t n = s.size();
  if (st.held_charges_C.size() != 6 * n) return;
  std::vector<char> changed(n, 0);
  bool any = false;
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 6; ++k)
      if (s.charges_C[i][k] != st.held_charges_C[6 * i + static_cast<std::size_t>(k)]) changed[i] = any = true;
  if (!any) return;
  const int nit = model.dipole_iterations;
  const double lx = model.lx_m, ly = model.ly_m, eps2 = model.softening_m * model.softening_m;
  const std::vector<Vec3> u = unwrapped(s);
  const Geometry g = make_geometry(s, model, &u);  // new charges
  std::vector<std::array<double, 6>> dkq(n), okq(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 6; ++k) {
      okq[i][k] = kE * st.held_charges_C[6 * i + static_cast<std::size_t>(k)];
      dkq[i][k] = g.kq[i][k] - okq[i][k];
    }
  if (far_only) {
    if (st.cache_valid && opt.far_charge_updates) update_far_for_charge_changes(g, u, changed, dkq);
    hold_charges(s);
    return;
  }
  // Targets: the changed grains and every grain with a changed near source,
  // found through the changed grains' own near lists (the lists are
  // symmetric: j is in i's list at lattice shift w exactly when i is in j's
  // at −w).
  // i · span + the code of a changed source j as seen from i, and i · span +
  // 25 n marking a changed target itself.
  const std::int64_t span = 25 * static_cast<std::int64_t>(n) + 1;
  std::vector<std::int64_t> seen;
  for (std::size_t j = 0; j < n; ++j) {
    if (!changed[j]) continue;
    for (auto e = st.near_offset[j]; e < st.near_offset[j + 1]; ++e) {
      const std::int64_t code = st.near_source[static_cast<std::size_t>(e)];
      const std::int64_t i = code / 25, wx = (code % 25) / 5 - 2, wy = code % 5 - 2;
      const std::int64_t back = static_cast<std::int64_t>(j) * 25 + (2 - wx) * 5 + (2 - wy);
      seen.push_back(i * span + back);
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (changed[i]) seen.push_back(static_cast<std::int64_t>(i) * span + (span - 1));
  std::sort(seen.begin(), seen.end());
  const std::size_t o = FarRow::totals(nit);
  double du = 0;
  kernels::ChargeBatch old_q, dq_src;
  kernels::DipoleBatch old_p, no_p;
  // Dipoles that follow the changes (dipole_follow_rel), applied after the
  // loop so that every target above sees the dipoles as held.
  const bool follow = polarisable(model) && st.near_fields.size() == 9 * n;
  const double follow2 = std::pow(opt.dipole_follow_rel * 2.0 * radius_mean, 2);
  std::vector<std::pair<std::size_t, Vec3>> dps;
  for (std::size_t a = 0; a < seen.size();) {
    // One target i: its changed near sources are seen[a, b).
    const auto i = static_cast<std::size_t>(seen[a] / span);
    std::size_t b = a;
    while (b < seen.size() && static_cast<std::size_t>(seen[b] / span) == i) ++b;
    dq_src.clear();
    bool close = false;
    for (std::size_t m = a; m < b; ++m) {
      const std::int64_t code = seen[m] - static_cast<std::int64_t>(i) * span;
      if (code == span - 1) continue;  // the marker of a changed target
      const Source src = near_entry(code, g, lx, ly);
      push_charges(dq_src, dkq[src.j], g.off[src.j], src.c);
      const Vec3 d = src.c - g.x[i];
      close = close || dot(d, d) <= follow2;
    }
    if (changed[i]) {
      // Its near sources as held: old charges, the last induced dipoles.
      old_q.clear();
      old_p.clear();
      for (auto e = st.near_offset[i]; e < st.near_offset[i + 1]; ++e) {
        const Source src = near_entry(st.near_source[static_cast<std::size_t>(e)], g, lx, ly);
        push_charges(old_q, okq[src.j], g.off[src.j], src.c);
        const Vec3 kp = kE * dipoles[src.j];
        if (kp.x != 0.0 || kp.y != 0.0 || kp.z != 0.0) old_p.push(src.c.x, src.c.y, src.c.z, kp.x, kp.y, kp.z);
      }
    }
    Vec3 df{}, dtq{};
    for (int k = 0; k < 6; ++k) {
      const Vec3 atv = g.x[i] + g.off[i][k];
      const double at[3] = {atv.x, atv.y, atv.z};
      double e_old[4] = {0, 0, 0, 0}, e_d[4] = {0, 0, 0, 0};  // E and φ (the energy needs φ_Δ only)
      if (changed[i] && dkq[i][k] != 0.0) kernels::add_soft_charge_and_dipole_field(at, old_q, eps2, old_p, e_old);
      kernels::add_soft_charge_and_dipole_field(at, dq_src, eps2, no_p, e_d);
      const Vec3 fk = (dkq[i][k] / kE) * Vec3{e_old[0], e_old[1], e_old[2]} +
                      (g.kq[i][k] / kE) * Vec3{e_d[0], e_d[1], e_d[2]};
      df += fk;
      dtq += cross(g.off[i][k], fk);
      // ΔU_qq = ½ Σ (q'q' − qq) K = ½ Σ_a (q'_a + q_a) φ_Δ(a), φ_Δ the
      // potential of the changed sources' Δq (exact for the near pairs).
      du += 0.5 * (g.kq[i][k] + okq[i][k]) / kE * e_d[3];
    }
    if (changed[i] && st.cache_valid) {
      // Far zone on the changed charges Δq (as evaluate_near_far).
      // Its far row as applied now (with its rate).
      std::vector<double> scratch;
      const double* row = far_rows_now(tau, i, i + 1, scratch);
      const Vec3 ref{row[FarRow::kCentre], row[FarRow::kCentre + 1], row[FarRow::kCentre + 2]};
      const Vec3 dx = u[i] - ref;
      std::array<double, 6> dqi;
      for (int k = 0; k < 6; ++k) dqi[k] = dkq[i][k] / kE;
      const FarOnCharges fc = far_on_charges(&row[o], dqi, g.off[i], dx, opt.far_target_quadrupole);
      df += fc.f;
      dtq += fc.t;
      const Vec3 e0f{row[FarRow::kE0], row[FarRow::kE0 + 1], row[FarRow::kE0 + 2]};
      du += fc.q * (row[o + FarRow::kTotalPhi] - dot(e0f, dx)) - dot(fc.d, e0f);
      if (opt.far_target_quadrupole) du += far_quadrupole_energy(&row[FarRow::kGradE0], dqi, g.off[i]);
    }
    if (follow && dq_src.size() > 0) {
      // The changed charges' field ΔE⁰ and gradient ΔG at i's centre: the
      // force on i's dipole as held, ΔG p (the reaction of the Δq charges
      // feeling p above), and, for a grain close enough, Δp = α ΔE⁰ with
      // G Δp + ΔG Δp; U_pol = −½ p·E⁰ changes with both.
      double fg[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
      const double at[3] = {g.x[i].x, g.x[i].y, g.x[i].z};
      kernels::add_charge_field_grad(at, dq_src, fg);
      double* nf = &st.near_fields[9 * i];
      const Vec3 de{fg[0], fg[1], fg[2]}, e0{nf[0], nf[1], nf[2]};
      const Sym3 dg{fg[3], fg[4], fg[5], fg[6], fg[7], fg[8]}, gt{nf[3], nf[4], nf[5], nf[6], nf[7], nf[8]};
      const Vec3 p = dipoles[i];
      const Vec3 dp = close ? model.alpha[i] * de : Vec3{};
      df += mul(dg, p) + mul(gt, dp) + mul(dg, dp);
      du -= 0.5 * (dot(p + dp, e0 + de) - dot(p, e0));
      for (int c = 0; c < 9; ++c) nf[c] += fg[c];
      if (close) dps.emplace_back(i, dp);
    }
    const double v[6] = {df.x, df.y, df.z, dtq.x, dtq.y, dtq.z};
    for (int c = 0; c < 6; ++c) {
      st.held[6 * i + static_cast<std::size_t>(c)] += v[c];
      if (st.prev_valid) st.held_prev[6 * i + static_cast<std::size_t>(c)] += v[c];
    }
    a = b;
  }
  if (!dps.empty()) follow_dipoles(g, dps);
  if (st.cache_valid && opt.far_charge_updates) {
    update_far_for_charge_changes(g, u, changed, dkq);
    if (opt.far_dipole_updates && !dps.empty()) {
      std::vector<std::pair<std::size_t, std::array<double, 20>>> src;
      for (const auto& [j, dp] : dps) {
        std::array<double, 20> m{};
        m[1] = kE * dp.x;
        m[2] = kE * dp.y;
        m[3] = kE * dp.z;
        src.emplace_back(j, m);
      }
      add_far_sources(u, g, src, false);
    }
  }
  st.held_energy_J += du;
  if (st.prev_valid) st.held_prev_energy_J += du;
  hold_charges(s);
}

// The followed dipoles' Δp act on their near zones at once: on every near
// source's charges (as they are now, with their torques) and on its dipole
// (as now, Δp included); the same into the previous evaluation's forces.
// Δp's far zone and the secondary dipoles it induces follow at the next
// near evaluation and refresh.
void ElectrostaticsTerm::Impl::follow_dipoles(const Geometry& g,
                                              const std::vector<std::pair<std::size_t, Vec3>>& dps) {
  const double lx = model.lx_m, ly = model.ly_m;
  for (const auto& [i, dp] : dps) dipoles[i] += dp;
  // Each followed dipole's share on its near sources (force and torque,
  // gradient at the centre), computed apart — one SIMD pass over the six
  // charges and the centre of every near source — then added in the order
  // of dps, so that the sums do not depend on the thread count.
  struct Share {
    std::size_t j;
    double v[6];   // force, torque
    double gr[6];  // ∇E at the centre (xx yy zz xy xz yz)
  };
  std::vector<std::vector<Share>> shares(dps.size());
  const long nd = static_cast<long>(dps.size());
#pragma omp parallel if (nd >= 8 && g.n >= kParallelTargets)
  {
    kernels::TargetBatch tb;
    std::vector<double> out;
#pragma omp for schedule(dynamic, 1)
    for (long a = 0; a < nd; ++a) {
      const std::size_t i = dps[static_cast<std::size_t>(a)].first;
      const Vec3 kdp = kE * dps[static_cast<std::size_t>(a)].second;
      const double kp[3] = {kdp.x, kdp.y, kdp.z};
      tb.clear();
      for (auto e = st.near_offset[i]; e < st.near_offset[i + 1]; ++e) {
        const Source src = near_entry(st.near_source[static_cast<std::size_t>(e)], g, lx, ly);
        const Vec3 c = src.c - g.x[i];
        for (int k = 0; k < 6; ++k) {
          const Vec3 r = c + g.off[src.j][k];
          tb.push(r.x, r.y, r.z, 1.0);
        }
        tb.push(c.x, c.y, c.z, 1.0);
      }
      out.resize(9 * tb.cap);
      kernels::dipole_at_targets(kp, tb, out.data());
      const std::size_t cs = tb.cap;
      auto& sh = shares[static_cast<std::size_t>(a)];
      sh.reserve(static_cast<std::size_t>(st.near_offset[i + 1] - st.near_offset[i]));
      std::size_t row = 0;
      for (auto e = st.near_offset[i]; e < st.near_offset[i + 1]; ++e) {
        const std::size_t j = near_entry(st.near_source[static_cast<std::size_t>(e)], g, lx, ly).j;
        Vec3 fj{}, tj{};
        for (int k = 0; k < 6; ++k, ++row) {
          if (g.kq[j][k] == 0.0) continue;
          const Vec3 fk = (g.kq[j][k] / kE) * Vec3{out[row], out[cs + row], out[2 * cs + row]};
          fj += fk;
          tj += cross(g.off[j][k], fk);
        }
        const Sym3 gr{out[3 * cs + row], out[4 * cs + row], out[5 * cs + row],
                      out[6 * cs + row], out[7 * cs + row], out[8 * cs + row]};
        ++row;
        fj += mul(gr, dipoles[j]);
        sh.push_back(Share{j, {fj.x, fj.y, fj.z, tj.x, tj.y, tj.z}, {gr.xx, gr.yy, gr.zz, gr.xy, gr.xz, gr.yz}});
      }
    }
  }
  for (const auto& sh : shares)
    for (const Share& e : sh) {
      double* nf = st.near_fields.data() + 9 * e.j;
      for (int c = 0; c < 6; ++c) nf[3 + c] += e.gr[c];
      for (int c = 0; c < 6; ++c) {
        st.held[6 * e.j + static_cast<std::size_t>(c)] += e.v[c];
        if (st.prev_valid) st.held_prev[6 * e.j + static_cast<std::size_t>(c)] += e.v[c];
      }
    }
}

// The far zone of every target learns the changed grains' Δq at once: each
// changed grain's Δq (its changed domains as exact point charges, at its
// present centre and orientation) at every target's
// cached centre, over the nine copies of the 3×3 window that are not in the
// target's near list, goes into the target's cached E⁰, ∇E⁰, φ⁰ and total
// E, ∇E, H, and its far-zone force and torque into the held forces (and the
// previous evaluation's). Without it a far target sees a neutralisation only
// at the next far refresh, the largest part of the error just before one in
// a charging bed (1.5e-2 against 4.7e-3 at η = 0, docs/charging.md). The
// energy needs nothing here: the changed grain's own far coupling (above)
// already carries ΔU of its far pairs. The induced dipoles and their far
// fields follow at the next near evaluation and refresh.
void ElectrostaticsTerm::Impl::update_far_for_charge_changes(const Geometry& g, const std::vector<Vec3>& u,
                                                             const std::vector<char>& changed,
                                                             const std::vector<std::array<double, 6>>& dkq) {
  // A neutralisation changes one or two domains of a grain: taken as point
  // charges they are exact (their octupole about the centre is not), at
  // about the same cost (measured: the kernel's stores dominate).
  std::vector<std::pair<std::size_t, std::array<double, 20>>> src;
  std::vector<std::vector<std::array<double, 4>>> points;
  for (std::size_t j = 0; j < g.n; ++j) {
    if (!changed[j]) continue;
    src.emplace_back(j, std::array<double, 20>{});
    auto& pj = points.emplace_back();
    for (int k = 0; k < 6; ++k)
      if (dkq[j][k] != 0.0) pj.push_back({dkq[j][k], g.off[j][k].x, g.off[j][k].y, g.off[j][k].z});
  }
  add_far_sources(u, g, src, true, &points);
}

void ElectrostaticsTerm::Impl::add_far_sources(const std::vector<Vec3>& u, const Geometry& g,
                                               const std::vector<std::pair<std::size_t, std::array<double, 20>>>& src,
                                               bool permanent,
                                               const std::vector<std::vector<std::array<double, 4>>>* points) {
  const std::size_t n = g.n, w = stride();
  const double lx = model.lx_m, ly = model.ly_m;
  const std::size_t o = FarRow::totals(model.dipole_iterations);
  if (src.empty()) return;
  // Each source's near list, read backwards: target i sees j at u_j − w L
  // (the lists are symmetric), grouped by target.
  struct SourceNear {
    std::vector<std::pair<std::uint32_t, Vec3>> nl;
    std::vector<std::int64_t> first;
  };
  std::vector<SourceNear> sn(src.size());
  for (std::size_t a = 0; a < src.size(); ++a) {
    const std::size_t j = src[a].first;
    auto& nl = sn[a].nl;
    for (auto e = st.near_offset[j]; e < st.near_offset[j + 1]; ++e) {
      const std::int64_t code = st.near_source[static_cast<std::size_t>(e)];
      const auto i = static_cast<std::uint32_t>(code / 25);
      const int wx = static_cast<int>((code % 25) / 5) - 2, wy = static_cast<int>(code % 5) - 2;
      nl.emplace_back(i, u[j] - Vec3{wx * lx, wy * ly, 0.0});
    }
    std::sort(nl.begin(), nl.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    auto& first = sn[a].first;
    first.assign(n + 1, 0);
    for (const auto& e : nl) ++first[e.first + 1];
    for (std::size_t i = 0; i < n; ++i) first[i + 1] += first[i];
  }
  // Targets in fixed blocks of kBlock, the blocks shared among the threads:
  // a target's lane in its block, and so its sums, do not depend on the
  // thread count.
  constexpr std::size_t kBlock = 128;
  const long nblocks = static_cast<long>((n + kBlock - 1) / kBlock);
#pragma omp parallel for schedule(static) if (n >= kParallelTargets)
  for (long bl = 0; bl < nblocks; ++bl) {
    const std::size_t i0 = static_cast<std::size_t>(bl) * kBlock, i1 = std::min(n, i0 + kBlock);
    kernels::TargetBatch tb;
    std::vector<double> acc;
    std::array<Vec3, kBlock> d0;  // the source's nearest image seen from each target of the block
    for (std::size_t a = 0; a < src.size(); ++a) {
      const std::size_t j = src[a].first;
      const auto& nl = sn[a].nl;
      const auto& first = sn[a].first;
      for (std::size_t i = i0; i < i1; ++i)
        d0[i - i0] = min_image(u[j] - far_centre(i), lx, ly);
      for (int sx = -1; sx <= 1; ++sx)
        for (int sy = -1; sy <= 1; ++sy) {
          tb.clear();
          for (std::size_t i = i0; i < i1; ++i) {
            const Vec3 xi = far_centre(i);
            const Vec3 d = d0[i - i0] + Vec3{sx * lx, sy * ly, 0.0};
            bool far = !(i == j && sx == 0 && sy == 0);
            for (auto k = first[i]; far && k < first[i + 1]; ++k) {
              const Vec3 gap = nl[static_cast<std::size_t>(k)].second - (xi + d);
              far = std::abs(gap.x) > 0.5 * lx || std::abs(gap.y) > 0.5 * ly;
            }
            // A slot left out keeps a harmless offset (one box length).
            if (far) tb.push(-d.x, -d.y, -d.z, 1.0);
            else tb.push(lx, 0.0, 0.0, 0.0);
          }
          if (acc.size() != 20 * tb.cap) acc.assign(20 * tb.cap, 0.0);
          if (points) {
            for (const auto& pt : (*points)[a]) {
              const double off[3] = {pt[1], pt[2], pt[3]};
              kernels::add_charge_at_targets(pt[0], off, tb, acc.data());
            }
          } else {
            kernels::add_multipole_at_targets(src[a].second.data(), tb, acc.data());
          }
        }
    }
    const std::size_t c = tb.cap;
    for (std::size_t i = i0; i < i1; ++i) {
      double row[20];
      for (std::size_t k = 0; k < 20; ++k) row[k] = acc[k * c + (i - i0)];
      double* f = &st.far[w * i];
      // Charges: E⁰ and ∇E⁰ far (FarRow::kE0.., induction) and the totals with φ⁰;
      // dipoles: the first induction stage's far field (FarRow::stage_e(0)..) and the
      // totals without φ⁰ (the charge–charge potential of the energy).
      const std::size_t part = permanent ? FarRow::kE0 : FarRow::stage_e(0);
      for (std::size_t k = 0; k < 3; ++k) {
        f[part + k] += row[k];
        f[o + k] += row[k];
      }
      for (std::size_t k = 0; k < 6; ++k) {
        f[part + 3 + k] += row[3 + k];
        f[o + 3 + k] += row[3 + k];
      }
      if (permanent) f[o + FarRow::kTotalPhi] += row[9];
      else row[9] = 0.0;
      for (std::size_t k = 0; k < 10; ++k) f[o + FarRow::kTotalHess + k] += row[10 + k];
      std::array<double, 6> qi;
      for (int k = 0; k < 6; ++k) qi[k] = g.kq[i][k] / kE;
      const Vec3 dx = u[i] - Vec3{f[0], f[1], f[2]};
      const FarOnCharges fc = far_on_charges(row, qi, g.off[i], dx, opt.far_target_quadrupole);
      const double v[6] = {fc.f.x, fc.f.y, fc.f.z, fc.t.x, fc.t.y, fc.t.z};
      for (std::size_t k = 0; k < 6; ++k) {
        st.held[6 * i + k] += v[k];
        if (st.prev_valid) st.held_prev[6 * i + k] += v[k];
      }
    }
  }
}

}  // namespace selfcharge::dem
