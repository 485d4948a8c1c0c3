#pragma once
// A whole DEM run: settling (no kicks) until the fastest grain is slower than
// settle_speed_ratio · V or settle_max_s, then agitation for t_end_s.
//
// The run computes; it does not write. Everything it produces reaches the
// outside through a RunObserver (HOOMD's rule: writers observe the simulation
// and never change it), so output and checkpoint intervals cannot change
// results:
//   on_sample      one row of the time series (every sample_interval_s),
//   on_frame       the particle state (every snapshot_interval_s),
//   on_checkpoint  a point where a continuation can start (every
//                  checkpoint_interval_s); the observer asks for
//                  checkpoint_state() and stores it,
//   on_phase       settling ended / the run is done.
// A RunCheckpoint is plain data; from_checkpoint() continues from it with
// results bit-identical to the uninterrupted run's.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "selfcharge/dem/charge.hpp"
#include "selfcharge/dem/config.hpp"
#include "selfcharge/dem/simulation.hpp"

namespace selfcharge {
class Progress;
}

namespace selfcharge::dem {

enum class Phase : std::int64_t { kSettling = 0, kAgitation = 1, kDone = 2 };
const char* to_string(Phase p);

// One row of the time series.
struct Sample {
  double t_s = 0;
  std::int64_t step = 0;
  std::int64_t phase = 0;  // 0 settling, 1 agitation
  double kinetic_J = 0, rotational_J = 0;
  double com_height_m = 0, bed_height_m = 0, delta_z_m = 0;
  double max_overlap_rel = 0, max_speed_m_s = 0;
  // 99.9th percentile of the overlaps now (Simulation::overlap_quantile_rel):
  // the tail under the largest one, which the overlap guard watches.
  double overlap_p999_rel = 0;
  std::int64_t contacts = 0, wall_contacts = 0;
  std::int64_t collisions = 0, wall_collisions = 0;  // cumulative first touches
  // Charging (zero when the charge model is off).
  double q_bar_C = 0;          // (1/N) Σ_i |Σ_k q_ik|, paper Eq. 3
  double total_charge_C = 0;   // Σ_ik q_ik (conserved)
  std::int64_t first_touches = 0;  // cumulative neutralisation events
  std::int64_t retouches = 0;      // cumulative touches of pairs not yet re-armed (no neutralisation)
  // Energies (J), the accounting a LAMMPS user reads from `thermo`:
  // gravitational −Σ m g·x, elastic energy recoverable from the contacts,
  // electrostatic energy of the forces the step applied (zero without the
  // charge model), and their sum with the kinetic and rotational energies.
  double gravitational_J = 0, elastic_J = 0, electrostatic_J = 0, total_J = 0;
};

// How the settling phase ended (summary.json "settle").
struct SettleInfo {
  double end_s = 0;
  std::uint64_t end_step = 0;
  std::string reason;  // empty while settling
  double max_speed_m_s = 0;
  double packing_fraction = 0;  // bulk solid fraction of the settled bed
};

// Everything a bit-identical continuation needs, as plain data.
struct RunCheckpoint {
  std::uint64_t step = 0;
  double time_s = 0;
  Phase phase = Phase::kSettling;
  bool kicks_enabled = false;
  std::int64_t total_contacts = 0, total_wall_contacts = 0;
  SettleInfo settle;
  double wall_s = 0;  // wall time spent so far (not part of the physics)
  GrainState grains;  // positions, velocities, spins, orientations, charges, forces
  std::vector<PairContact> contacts;  // contact history (LAMMPS' restart lesson)
  bool charging = false;              // the charge model is installed
  ChargingCheckpoint charge_state;    // its electrostatic and first-touch state
  double initial_total_charge_C = 0;  // Σ q right after the initial charges
};

class DemRun;

class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual void on_sample(const DemRun& /*run*/, const Sample& /*row*/) {}
  virtual void on_frame(const DemRun& /*run*/) {}
  virtual void on_checkpoint(const DemRun& /*run*/) {}
  virtual void on_phase(const DemRun& /*run*/, Phase /*now*/) {}
};

class DemRun {
 public:
  // Throws InputError for an invalid config.
  explicit DemRun(const DemConfig& cfg);
  // Continues from a checkpoint of a run with the same config, up to the
  // resumable options (kResumableKeys; the caller checks the rest). Throws
  // InputError when cfg's t_end_s ends at or before the checkpoint.
  static std::unique_ptr<DemRun> from_checkpoint(const DemConfig& cfg, const RunCheckpoint& cp);
  // Starts agitation from a settled bed: the end state of a settle-only run
  // ([run] t_end_s = 0) of the same bed with the first-touch rule installed
  // and no charge, as if that settling had been this run's (initial charges
  // from cfg's seeds, damping off, kicks on, the release readings' start
  // kick): bit-identical to a run that settles itself.
  static std::unique_ptr<DemRun> from_settled(const DemConfig& cfg, const RunCheckpoint& settled);

  // Reports the initial sample and frame to `observer` (a fresh run only).
  void start(RunObserver* observer);
  // Advances until the run is done, or `max_steps` further steps when > 0.
  // Returns true when the run is done.
  bool advance(std::uint64_t max_steps, RunObserver* observer, Progress* progress);
  // Checked every 64 steps; when it returns true, advance() stops there as at
  // max_steps (a continuation point for the observer) and returns false.
  void set_stop_check(std::function<bool()> stop) { stop_ = std::move(stop); }
  // Ends the run here, before t_end_s, as a run reaching it ends: the phase
  // becomes done and `observer` gets the final sample and frame (a run that
  // has measured what it is for: RunOptions::stop_when).
  void end_now(RunObserver* observer);

  RunCheckpoint checkpoint_state() const;

  const Simulation& sim() const { return *sim_; }
  Simulation& mutable_sim() { return *sim_; }
  Phase phase() const { return phase_; }
  const SettleInfo& settle() const { return settle_; }
  double wall_s() const { return wall_s_; }
  std::uint64_t total_steps() const;  // planned total (known once settling ended)
  Sample current_sample() const;
  // The charge model (electrostatics term and neutralisation hook) when it is
  // on: χe > 0 or η > 0, or charges given in an explicit scene.
  bool charging_on() const { return charging_.electrostatics != nullptr; }
  const Charging& charging() const { return charging_; }
  double initial_total_charge_C() const { return initial_total_charge_C_; }

 private:
  explicit DemRun(std::unique_ptr<Simulation> sim);
  void install_charge_model();
  void set_intervals();
  void end_settling(const char* reason, RunObserver* observer);
  void start_agitation(RunObserver* observer);
  std::unique_ptr<Simulation> sim_;
  std::function<bool()> stop_;
  Charging charging_;
  double initial_total_charge_C_ = 0;
  Phase phase_ = Phase::kSettling;
  SettleInfo settle_;
  double wall_s_ = 0.0;
  std::uint64_t sample_every_ = 1, snapshot_every_ = 1, checkpoint_every_ = 1,
                settle_check_every_ = 1;
};

// OpenMP threads of the simulation loops (n <= 0 keeps the default). The
// results do not depend on it.
void set_thread_count(int n);
int thread_count();

// FNV-1a of a config's text: a continuation refuses a different config.
std::string config_fingerprint(const DemConfig& cfg);
// FNV-1a of the text without its resumable options (DemConfig::resumable_spans):
// equal for two configs that differ only in [run] t_end_s and
// overlap_guard_rel (kResumableKeys), which a continuation may change.
std::string config_resume_fingerprint(const DemConfig& cfg);

}  // namespace selfcharge::dem
