#pragma once
// Scenes for the DEM tests: explicit grains, no gravity/wall/kicks unless asked.
#include "selfcharge/dem/config.hpp"
#include "selfcharge/dem/simulation.hpp"

namespace selfcharge::dem::testing {

inline GrainSpec Grain(Vec3 x, Vec3 v, double r = 0.00075) {
  GrainSpec g;
  g.position_m = x;
  g.velocity_m_s = v;
  g.radius_m = r;
  return g;
}

inline DemConfig Scene(std::vector<GrainSpec> grains, double box_m = 0.012) {
  DemConfig c;
  c.grains = std::move(grains);
  c.box.reading = BoxReading::kExplicit;
  c.box.lx_m = c.box.ly_m = box_m;
  c.box.bottom_wall = false;
  c.run.settle = false;
  c.run.kick = false;
  c.run.gravity_m_s2 = {0, 0, 0};
  return c;
}

// Grain 1 sent at grain 0 (both at y = z = 4 mm, grain 0 at x0, grain 1 a
// surface gap `gap` to its +x side, moving at -speed along x) until they
// have touched and parted again, at most max_steps steps each way.
inline void approach_pair(Simulation& sim, double x0, double r, double gap, double speed, int max_steps) {
  auto& s = sim.mutable_state();
  s.position_m[0] = {x0, 0.004, 0.004};
  s.position_m[1] = {x0 + 2 * r + gap, 0.004, 0.004};
  s.velocity_m_s[0] = {0, 0, 0};
  s.velocity_m_s[1] = {-speed, 0, 0};
  sim.reinitialise();
  for (int k = 0; k < max_steps && sim.contacts().empty(); ++k) sim.step_forward();
  for (int k = 0; k < max_steps && !sim.contacts().empty(); ++k) sim.step_forward();
}

}  // namespace selfcharge::dem::testing
