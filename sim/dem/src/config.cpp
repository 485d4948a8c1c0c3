// IsValid() of the DEM options: one line per problem, naming the TOML key.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "selfcharge/dem/config.hpp"
#include "selfcharge/core/format.hpp"

namespace selfcharge::dem {

namespace {
std::string num(double v) { return format_significant(v, 6); }
bool fail(std::string* error, const std::string& msg) {
  if (error) *error = msg;
  return false;
}
bool positive(double v) { return std::isfinite(v) && v > 0; }
}  // namespace

const char* to_string(BoxReading r) {
  switch (r) {
    case BoxReading::kDiameters: return "diameters";
    case BoxReading::kRadiiLiteral: return "radii_literal";
    case BoxReading::kExplicit: return "explicit";
  }
  return "?";
}

const char* to_string(KickMode m) {
  switch (m) {
    case KickMode::kSetOnTouch: return "set_on_touch";
    case KickMode::kMaxOnRelease: return "max_on_release";
    case KickMode::kAdditive: return "additive";
    case KickMode::kQuadrature: return "quadrature";
    case KickMode::kQuadratureLasting: return "quadrature_lasting";
  }
  return "?";
}

bool kick_mode_from_string(std::string_view s, KickMode& m) {
  for (KickMode k : {KickMode::kSetOnTouch, KickMode::kMaxOnRelease, KickMode::kAdditive, KickMode::kQuadrature,
                     KickMode::kQuadratureLasting})
    if (s == to_string(k)) {
      m = k;
      return true;
    }
  return false;
}

const char* to_string(KickRestitution r) {
  switch (r) {
    case KickRestitution::kContact: return "contact";
    case KickRestitution::kWaltonBraun: return "walton_braun";
  }
  return "?";
}

bool BoxOptions::IsValid(std::string* error) const {
  if (!positive(lx_m)) return fail(error, "[box] lx_m must be > 0 (got " + num(lx_m) + ")");
  if (!positive(ly_m)) return fail(error, "[box] ly_m must be > 0 (got " + num(ly_m) + ")");
  return true;
}

bool BedOptions::IsValid(std::string* error) const {
  if (grains < 1) return fail(error, "[bed] grains must be >= 1 (got " + std::to_string(grains) + ")");
  if (!positive(radius_mean_m))
    return fail(error, "[bed] radius_mean_m must be > 0 (got " + num(radius_mean_m) + ")");
  if (!(std::isfinite(radius_sd_rel) && radius_sd_rel >= 0 && radius_sd_rel <= 0.5))
    return fail(error, "[bed] radius_sd_rel must be in [0, 0.5] (got " + num(radius_sd_rel) + ")");
  if (!positive(density_kg_m3))
    return fail(error, "[bed] density_kg_m3 must be > 0 (got " + num(density_kg_m3) + ")");
  if (!(std::isfinite(lattice_spacing_rel) && lattice_spacing_rel >= 1.0))
    return fail(error, "[bed] lattice_spacing_rel must be >= 1 (got " + num(lattice_spacing_rel) + ")");
  return true;
}

double ContactOptions::restitution() const { return std::sqrt(k_load_N_m / k_unload_N_m); }

bool ContactOptions::IsValid(std::string* error) const {
  if (!positive(k_load_N_m))
    return fail(error, "[contact] k_load_N_m must be > 0 (got " + num(k_load_N_m) + ")");
  if (!positive(k_unload_N_m))
    return fail(error, "[contact] k_unload_N_m must be > 0 (got " + num(k_unload_N_m) + ")");
  if (k_load_N_m > k_unload_N_m)
    return fail(error, "[contact] k_load_N_m = " + num(k_load_N_m) + " > k_unload_N_m = " +
                           num(k_unload_N_m) + " implies restitution sqrt(k_l/k_u) = " +
                           num(restitution()) + " > 1 (energy gain); need k_load_N_m <= k_unload_N_m");
  if (!(std::isfinite(friction) && friction >= 0))
    return fail(error, "[contact] friction must be >= 0 (got " + num(friction) + ")");
  if (!positive(kt_over_kl))
    return fail(error, "[contact] kt_over_kl must be > 0 (got " + num(kt_over_kl) + ")");
  if (!(std::isfinite(tangential_damping_ratio) && tangential_damping_ratio >= 0 &&
        tangential_damping_ratio <= 1))
    return fail(error, "[contact] tangential_damping_ratio must be in [0, 1] (got " +
                           num(tangential_damping_ratio) + ")");
  return true;
}

bool RunOptions::IsValid(std::string* error) const {
  if (!(std::isfinite(t_end_s) && t_end_s >= 0))
    return fail(error, "[run] t_end_s must be >= 0 (got " + num(t_end_s) + ")");
  if (!(std::isfinite(gravity_m_s2.x) && std::isfinite(gravity_m_s2.y) &&
        std::isfinite(gravity_m_s2.z)))
    return fail(error, "[run] gravity_m_s2 must be finite");
  if (gravity_m_s2.x != 0.0 || gravity_m_s2.y != 0.0)
    return fail(error, "[run] gravity_m_s2 must point along z (the bottom wall is horizontal)");
  if (!(std::isfinite(dt_s) && dt_s >= 0))
    return fail(error, "[run] dt_s must be >= 0 (0: automatic; got " + num(dt_s) + ")");
  if (min_steps_per_collision < 1)
    return fail(error, "[run] min_steps_per_collision must be >= 1");
  if (!(std::isfinite(settle_max_s) && settle_max_s >= 0))
    return fail(error, "[run] settle_max_s must be >= 0 (got " + num(settle_max_s) + ")");
  if (!(std::isfinite(settle_speed_ratio) && settle_speed_ratio >= 0))
    return fail(error, "[run] settle_speed_ratio must be >= 0");
  if (!positive(settle_check_interval_s))
    return fail(error, "[run] settle_check_interval_s must be > 0");
  if (!(std::isfinite(settle_damping_per_s) && settle_damping_per_s >= 0))
    return fail(error, "[run] settle_damping_per_s must be >= 0 (0: off; got " + num(settle_damping_per_s) + ")");
  if (!(std::isfinite(kick_factor) && kick_factor >= 0))
    return fail(error, "[run] kick_factor must be >= 0 (got " + num(kick_factor) + ")");
  if (!(std::isfinite(kick_speed_m_s) && kick_speed_m_s >= 0))
    return fail(error, "[run] kick_speed_m_s must be >= 0 (got " + num(kick_speed_m_s) + ")");
  if (!(std::isfinite(overlap_guard_rel) && overlap_guard_rel > 0 && overlap_guard_rel < 1))
    return fail(error, "[run] overlap_guard_rel must be in (0, 1) (got " + num(overlap_guard_rel) + ")");
  if (!(std::isfinite(stop_rate_rel) && stop_rate_rel > 0))
    return fail(error, "[run] stop_rate_rel must be > 0 (got " + num(stop_rate_rel) + ")");
  if (!(std::isfinite(stop_flat_s) && stop_flat_s > 0))
    return fail(error, "[run] stop_flat_s must be > 0 (got " + num(stop_flat_s) + ")");
  if (!(std::isfinite(stop_flat_decades) && stop_flat_decades > 0))
    return fail(error, "[run] stop_flat_decades must be > 0 (got " + num(stop_flat_decades) + ")");
  if (!(std::isfinite(stop_decay_decades) && stop_decay_decades > 0))
    return fail(error, "[run] stop_decay_decades must be > 0 (got " + num(stop_decay_decades) + ")");
  if (!(std::isfinite(stop_check_interval_s) && stop_check_interval_s > 0))
    return fail(error, "[run] stop_check_interval_s must be > 0 (got " + num(stop_check_interval_s) + ")");
  return true;
}

bool NeighbourOptions::IsValid(std::string* error) const {
  if (!positive(skin_rel)) return fail(error, "[neighbour] skin_rel must be > 0 (got " + num(skin_rel) + ")");
  return true;
}

bool OutputOptions::IsValid(std::string* error) const {
  if (!positive(sample_interval_s)) return fail(error, "[output] sample_interval_s must be > 0");
  if (!positive(snapshot_interval_s)) return fail(error, "[output] snapshot_interval_s must be > 0");
  if (!positive(checkpoint_interval_s)) return fail(error, "[output] checkpoint_interval_s must be > 0");
  return true;
}

bool ExecutionOptions::IsValid(std::string* error) const {
  if (parallel_min_grains < 0) return fail(error, "[execution] parallel_min_grains must be >= 0");
  return true;
}

const char* to_string(DomainRadius r) {
  switch (r) {
    case DomainRadius::kMeanTruncated: return "mean_truncated";
    case DomainRadius::kScaledPerGrain: return "scaled_per_grain";
  }
  return "?";
}

const char* to_string(StopWhen s) {
  switch (s) {
    case StopWhen::kEnd: return "t_end";
    case StopWhen::kRateKnown: return "rate_known";
  }
  return "?";
}

const char* to_string(FirstTouchRule r) {
  switch (r) {
    case FirstTouchRule::kGap: return "gap";
    case FirstTouchRule::kTimeApart: return "time_apart";
    case FirstTouchRule::kEncounter: return "encounter";
  }
  return "?";
}

const char* to_string(ElectrostaticsMethod m) {
  switch (m) {
    case ElectrostaticsMethod::kAuto: return "auto";
    case ElectrostaticsMethod::kDirect: return "direct";
    case ElectrostaticsMethod::kNearFar: return "near_far";
  }
  return "?";
}

bool ChargingOptions::IsValid(std::string* error) const {
  if (!(std::isfinite(chi_e) && chi_e >= 0 && chi_e <= 1))
    return fail(error, "charging.chi_e must be in [0, 1] (got " + num(chi_e) + ")");
  if (!(std::isfinite(eta) && eta >= 0 && eta <= 1))
    return fail(error, "charging.eta must be in [0, 1] (got " + num(eta) + ")");
  if (!(std::isfinite(initial_charge_pC) && initial_charge_pC >= 0))
    return fail(error, "charging.initial_charge_pC must be >= 0 (got " + num(initial_charge_pC) + ")");
  if (!(std::isfinite(domain_radius_rel) && domain_radius_rel > 0 && domain_radius_rel < 1))
    return fail(error, "charging.domain_radius_rel must be in (0, 1) (got " + num(domain_radius_rel) + ")");
  if (domain_radius == DomainRadius::kMeanTruncated &&
      !(std::isfinite(radius_min_rel) && radius_min_rel > domain_radius_rel && radius_min_rel < 1))
    return fail(error, "charging.radius_min_rel must be in (charging.domain_radius_rel, 1) = (" +
                           num(domain_radius_rel) + ", 1) (got " + num(radius_min_rel) + ")");
  if (!(std::isfinite(softening_rel) && softening_rel >= 0 && softening_rel < 0.5))
    return fail(error, "charging.softening_rel must be in [0, 0.5) (got " + num(softening_rel) + ")");
  if (dipole_iterations < 0 || dipole_iterations > 8)
    return fail(error, "charging.dipole_iterations must be in [0, 8] (got " +
                           std::to_string(dipole_iterations) + ")");
  if (!(std::isfinite(separation_gap_rel) && separation_gap_rel >= 0))
    return fail(error, "charging.separation_gap_rel must be >= 0 (got " + num(separation_gap_rel) + ")");
  if (!(std::isfinite(separation_time_s) && separation_time_s >= 0))
    return fail(error, "charging.separation_time_s must be >= 0 (got " + num(separation_time_s) + ")");
  if (!(std::isfinite(encounter_gap_D) && encounter_gap_D > 0))
    return fail(error, "charging.encounter_gap_D must be > 0 (got " + num(encounter_gap_D) + ")");
  return true;
}

bool ElectrostaticsOptions::IsValid(std::string* error) const {
  if (direct_max_grains < 0)
    return fail(error, "electrostatics.direct_max_grains must be >= 0");
  if (!(std::isfinite(tolerance) && tolerance > 0 && tolerance < 1))
    return fail(error, "electrostatics.tolerance must be in (0, 1) (got " + num(tolerance) + ")");
  if (!(std::isfinite(near_cutoff_rel) && near_cutoff_rel >= 1))
    return fail(error, "electrostatics.near_cutoff_rel must be >= 1 (got " + num(near_cutoff_rel) + ")");
  if (far_interval_steps < 1 || max_far_interval_steps < far_interval_steps)
    return fail(error, "electrostatics.far_interval_steps must be >= 1 and <= "
                       "electrostatics.max_far_interval_steps");
  if (near_interval_steps < 1)
    return fail(error, "electrostatics.near_interval_steps must be >= 1");
  if (!positive(error_check_interval_s))
    return fail(error, "electrostatics.error_check_interval_s must be > 0");
  if (!(std::isfinite(error_check_charge_factor) && error_check_charge_factor >= 0))
    return fail(error, "electrostatics.error_check_charge_factor must be >= 0 (got " +
                           num(error_check_charge_factor) + ")");
  if (!(std::isfinite(near_inner_rel) && near_inner_rel >= 0 && near_inner_rel <= near_cutoff_rel))
    return fail(error, "electrostatics.near_inner_rel must be in [0, near_cutoff_rel] (got " + num(near_inner_rel) +
                           ")");
  if (!(std::isfinite(far_widen_rel) && far_widen_rel > 0 && far_widen_rel <= 1))
    return fail(error, "electrostatics.far_widen_rel must be in (0, 1] (got " + num(far_widen_rel) + ")");
  if (near_rate && near_extrapolate)
    return fail(error, "electrostatics.near_rate and electrostatics.near_extrapolate exclude each other "
                       "(set near_rate = false to extrapolate)");
  if (near_rate && near_inner_rel > 0)
    return fail(error, "electrostatics.near_rate needs electrostatics.near_inner_rel = 0 (got " +
                           num(near_inner_rel) + "; set near_rate = false to use the inner zone)");
  if (!(std::isfinite(dipole_follow_rel) && dipole_follow_rel >= 0))
    return fail(error, "electrostatics.dipole_follow_rel must be >= 0 (got " + num(dipole_follow_rel) + ")");
  if (error_check_refreshes_when_tightened < 1)
    return fail(error, "electrostatics.error_check_refreshes_when_tightened must be >= 1");
  if (!positive(far_max_displacement_rel))
    return fail(error, "electrostatics.far_max_displacement_rel must be > 0 (got " +
                           num(far_max_displacement_rel) + ")");
  if (!positive(far_cell_rel))
    return fail(error, "electrostatics.far_cell_rel must be > 0 (got " + num(far_cell_rel) + ")");
  if (!(std::isfinite(far_theta) && far_theta > 0 && far_theta <= 1))
    return fail(error, "electrostatics.far_theta must be in (0, 1] (got " + num(far_theta) + ")");
  if (!(std::isfinite(far_rate_theta_rel) && far_rate_theta_rel > 0 && far_rate_theta_rel <= 10))
    return fail(error, "electrostatics.far_rate_theta_rel must be in (0, 10] (got " + num(far_rate_theta_rel) + ")");
  if (!(std::isfinite(far_dipole_theta_rel) && far_dipole_theta_rel > 0 && far_dipole_theta_rel <= 10))
    return fail(error,
                "electrostatics.far_dipole_theta_rel must be in (0, 10] (got " + num(far_dipole_theta_rel) + ")");
  return true;
}

namespace {
// An explicit scene whose grains overlap the wall or each other by more than
// the run's own overlap guard would stop at its first step with a runtime
// error; it is bad input, told before anything runs. Pairs are compared
// directly (not through the periodic images), and only for scenes of up to
// 5000 grains (the pair loop is quadratic).
bool explicit_scene_fits(const DemConfig& c, std::string* error) {
  const double guard = c.run.overlap_guard_rel;
  auto at = [](std::size_t i) { return "[[grain]] #" + std::to_string(i + 1); };
  for (std::size_t i = 0; i < c.grains.size(); ++i) {
    const GrainSpec& g = c.grains[i];
    if (c.box.bottom_wall && g.radius_m - g.position_m.z > guard * g.radius_m)
      return fail(error, at(i) + " reaches below the bottom wall (position_m z = " + num(g.position_m.z) +
                             ", radius_m = " + num(g.radius_m) + "); raise it to z >= radius_m");
  }
  if (c.grains.size() > 5000) return true;
  for (std::size_t i = 0; i < c.grains.size(); ++i)
    for (std::size_t j = i + 1; j < c.grains.size(); ++j) {
      const GrainSpec &a = c.grains[i], &b = c.grains[j];
      const double dx = a.position_m.x - b.position_m.x, dy = a.position_m.y - b.position_m.y,
                   dz = a.position_m.z - b.position_m.z;
      const double overlap = a.radius_m + b.radius_m - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (overlap > guard * std::min(a.radius_m, b.radius_m))
        return fail(error, at(i) + " and " + at(j) + " overlap by " + num(overlap) +
                               " m at the start; move them apart (centres at least radius_m + radius_m)");
    }
  return true;
}
}  // namespace

bool DemConfig::IsValid(std::string* error) const {
  if (!box.IsValid(error) || !bed.IsValid(error) || !contact.IsValid(error) ||
      !run.IsValid(error) || !neighbour.IsValid(error) || !output.IsValid(error) ||
      !charging.IsValid(error) || !electrostatics.IsValid(error) || !execution.IsValid(error))
    return false;
  for (std::size_t i = 0; i < grains.size(); ++i) {
    const GrainSpec& g = grains[i];
    const std::string where = "[[grain]] #" + std::to_string(i + 1);
    if (!positive(g.radius_m))
      return fail(error, where + " radius_m must be > 0 (got " + num(g.radius_m) + ")");
    for (double v : {g.position_m.x, g.position_m.y, g.position_m.z, g.velocity_m_s.x,
                     g.velocity_m_s.y, g.velocity_m_s.z, g.angular_velocity_rad_s.x,
                     g.angular_velocity_rad_s.y, g.angular_velocity_rad_s.z})
      if (!std::isfinite(v)) return fail(error, where + " has a non-finite position or velocity");
    for (double q : g.charges_pC)
      if (!std::isfinite(q)) return fail(error, where + " charges_pC must be finite");
  }
  return explicit_scene_fits(*this, error);
}

}  // namespace selfcharge::dem
