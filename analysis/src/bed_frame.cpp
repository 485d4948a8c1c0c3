// Observables of one DEM frame (bed_frame.hpp).
#include "selfcharge/analysis/bed_frame.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "selfcharge/analysis/charge_observables.hpp"

namespace selfcharge::analysis {

using dem::GrainState;
using dem::Vec3;

namespace {
constexpr double kDenseFraction = 0.3;  // "dense part": solid fraction >= 0.3 (about half a random packing)
double nan() { return std::numeric_limits<double>::quiet_NaN(); }
}  // namespace

std::size_t observable_slices(const dem::DemConfig& cfg) {
  (void)cfg;
  return 40;  // 40 D̄: the paper's charged layers sit at 14–16 D̄; the literal box's column is ~35 D̄
}

FrameObservables frame_observables(const dem::DemRun& run, std::size_t slices) {
  const dem::Simulation& sim = run.sim();
  const GrainState& s = sim.state();
  const dem::DemConfig& c = sim.config();
  const std::size_t n = s.size();
  const double D = 2 * sim.radius_mean_m(), lx = c.box.lx_m, ly = c.box.ly_m;
  FrameObservables f;
  f.t_s = sim.time_s();
  f.phase = run.phase() == dem::Phase::kSettling ? 0 : 1;
  for (auto* v : {&f.abs_q_C, &f.grains, &f.mass_kg, &f.nearest_m, &f.solid_fraction,
                  &f.temperature_m2_s2, &f.contacts})
    v->assign(slices, 0.0);
  std::vector<Vec3> vsum(slices);
  std::vector<double> v2sum(slices, 0.0);
  auto slice_of = [&](double z) {
    return std::min(slices - 1, static_cast<std::size_t>(std::max(0.0, z) / D));
  };
  std::vector<double> tops(n);
  const std::vector<double> nearest = nearest_distances_m(s, lx, ly);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = slice_of(s.position_m[i].z);
    f.abs_q_C[k] += std::fabs(net_charge_C(s.charges_C[i]));
    f.grains[k] += 1;
    f.mass_kg[k] += s.mass_kg[i];
    vsum[k] += s.velocity_m_s[i];
    v2sum[k] += dot(s.velocity_m_s[i], s.velocity_m_s[i]);
    tops[i] = s.position_m[i].z + s.radius_m[i];
    if (n > 1) f.nearest_m[k] += nearest[i];
  }
  for (std::size_t k = 0; k < slices; ++k) {
    const double m = f.grains[k];
    if (m > 0) {
      const Vec3 mean = vsum[k] * (1.0 / m);
      f.temperature_m2_s2[k] = std::max(0.0, (v2sum[k] / m - dot(mean, mean)) / 3.0);
    }
    f.solid_fraction[k] = dem::packing_fraction(s, lx, ly, static_cast<double>(k) * D, static_cast<double>(k + 1) * D);
  }
  for (const auto& pc : sim.contacts()) {
    if (pc.j == dem::kWall) continue;
    f.contacts[slice_of(0.5 * (s.position_m[pc.i].z + s.position_m[pc.j].z))] += 1;
  }
  if (n > 0) {
    std::sort(tops.begin(), tops.end());
    f.p99_top_m = tops[std::min(n - 1, static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(n))) - 1)];
  }
  std::size_t k = 0;
  while (k < slices && f.solid_fraction[k] >= kDenseFraction) ++k;
  f.dense_top_m = static_cast<double>(k) * D;
  f.q_bar_C = mean_abs_charge_C(s);
  const auto p = grain_polarisation_Cm(run);
  Vec3 tot{};
  for (std::size_t i = 0; i < n; ++i) tot += Vec3{p[3 * i], p[3 * i + 1], p[3 * i + 2]};
  f.polarisation_Cm = norm(tot);
  return f;
}

std::vector<double> grain_polarisation_Cm(const dem::DemRun& run) {
  const GrainState& s = run.sim().state();
  const std::size_t n = s.size();
  std::vector<double> out(3 * n, 0.0);
  if (!run.charging_on()) return out;
  const auto& model = run.charging().electrostatics->model();
  const auto& induced = run.charging().electrostatics->induced_dipoles_Cm();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& c = s.charges_C[i];
    Vec3 p = model.rd_m[i] * dem::rotate(s.orientation[i], Vec3{c[0] - c[1], c[2] - c[3], c[4] - c[5]});
    if (i < induced.size()) p += induced[i];
    out[3 * i] = p.x;
    out[3 * i + 1] = p.y;
    out[3 * i + 2] = p.z;
  }
  return out;
}

double layers_coulomb_gravity_ratio(const FrameObservables& f, std::size_t lo, std::size_t hi, double g) {
  double q = 0, m = 0, r = 0, cnt = 0;
  for (std::size_t k = lo; k <= hi; ++k) {
    q += f.abs_q_C[k];
    m += f.mass_kg[k];
    r += f.nearest_m[k];
    cnt += f.grains[k];
  }
  if (!(cnt > 0) || !(g > 0)) return nan();
  q /= cnt;
  m /= cnt;
  r /= cnt;
  return coulomb_gravity_ratio(q, r, m, g);
}

}  // namespace selfcharge::analysis
