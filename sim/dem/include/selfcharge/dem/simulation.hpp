#pragma once
// The DEM of the paper's Methods: polydisperse spheres with orientation,
// Walton–Braun + Cundall–Strack contacts, periodic x/y, bottom wall with kicks,
// gravity, velocity Verlet. See docs/dem.md and ARCHITECTURE notes there.
//
// Data: GrainState (structure of arrays, input order = index order, never
// reordered). Execution: Simulation::step_forward() = half kick, drift, neighbour
// update, forces (contacts, then every ForceTerm), half kick, wall kick.
// Adding a force: derive from ForceTerm and add_force_term() it; adding what
// happens at first touch (charge neutralisation, charge.hpp): ContactHook.
//
// Purity: a force evaluation is a function of (state, committed contact
// history, the force terms' committed caches) only. Contact history advances
// once per step, in step_forward()'s commit stage; reinitialise(),
// add_force_term() and restore() re-evaluate without advancing anything, so a
// run continues bit-identically after any of them (docs/design.md §6).
//
// Order inside step_forward(): half kick, drift, neighbour update, contact
// forces (committing history and collecting first touches), ContactHook with
// the step's first touches (it may change charges), every ForceTerm (seeing
// the charges after the hook), half kick, wall kick.
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "selfcharge/dem/config.hpp"
#include "selfcharge/dem/contact.hpp"
#include "selfcharge/dem/vec3.hpp"

namespace selfcharge::dem {

inline constexpr std::uint32_t kWall = 0xFFFFFFFFu;  // "j" of a grain–wall contact

struct GrainState {
  std::vector<Vec3> position_m, velocity_m_s, angular_velocity_rad_s;
  std::vector<Quat> orientation;  // body -> space
  std::vector<double> radius_m, mass_kg;
  // Six permanent charge domains at ±R_d along the body axes, in the order
  // +x −x +y −y +z −z (paper Fig. 8), rotating with the grain; the
  // neutralisation hook of charge.hpp changes them at first touches.
  std::vector<std::array<double, 6>> charges_C;
  // Forces and torques of the last evaluation (needed by the next half kick).
  std::vector<Vec3> force_N, torque_Nm;
  std::size_t size() const { return radius_m.size(); }
  void resize(std::size_t n);
};

// A contact that began in this step (first geometric touch). j == kWall for
// the bottom wall. `normal` points from i to j.
struct ContactEvent {
  std::uint32_t i, j;
  Vec3 normal;
};

// Extra forces (electrostatics.hpp): called every step after the contact
// forces, single-threaded entry, must add to force/torque deterministically
// (fixed summation order per grain) so results stay thread-count independent.
// An evaluation must be pure: calling it twice for the same state and step
// adds the same forces (a term with caches keys them on the step).
class ForceTerm {
 public:
  virtual ~ForceTerm() = default;
  virtual void add_forces(const GrainState& state, double t_s, std::span<Vec3> force_N,
                         std::span<Vec3> torque_Nm) = 0;
  // What Simulation calls; terms that cache across steps override it. The
  // default forwards to add_forces().
  virtual void add_forces_at_step(const GrainState& state, std::uint64_t step, double t_s,
                                  std::span<Vec3> force_N, std::span<Vec3> torque_Nm) {
    (void)step;
    add_forces(state, t_s, force_N, torque_Nm);
  }
  // Potential energy of this term (for energy accounting), J.
  virtual double energy(const GrainState& state) const = 0;
};

// Called once per step (every step, with an empty span when nothing touched
// first) with all geometric first touches of the step, sorted by (i, j), after
// the contact forces and before the force terms; this is where the paper's
// neutralisation at "the moment when two grains first touch" plugs in
// (charge.hpp). It may change charges; it must not move grains. It is not
// called by reinitialise(): a touch found there is raised at the next step.
class ContactHook {
 public:
  virtual ~ContactHook() = default;
  virtual void on_first_touch(std::span<const ContactEvent> events, GrainState& state,
                            std::uint64_t step) = 0;
};

// A touching pair and its history (for checkpoints and tests).
struct PairContact {
  std::uint32_t i = 0, j = 0;  // i < j, or j == kWall
  ContactHistory history;
};

struct StepStats {
  std::int64_t contacts = 0;          // touching grain–grain pairs now
  std::int64_t wall_contacts = 0;     // grains touching the wall now
  std::int64_t new_contacts = 0;      // grain–grain first touches in the last step
  std::int64_t new_wall_contacts = 0; // grain–wall first touches in the last step
  std::int64_t kicks = 0;             // kicks applied in the last step
  double max_overlap_rel = 0.0;       // max δ / min(R_i, R_j) over contacts now
};

class Simulation {
 public:
  // Builds grains from cfg.grains (explicit scene) or generates the bed.
  // Throws InputError for an invalid config or a dt that is too large.
  explicit Simulation(const DemConfig& cfg);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // One velocity-Verlet step. Throws RuntimeError when the overlap guard trips.
  void step_forward();

  void add_force_term(std::unique_ptr<ForceTerm> term);
  void set_contact_hook(std::unique_ptr<ContactHook> hook);

  // Kicks on/off (the settling phase runs without them).
  void set_kicks_enabled(bool on) { kicks_enabled_ = on; }
  bool kicks_enabled() const { return kicks_enabled_; }
  // Global viscous damping (settling only, RunOptions::settle_damping_per_s):
  // after every step v and ω are multiplied by exp(−rate·dt); 0: off.
  void set_velocity_damping(double rate_per_s);
  double velocity_damping() const { return damping_rate_; }
  // One kick of the configured release reading for every grain touching the
  // floor now, from u = max(v_z, 0) (RunOptions::kick_resting_at_start: a
  // settled bed's resting grains never release). Returns the grains kicked.
  std::int64_t kick_resting_grains();

  const GrainState& state() const { return state_; }
  GrainState& mutable_state() { return state_; }  // tests, resume; call reinitialise() after
  // Rebuilds the neighbour list and re-evaluates forces for the current state
  // (after an external state change) without advancing time or contact
  // history; a first touch present now is raised by the next step.
  void reinitialise();
  // Force terms in the order they were added (non-owning).
  std::size_t force_term_count() const { return terms_.size(); }
  ForceTerm& force_term(std::size_t k) { return *terms_.at(k); }
  ContactHook* contact_hook() { return hook_.get(); }

  const DemConfig& config() const { return cfg_; }
  double dt_s() const { return dt_; }
  double time_s() const { return t_; }
  std::uint64_t step() const { return step_; }
  double kick_speed_m_s() const { return kick_speed_; }
  double radius_mean_m() const { return radius_mean_; }
  // Duration of a collision of the lightest pair and of the wall with the
  // lightest grain (s), and the steps they take at dt.
  double min_contact_duration_s() const { return min_contact_duration_; }
  const StepStats& stats() const { return stats_; }
  std::int64_t total_contacts() const { return total_contacts_; }
  std::int64_t total_wall_contacts() const { return total_wall_contacts_; }
  std::int64_t neighbour_rebuilds() const { return rebuilds_; }

  // Energies (J): translational + rotational kinetic, gravitational (relative
  // to z = 0), recoverable elastic energy in contacts (normal + tangential).
  double kinetic_energy() const;
  double rotational_energy() const;
  double gravitational_energy() const;
  double contact_energy() const;
  double extra_energy() const;

  // Contacts touching now, sorted (i, j), wall contacts with j == kWall.
  std::vector<PairContact> contacts() const;
  // The q-quantile (0..1, nearest rank) of δ / min(R_i, R_j) over the
  // grain–grain and grain–wall pairs overlapping now (0 without any):
  // how the tail of the overlaps sits below the largest, which the guard
  // watches (q = 1 is stats().max_overlap_rel).
  double overlap_quantile_rel(double q) const;
  // Restores a checkpointed state: time, step, contact history. Forces are
  // taken from the state (the checkpoint carries them); reinitialise() would
  // recompute the same bits, because evaluation is pure. Force terms and the
  // hook with their own state (charge.hpp) are imported separately.
  void restore(double t_s, std::uint64_t step, std::int64_t total_contacts,
               std::int64_t total_wall_contacts, const std::vector<PairContact>& contacts);

  struct Impl;

 private:
  // Contacts (committing history when `commit`), first touches, force terms.
  void evaluate_forces(bool commit);
  void contact_forces(bool commit);
  void raise_first_touches();
  DemConfig cfg_;
  GrainState state_;
  double dt_ = 0, t_ = 0, kick_speed_ = 0, radius_mean_ = 0, min_contact_duration_ = 0;
  std::uint64_t step_ = 0;
  bool kicks_enabled_ = false;
  double damping_rate_ = 0, damping_factor_ = 1;
  StepStats stats_;
  std::int64_t total_contacts_ = 0, total_wall_contacts_ = 0, rebuilds_ = 0;
  std::unique_ptr<Impl> impl_;
  std::vector<std::unique_ptr<ForceTerm>> terms_;
  std::unique_ptr<ContactHook> hook_;
};

// Upward speed a grain leaves the floor with after a kick of reading `mode`
// (config.hpp KickMode), from the outgoing speed u >= 0 the contact gave it
// and the kick speed V: set_on_touch and max_on_release max(u, V), additive
// u + V, quadrature sqrt(u² + V²).
double kicked_speed(KickMode mode, double u, double V);

// Counter-based random numbers (SplitMix64 finaliser of a key): the value for
// (seed, stream, index, counter) does not depend on call order or threads.
double uniform_random(std::uint64_t seed, std::uint64_t stream, std::uint64_t index,
                     std::uint64_t counter);
double normal_random(std::uint64_t seed, std::uint64_t stream, std::uint64_t index,
                    std::uint64_t counter);

// Bed diagnostics.
// Height below which 95% of the grain tops (z_i + R_i) lie: robust to a few
// grains flying high above an agitated bed.
double bed_height(const GrainState& s, double quantile = 0.95);
double centre_of_mass_height(const GrainState& s);
// Δz = ⟨|z_c − z_i|⟩ with z_c the centre-of-mass height.
double mean_abs_height_spread(const GrainState& s);
// Solid fraction of the horizontal slab z_lo..z_hi of a box lx × ly
// (exact sphere–slab intersection volumes).
double packing_fraction(const GrainState& s, double lx, double ly, double z_lo, double z_hi);
double max_speed(const GrainState& s);

}  // namespace selfcharge::dem
