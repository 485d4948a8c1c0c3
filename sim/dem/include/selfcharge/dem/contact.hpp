#pragma once
// Contact sub-models, LAMMPS GRANULAR style (normal / tangential split), each
// a small evaluator value type in HOOMD style: parameters + one evaluate
// function holding the formula, plugged into the generic loop of
// simulation.cpp for grain–grain and grain–wall contacts alike.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "selfcharge/core/constants.hpp"
#include "selfcharge/dem/vec3.hpp"

namespace selfcharge::dem {

// History of one contact, carried from step to step and through checkpoints
// (LAMMPS' restart bugs are the warning: a restart without it changes results).
struct ContactHistory {
  double delta_max_m = 0.0;  // largest overlap reached in this contact
  Vec3 xi_m;                 // Cundall–Strack tangential spring (i relative to j)
  std::uint8_t touching = 0; // geometric overlap at the last evaluation
  std::uint8_t loaded = 0;   // Walton–Braun force > 0 at the last evaluation
  std::uint8_t fresh = 0;    // the contact began at the last evaluation (not checkpointed)
  // Bottom-wall contacts only (the quadrature_lasting kick reading counts a
  // lasting floor contact as one hit per collision duration; config.hpp):
  // the contact has been kicked, and the steps it has lasted since it began
  // or since its last kick. Zero for grain pairs. Checkpointed.
  std::uint8_t kicked = 0;
  std::uint32_t age_steps = 0;
};

// Walton & Braun (1986), linear hysteretic normal force:
//   loading (δ = δ_max):   F = k_l δ
//   unloading/reloading:   F = k_u (δ − δ_0),  δ_0 = (1 − k_l/k_u) δ_max
//   i.e. F = max(0, k_u (δ − δ_0)) with δ_max updated first; continuous at
//   δ = δ_max. A binary collision loads at ω_l = sqrt(k_l/m*), unloads at
//   ω_u = sqrt(k_u/m*): restitution e = ω_l/ω_u = sqrt(k_l/k_u) exactly, and
//   duration π/(2ω_l) + π/(2ω_u). Reloading below δ_max is elastic.
struct WaltonBraunNormal {
  double k_load = 70.0, k_unload = 80.0;
  double plastic = 1.0 - 70.0 / 80.0;  // 1 − k_l/k_u (set by Make)

  static WaltonBraunNormal Make(double k_l, double k_u) { return {k_l, k_u, 1.0 - k_l / k_u}; }

  // Updates delta_max and returns the normal force magnitude (repulsive ≥ 0).
  double evaluate(double delta, double& delta_max) const {
    delta_max = std::max(delta_max, delta);
    return std::max(0.0, k_unload * (delta - plastic * delta_max));
  }
  // Elastic energy the contact would return on unloading: ½ k_u (δ − δ_0)².
  double recoverable_energy(double delta, double delta_max) const {
    const double s = std::max(0.0, delta - plastic * delta_max);
    return 0.5 * k_unload * s * s;
  }
  // Contact duration (force > 0) for reduced mass m*.
  double duration(double m_eff) const {
    return 0.5 * constants::pi * (std::sqrt(m_eff / k_load) + std::sqrt(m_eff / k_unload));
  }
};

// Cundall & Strack (1979) tangential spring with a Coulomb cap (the model of
// LAMMPS' gran/hooke/history, which the benchmark compares against):
//   ξ ← ξ projected on the current tangent plane (as LAMMPS' hooke/history
//   does; the length lost is O(θ²) per step for a normal turning θ), ξ += v_t dt,
//   F_t = −k_t ξ − γ_t v_t;  if |F_t| > μ F_n: F_t ← μ F_n F_t/|F_t| and ξ is
//   set back to −(F_t + γ_t v_t)/k_t. Why this model: in sliding it is exactly
//   the paper's kinetic friction μ F_n, and it sticks (a settled bed rests
//   instead of creeping, as a regularised pure-kinetic law would), with the
//   stick state being history that the checkpoint carries.
struct CundallStrackTangential {
  double k_t = 20.0, gamma_t = 0.0, mu = 0.4;
  double inv_k_t = 1.0 / 20.0;

  // n: unit normal (from i to j), v_t: tangential relative velocity of i's
  // contact point w.r.t. j's, f_n: Walton–Braun normal force. Returns the
  // tangential force on i and updates xi.
  Vec3 evaluate(const Vec3& n, const Vec3& v_t, double f_n, double dt, Vec3& xi) const {
    xi -= dot(xi, n) * n;  // keep the spring in the current contact plane
    xi += v_t * dt;
    Vec3 ft = -k_t * xi - gamma_t * v_t;
    const double ft2 = dot(ft, ft);
    const double cap = mu * f_n;
    if (ft2 > cap * cap) {
      if (ft2 > 0.0) {
        ft *= cap / std::sqrt(ft2);
        xi = -inv_k_t * (ft + gamma_t * v_t);
      }
    }
    return ft;
  }
};

}  // namespace selfcharge::dem
