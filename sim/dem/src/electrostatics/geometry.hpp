#pragma once
// The geometry of one evaluation (centres, space-frame domain offsets, k_e q),
// the sources a target sees (grains and their periodic images) and the
// constants every part of the electrostatics shares.
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "../field_kernels.hpp"
#include "multipole.hpp"
#include "selfcharge/core/constants.hpp"
#include "selfcharge/dem/electrostatics.hpp"

namespace selfcharge::dem::es {

constexpr double kE = constants::coulomb_k_Nm2_C2;
// Targets per OpenMP team below which loops stay serial (never changes results).
constexpr std::size_t kParallelTargets = 128;

// Per-evaluation geometry: centres, space-frame charge offsets, charges.
struct Geometry {
  std::size_t n = 0;
  std::vector<Vec3> x;                    // centres (unwrapped for near_far)
  std::vector<std::array<Vec3, 6>> off;   // R_d a_ik
  std::vector<std::array<double, 6>> kq;  // k_e q_ik
  std::vector<Vec3> ksum_dip;             // k_e Σ_k q_k off_k (permanent dipole × k_e)
  std::vector<double> kQ;                 // k_e Σ_k q_k
};

Geometry make_geometry(const GrainState& s, const ElectrostaticsModel& m,
                       const std::vector<Vec3>* centres = nullptr);
// A centre with x and y wrapped into the periodic box [0, lx) × [0, ly).
inline Vec3 wrapped_xy(Vec3 v, double lx, double ly) {
  v.x -= lx * std::floor(v.x / lx);
  v.y -= ly * std::floor(v.y / ly);
  return v;
}
// True when any domain of any grain carries charge.
bool any_charge(const GrainState& s);
// Σ_i Σ_k |q_ik| (C).
double sum_abs_charge(const GrainState& s);

// Sources seen by a target: a list of (source grain, source centre).
struct Source {
  std::uint32_t j;
  Vec3 c;
};

// A near-list entry j · 25 + (tx + 2) · 5 + (ty + 2) as the source it names:
// grain j at its centre shifted by the lattice vector (tx Lx, ty Ly).
inline Source near_entry(std::int64_t code, const Geometry& g, double lx, double ly) {
  const auto j = static_cast<std::uint32_t>(code / 25);
  const int tx = static_cast<int>((code % 25) / 5) - 2, ty = static_cast<int>(code % 5) - 2;
  return Source{j, g.x[j] + Vec3{tx * lx, ty * ly, 0.0}};
}

// Source j's six domain charges (k_e q, nonzero ones) at src.c + offsets,
// appended to a kernel batch.
inline void push_charges(kernels::ChargeBatch& cb, const std::array<double, 6>& kq,
                         const std::array<Vec3, 6>& off, const Vec3& centre) {
  for (int l = 0; l < 6; ++l) {
    if (kq[l] == 0.0) continue;
    const Vec3 c = centre + off[l];
    cb.push(c.x, c.y, c.z, kq[l]);
  }
}

// All sources of target i for the direct sum: each grain j at the nearest
// image plus the nine shifts; i's own copies, not i itself.
template <class Emit>
void for_all_sources(const Geometry& g, double lx, double ly, std::size_t i, Emit&& emit) {
  for (std::size_t j = 0; j < g.n; ++j) {
    const Vec3 base = g.x[i] + min_image(g.x[j] - g.x[i], lx, ly);
    for (int sx = -1; sx <= 1; ++sx)
      for (int sy = -1; sy <= 1; ++sy) {
        if (j == i && sx == 0 && sy == 0) continue;
        emit(Source{static_cast<std::uint32_t>(j), base + Vec3{sx * lx, sy * ly, 0.0}});
      }
  }
}

// Charge multipoles of every grain (about its centre).
std::vector<Multipole> charge_multipoles(const Geometry& g);

}  // namespace selfcharge::dem::es
