// Charging observables of a DEM state (charge_observables.hpp).
#include "selfcharge/analysis/charge_observables.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "selfcharge/core/constants.hpp"

namespace selfcharge::analysis {

using dem::GrainState;
using dem::Vec3;

double net_charge_C(const std::array<double, 6>& q) {
  return ((q[0] + q[1]) + (q[2] + q[3])) + (q[4] + q[5]);
}

double mean_abs_charge_C(const GrainState& s) {
  if (s.size() == 0) return 0.0;
  double sum = 0;
  for (const auto& q : s.charges_C) sum += std::fabs(net_charge_C(q));
  return sum / static_cast<double>(s.size());
}

std::vector<double> charge_by_height_C(const GrainState& s, double slice_m, std::size_t n) {
  std::vector<double> out(n, 0.0);
  if (n == 0) return out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double z = std::max(0.0, s.position_m[i].z);
    const auto k = std::min(n - 1, static_cast<std::size_t>(z / slice_m));
    out[k] += std::fabs(net_charge_C(s.charges_C[i]));
  }
  return out;
}

namespace {
double wrap(double d, double l) {
  if (l <= 0) return d;
  return d - l * std::round(d / l);
}
}  // namespace

std::vector<double> nearest_distances_m(const GrainState& s, double lx, double ly) {
  const std::size_t n = s.size();
  std::vector<double> out(n, std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < n; ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const Vec3 d = s.position_m[j] - s.position_m[i];
      const double dx = wrap(d.x, lx), dy = wrap(d.y, ly);
      best = std::min(best, dx * dx + dy * dy + d.z * d.z);
    }
    out[i] = std::sqrt(best);
  }
  return out;
}

double mean_nearest_distance_m(const GrainState& s, double lx, double ly,
                               std::span<const std::size_t> select) {
  const std::size_t n = s.size();
  if (n < 2) return std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> r = nearest_distances_m(s, lx, ly);
  double sum = 0;
  std::size_t count = 0;
  if (select.empty()) {
    for (double v : r) sum += v;
    count = n;
  } else {
    for (std::size_t i : select) sum += r[i];
    count = select.size();
  }
  return sum / static_cast<double>(count);
}

double coulomb_gravity_ratio(const GrainState& s, double lx, double ly, double g,
                             std::span<const std::size_t> select) {
  std::vector<std::size_t> all;
  if (select.empty()) {
    all.resize(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) all[i] = i;
    select = all;
  }
  if (select.empty() || !(g > 0)) return std::numeric_limits<double>::quiet_NaN();
  double q = 0, m = 0;
  for (std::size_t i : select) {
    q += std::fabs(net_charge_C(s.charges_C[i]));
    m += s.mass_kg[i];
  }
  q /= static_cast<double>(select.size());
  m /= static_cast<double>(select.size());
  const double r = mean_nearest_distance_m(s, lx, ly, select);
  return coulomb_gravity_ratio(q, r, m, g);
}

double coulomb_gravity_ratio(double q, double r, double m, double g) {
  return constants::coulomb_k_Nm2_C2 * q * q / (r * r * m * g);
}

Vec3 permanent_polarisation_Cm(const GrainState& s, std::span<const double> rd_m) {
  // Body axes +x −x +y −y +z −z rotated to space: domain k sits at
  // x_i + R_d R(q_i) e_k, so its dipole contribution is q_ik R_d R e_k.
  Vec3 p{};
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto& c = s.charges_C[i];
    const Vec3 body{c[0] - c[1], c[2] - c[3], c[4] - c[5]};
    p += rd_m[i] * dem::rotate(s.orientation[i], body);
  }
  return p;
}

std::vector<std::size_t> grains_in_slices(const GrainState& s, double slice_m, std::size_t k0,
                                          std::size_t k1) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto k = static_cast<std::size_t>(std::max(0.0, s.position_m[i].z) / slice_m);
    if (k >= k0 && k <= k1) out.push_back(i);
  }
  return out;
}

}  // namespace selfcharge::analysis
