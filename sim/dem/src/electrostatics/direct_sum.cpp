// The direct sum (evaluate_direct), the model's constants from the config,
// and the force error measure.
#include "direct_sum.hpp"

#include <cmath>

#include "selfcharge/dem/charge.hpp"

namespace selfcharge::dem::es {

void add_dipole_forces(const std::vector<Sym3>& g0, const std::vector<std::vector<Sym3>>& gm,
                       const Induction& ind, std::vector<Vec3>& f) {
  const std::size_t n = f.size();
  const int nit = static_cast<int>(gm.size());
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 fi = mul(g0[i], ind.total[i]);
    for (int b = 0; b < nit; ++b) {
      Vec3 partial{};
      for (int a = 0; a <= nit - 1 - b; ++a) partial += ind.inc[static_cast<std::size_t>(a)][i];
      fi += mul(gm[static_cast<std::size_t>(b)][i], partial);
    }
    f[i] += fi;
  }
}

bool polarisable(const ElectrostaticsModel& m) {
  for (double a : m.alpha)
    if (a > 0) return true;
  return false;
}

}  // namespace selfcharge::dem::es

namespace selfcharge::dem {

using namespace es;

// ---------------------------------------------------------------- model
ElectrostaticsModel make_electrostatics_model(const DemConfig& cfg, const GrainState& s,
                                              double radius_mean_m) {
  ElectrostaticsModel m;
  m.lx_m = cfg.box.lx_m;
  m.ly_m = cfg.box.ly_m;
  m.rd_m = domain_radii_m(s, cfg.charging, radius_mean_m);
  m.alpha.resize(s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
    m.alpha[i] = cfg.charging.chi_e * m.rd_m[i] * m.rd_m[i] * m.rd_m[i] / kE;
  m.softening_m = cfg.charging.softening_rel * radius_mean_m;
  m.dipole_iterations = cfg.charging.dipole_iterations;
  return m;
}

double rms_relative_error(std::span<const Vec3> f, std::span<const Vec3> f_ref) {
  double num2 = 0, den2 = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const Vec3 d = f[i] - f_ref[i];
    num2 += dot(d, d);
    den2 += dot(f_ref[i], f_ref[i]);
  }
  return den2 > 0 ? std::sqrt(num2 / den2) : 0.0;
}

ElectrostaticsResult evaluate_direct(const GrainState& s, const ElectrostaticsModel& m) {
  const std::size_t n = s.size();
  ElectrostaticsResult r;
  r.force_N.assign(n, Vec3{});
  r.torque_Nm.assign(n, Vec3{});
  r.dipole_Cm.assign(n, Vec3{});
  r.field_V_m.assign(n, Vec3{});
  if (!any_charge(s)) return r;
  const Geometry g = make_geometry(s, m);
  const double lx = m.lx_m, ly = m.ly_m;
  auto all = [&](std::size_t i, auto&& emit) { for_all_sources(g, lx, ly, i, emit); };
  std::vector<Vec3> e0;
  std::vector<Sym3> g0;
  std::vector<std::vector<Sym3>> gm;
  Induction ind;
  const bool pol = polarisable(m);
  if (pol) {
    ind = induce(g, m, all, e0, g0, gm, [](auto&, auto&) {}, [](int, auto&, auto&) {});
  } else {
    ind.total.assign(n, Vec3{});
  }
  std::vector<double> u;
  charge_forces(g, ind.total, m.softening_m * m.softening_m, all, r.force_N, r.torque_Nm, u);
  double energy = 0;
  for (double v : u) energy += v;
  if (pol) {
    add_dipole_forces(g0, gm, ind, r.force_N);
    for (std::size_t i = 0; i < n; ++i) energy -= 0.5 * dot(ind.total[i], e0[i]);
    r.field_V_m = e0;
    r.dipole_Cm = ind.total;
  }
  r.energy_J = energy;
  return r;
}

}  // namespace selfcharge::dem
