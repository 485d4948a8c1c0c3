#pragma once
// The state and the steps of ElectrostaticsTerm (electrostatics.hpp); one
// source file per concern: term.cpp (the term and its state), near_zone.cpp
// (near list and inner zone), refresh.cpp (far refresh and near_far
// evaluation), scheduling.cpp (when to refresh and measure, interval
// adaptation), charge_changes.cpp (held forces after neutralisations).
//
// Determinism: every loop runs over target grains, and each target sums its
// sources in a fixed order (source grain, then image) into its own outputs,
// so results do not depend on the number of OpenMP threads.
#include <array>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "../field_kernels.hpp"
#include "far_cache.hpp"
#include "geometry.hpp"
#include "selfcharge/dem/electrostatics.hpp"

namespace selfcharge::dem {

struct ElectrostaticsTerm::Impl {
  ElectrostaticsModel model;
  ElectrostaticsOptions opt;
  ElectrostaticsMethod method = ElectrostaticsMethod::kDirect;
  double radius_mean = 0, dt = 0, max_disp = 0;
  std::uint64_t check_every = 1;
  ElectrostaticsState st;  // the exportable state (far cache, near list, counters)
  std::vector<Vec3> dipoles;
  double energy = 0;
  ElectrostaticsTerm::Timings timings;

  void update_far_for_charge_changes(const es::Geometry& g, const std::vector<Vec3>& u,
                                     const std::vector<char>& changed,
                                     const std::vector<std::array<double, 6>>& dkq);
  // Sources (grain, moments ×k_e about its present centre) added to every
  // far target's cache and held forces; permanent: charges (also E⁰, φ⁰),
  // else induced dipoles (the totals and the first induction stage).
  // points: per source, its point charges {k_e q, offset from the centre}
  // to take exactly instead of the moments (the charges changed by a
  // neutralisation: one or two domains).
  void add_far_sources(const std::vector<Vec3>& u, const es::Geometry& g,
                       const std::vector<std::pair<std::size_t, std::array<double, 20>>>& src, bool permanent,
                       const std::vector<std::vector<std::array<double, 4>>>* points = nullptr);
  // Far cache row length (far_cache.hpp).
  std::size_t stride() const { return es::FarRow::stride(model.dipole_iterations); }
  // Grain i's centre at the last refresh (its far row's first entries).
  Vec3 far_centre(std::size_t i) const {
    const double* r = &st.far[stride() * i + es::FarRow::kCentre];
    return Vec3{r[0], r[1], r[2]};
  }

  // Positions unwrapped relative to the refresh (near lists keep their images).
  std::vector<Vec3> unwrapped(const GrainState& s) const {
    std::vector<Vec3> u(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Vec3 ref = far_centre(i);
      u[i] = ref + min_image(s.position_m[i] - ref, model.lx_m, model.ly_m);
    }
    return u;
  }

  // far_image_flips (image_flips.cpp): the pairs that may flip, listed at a
  // refresh, and the flips since applied to the far cache and held forces.
  void list_flip_pairs(const es::Geometry& g);
  void follow_image_flips(const GrainState& s, std::uint64_t step);

  void refresh(const GrainState& s, std::uint64_t step);
  void build_near_list(const es::Geometry& g);
  // Forces from the near zone now + the far cache.
  // tau: seconds since the refresh (the far cache applied with its rate, far_rate).
  void evaluate_near_far(const GrainState& s, std::vector<Vec3>& f, std::vector<Vec3>& t, double tau = 0.0);
  // Far-cache rows [i0, i1) as applied tau after the refresh, cache + rate · τ
  // (far_rate): into scratch, or st.far itself when there is nothing to add.
  const double* far_rows_now(double tau, std::size_t i0, std::size_t i1, std::vector<double>& scratch) const {
    const std::size_t w = stride();
    if (tau == 0.0 || st.far_rate.size() != st.far.size()) return st.far.data() + w * i0;
    scratch.assign(st.far.begin() + static_cast<long>(w * i0), st.far.begin() + static_cast<long>(w * i1));
    for (std::size_t k = 0; k < scratch.size(); ++k) scratch[k] += tau * st.far_rate[w * i0 + k];
    return scratch.data();
  }
  double tau_at(std::uint64_t step) const {
    return st.far_rate.empty() || step < st.last_refresh_step ? 0.0
                                                                : static_cast<double>(step - st.last_refresh_step) * dt;
  }
  bool refresh_due(const GrainState& s, std::uint64_t step) const;
  // The forces, torques and energy applied at `step` from the held near
  // evaluations (extrapolated linearly from the last two when allowed).
  double applied(std::uint64_t step, std::size_t n, std::span<Vec3> f, std::span<Vec3> t, bool add) const;
  void check_and_adapt(const GrainState& s, std::uint64_t step, double t_s, double sum_abs_q);
  // A measurement is due at this refresh: by time, or by the change of the
  // bed's Σ|q| since the last one (error_check_charge_factor).
  bool check_due(std::uint64_t step, double sum_abs_q) const;
  // Held forces: the change of the charge–charge forces since the charges
  // they were made with (near_charge_updates).
  // far_only: only the far cache learns the changes (before a near
  // evaluation, which sees the new charges itself).
  void correct_for_charge_changes(const GrainState& s, bool far_only = false, double tau = 0.0);
  void follow_dipoles(const es::Geometry& g, const std::vector<std::pair<std::size_t, Vec3>>& dps);
  void hold_charges(const GrainState& s);
  // near_inner_rel: the inner pairs and the geometry of the near evaluation
  // just made, and the change of their forces since (charges and held
  // dipoles, electrostatics.hpp).
  bool inner_on() const { return opt.near_inner_rel > 0 && !st.inner_offset.empty(); }
  void hold_inner(const GrainState& s);
  double add_inner_change(const GrainState& s, std::span<Vec3> f, std::span<Vec3> t) const;
  struct InnerForces {
    Vec3 f{}, t{};
    double u = 0;
  };
  InnerForces inner_target(const es::Geometry& g, std::size_t i, const std::vector<Vec3>& p, kernels::ChargeBatch& cb,
                           kernels::DipoleBatch& db) const;
  // The evaluation's side of add_inner_change per target, with the charges
  // and dipoles it was made with (derived from the state: not checkpointed,
  // rebuilt in full after a resume, with the same result).
  struct InnerCache {
    std::vector<InnerForces> then;
    std::vector<std::array<double, 6>> q;
    std::vector<Vec3> p;
  };
  mutable InnerCache inner_cache;
};

}  // namespace selfcharge::dem
