#pragma once
// Scenes for the DEM tests: explicit grains, no gravity/wall/kicks unless asked.
#include "selfcharge/dem/config.hpp"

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

}  // namespace selfcharge::dem::testing
