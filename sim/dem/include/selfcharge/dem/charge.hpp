#pragma once
// The charge model around the mechanics (paper Eq. 1–2 and Methods;
// docs/design.md §6): charge domains, the initial charges after settling, and
// neutralisation at first touch. The fields and forces are electrostatics.hpp.
//
// How a run driver uses it:
//
//   Simulation sim(cfg);
//   Charging ch = install_charging(sim);       // ForceTerm + ContactHook, owned by sim
//   ... settle (no kicks) ...
//   assign_initial_charges(sim);               // paper: uniform in ±0.01 pC, then reinitialise
//   ... kick and step; read ch.electrostatics->measured_rel_force_error(),
//       ch.neutralisation->first_touches(), ->retouches() ...
//   checkpoint: ChargingCheckpoint c = export_charging(ch);  (plain vectors)
//   resume:     install_charging(sim2); import_charging(ch2, c); then
//               Simulation::restore() as for the mechanics.
//
// Domains: six point charges per grain at ±R_d along the body axes, in the
// order +x −x +y −y +z −z, rotating with the grain (GrainState::charges_C).
#include <cstdint>
#include <span>
#include <vector>

#include "selfcharge/dem/config.hpp"
#include "selfcharge/dem/electrostatics.hpp"
#include "selfcharge/dem/simulation.hpp"

namespace selfcharge::dem {

// Body-frame unit axis of domain k (0..5 = +x −x +y −y +z −z).
Vec3 domain_axis_body(int k);
// The domain on the opposite side of the same grain (+x <-> −x, ...).
constexpr int opposite_domain(int k) { return k ^ 1; }
// The domain of a grain with orientation q whose space-frame axis is closest
// to the unit direction `dir` (largest a_k · dir; ties to the lower index).
int nearest_domain(const Quat& q, const Vec3& dir);

// R_d per grain for charging.domain_radius (DomainRadius). Throws InputError
// naming charging.domain_radius when a grain is not larger than its R_d.
std::vector<double> domain_radii_m(const GrainState& s, const ChargingOptions& o,
                                   double radius_mean_m);

// Paper Methods: "We then add charges uniformly distributed on [−10⁻², 10⁻²]
// pC to all six domains of all grains": q_ik = (2u − 1) a, a =
// charging.initial_charge_pC, u = uniform_random(seed, 7, i, k) (counter-based:
// independent of threads and call order). Replaces the charges.
void assign_initial_charges(GrainState& s, const ChargingOptions& o, std::uint64_t seed);
// The same on a simulation (its config and run seed), then reinitialise() so
// the forces see the charges. What the run driver calls when settling ends.
void assign_initial_charges(Simulation& sim);

// One neutralisation (docs/design.md §6, paper Eq. 2 with induced charges): domain
// k of grain i touches domain l of grain j. With δ = p·a/(2R_d) the induced
// charges and Q = q + δ,
//   Δ = (η/2)(Q_l − Q_k);  q_k += Δ;  q_l −= Δ;
// and the induced share s = (η/2)(δ_l − δ_k) balanced on the opposing domains:
//   q_opp(k) −= s;  q_opp(l) += s,
// so grain i's net charge changes by (η/2)(q_l − q_k), j's by the negative,
// total charge is conserved to round-off, and η = 0 changes nothing.
// Returns Δ.
struct DomainTouch {
  std::uint32_t i, j;
  int k, l;
  double delta_k_C = 0, delta_l_C = 0;  // induced charges δ on the touching domains
};
double neutralise(GrainState& s, const DomainTouch& t, double eta);

// State of the first-touch rule and the counters, as plain data for the
// checkpoint: the pairs that touched and have not yet separated far enough
// (sorted by (i, j)), with the last step they touched.
struct NeutralisationState {
  std::vector<std::int64_t> pair_i, pair_j;
  std::vector<std::uint64_t> last_touch_step;
  std::int64_t first_touches = 0;  // neutralisation events (grain pairs)
  std::int64_t retouches = 0;      // geometric touches of a pair not yet separated
  std::int64_t wall_touches = 0;   // grain–wall first touches (no neutralisation)
};

// The ContactHook of the paper's neutralisation "at the moment when two grains
// first touch". Every step it first re-arms pairs that have separated
// (charging.first_touch), then takes the step's geometric touches: a touch of
// an armed pair neutralises, one of a disarmed pair counts as a re-touch.
// Several first touches in one step are applied one after another in a
// seeded random order (key uniform_random(seed, 11, step, i·N + j)), so a
// grain touching two neighbours sees the first transfer before the second.
// Wall contacts do not neutralise: the paper neutralises pairs of grains and
// models no charge on the plate; they are counted.
// Induced charges use the dipoles of the electrostatics term's last
// evaluation (the previous step's positions: one step, ~3 µs, stale).
class NeutralisationHook : public ContactHook {
 public:
  // mean_diameter_m: D̄, the unit of the kEncounter rule's gap.
  NeutralisationHook(const DemConfig& cfg, std::vector<double> rd_m, double dt_s,
                     const ElectrostaticsTerm* induced, double mean_diameter_m);
  void on_first_touch(std::span<const ContactEvent> events, GrainState& state,
                      std::uint64_t step) override;
  std::int64_t first_touches() const { return st_.first_touches; }
  std::int64_t retouches() const { return st_.retouches; }
  std::int64_t wall_touches() const { return st_.wall_touches; }
  NeutralisationState export_state() const { return st_; }
  void import_state(const NeutralisationState& st);

 private:
  void rearm(const GrainState& s, std::uint64_t step);
  bool disarmed(std::uint32_t i, std::uint32_t j, std::size_t& at) const;
  ChargingOptions opt_;
  double mean_diameter_m_;
  double lx_, ly_, dt_;
  std::uint64_t seed_;
  std::vector<double> rd_m_;
  const ElectrostaticsTerm* induced_;
  NeutralisationState st_;
};

// Non-owning handles to what install_charging() added to a simulation.
struct Charging {
  ElectrostaticsTerm* electrostatics = nullptr;
  NeutralisationHook* neutralisation = nullptr;
};
// Adds the electrostatics ForceTerm and the neutralisation ContactHook built
// from sim.config() (charging, electrostatics). Costs nothing measurable while
// no grain carries charge.
Charging install_charging(Simulation& sim);

// Everything a bit-identical resume of the charge model needs besides
// GrainState::charges_C (which the mechanics checkpoint already carries).
struct ChargingCheckpoint {
  ElectrostaticsState electrostatics;
  NeutralisationState neutralisation;
};
ChargingCheckpoint export_charging(const Charging& c);
void import_charging(const Charging& c, const ChargingCheckpoint& cp);

// Observables. q̄ = (1/N) Σ_i |Σ_k q_ik| (paper), total charge Σ q.
double mean_abs_grain_charge_C(const GrainState& s);
double total_charge_C(const GrainState& s);

}  // namespace selfcharge::dem
