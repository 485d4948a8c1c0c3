#pragma once
// Charging observables of a DEM state (paper Eq. 3, Figs. 3–4), computed from
// what the run hands out; the simulation never sees them.
//  - q̄ = (1/N) Σ_i |Σ_k q_ik|                                    (Eq. 3)
//  - Σ|q| per one-mean-diameter height slice (Fig. 3a, c: "the sum of the
//    absolute values of charges in each slice"), read as the grains' net
//    charges |Σ_k q_ik| summed over the grains whose centre is in the slice
//    (the same per-grain charge as q̄; domain charges of one grain cancel).
//  - R_cg = k_e q̄² / (r̄_min² m̄ g) (Fig. 3 caption, given there in cgs as
//    q̄²/(r̄_min² m̄ g); the SI form needs Coulomb's constant k_e), for the
//    whole bed and for a set of slices (q̄, r̄_min, m̄ over their grains);
//    r̄_min is the mean distance to the nearest neighbour (minimum image).
//  - the permanent polarisation Σ_i Σ_k q_ik R_d,i a_ik (a_ik the domain axes
//    in space), whose magnitude the summary reports.
#include <array>
#include <span>
#include <vector>

#include "selfcharge/dem/simulation.hpp"

namespace selfcharge::analysis {

double net_charge_C(const std::array<double, 6>& q);
double mean_abs_charge_C(const dem::GrainState& s);  // q̄
// Σ|q_i| of the grains with centre in [k·w, (k+1)·w), k = 0..n_slices−1 (the
// top slice also takes every grain above it).
std::vector<double> charge_by_height_C(const dem::GrainState& s, double slice_m, std::size_t n_slices);
// Distance from each grain's centre to its nearest neighbour's (minimum
// image in x, y; infinity for a grain alone). O(N²): fine for frames.
std::vector<double> nearest_distances_m(const dem::GrainState& s, double lx_m, double ly_m);
// Mean nearest-neighbour centre distance over the grains in `select`
// (empty: all), neighbours searched among all grains; periodic in x, y.
double mean_nearest_distance_m(const dem::GrainState& s, double lx_m, double ly_m,
                               std::span<const std::size_t> select = {});
// R_cg = k_e q̄² / (r̄² m̄ g) from the means over a set of grains: the one
// formula every R_cg of the product goes through.
double coulomb_gravity_ratio(double q_mean_C, double r_mean_m, double m_mean_kg, double g_m_s2);
// R_cg of the grains in `select` (empty: all) at gravity g (> 0).
double coulomb_gravity_ratio(const dem::GrainState& s, double lx_m, double ly_m, double g_m_s2,
                             std::span<const std::size_t> select = {});
// Σ_i Σ_k q_ik R_d,i a_ik (C m), with rd_m per grain.
dem::Vec3 permanent_polarisation_Cm(const dem::GrainState& s, std::span<const double> rd_m);
// Indices of the grains whose centre lies in slices [k0, k1] of width slice_m.
std::vector<std::size_t> grains_in_slices(const dem::GrainState& s, double slice_m, std::size_t k0,
                                          std::size_t k1);

}  // namespace selfcharge::analysis
