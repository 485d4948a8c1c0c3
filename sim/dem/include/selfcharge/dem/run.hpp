#pragma once
// A whole `selfcharge dem` run: settling (no kicks) until the fastest grain is
// slower than V/1000 or settle_max_s, then agitation for t_end_s; time series,
// H5MD particle frames, checkpoints and resume. Writers observe the simulation
// and never change it (HOOMD's analyzer rule), so output and checkpoint
// intervals cannot change results.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "selfcharge/dem/config.hpp"
#include "selfcharge/dem/simulation.hpp"

namespace selfcharge {
class Progress;
}

namespace selfcharge::dem {

enum class Phase : std::int64_t { kSettling = 0, kAgitation = 1, kDone = 2 };

struct TimeSeries {
  std::vector<double> t_s, kinetic_J, rotational_J, com_height_m, bed_height_m, delta_z_m,
      max_overlap_rel, max_speed_m_s;
  std::vector<std::int64_t> step, phase, contacts, wall_contacts, collisions, wall_collisions;
  std::size_t size() const { return t_s.size(); }
};

// Particle frames kept for the H5MD file (frames × N × 3, row-major).
struct Frames {
  std::vector<double> t_s;
  std::vector<std::int64_t> step, phase;
  std::vector<double> position_m, velocity_m_s, angular_velocity_rad_s, orientation;  // q: ×4
  std::size_t size() const { return t_s.size(); }
};

class DemRun {
 public:
  explicit DemRun(const DemConfig& cfg);
  // Continues from checkpoint.h5 written by WriteCheckpoint with the same
  // config text (InputError otherwise).
  static std::unique_ptr<DemRun> from_checkpoint(const DemConfig& cfg,
                                                const std::filesystem::path& checkpoint);

  // Advances until the run is done, or `max_steps` further steps when > 0.
  // Writes `checkpoint` (if non-empty) every checkpoint_interval_s of
  // simulated time. Returns true when the run is done.
  bool advance(std::uint64_t max_steps, const std::filesystem::path& checkpoint,
               Progress* progress);

  void write_checkpoint(const std::filesystem::path& path) const;
  // dem.h5 (time series + H5MD), dem.xdmf, PNG plots, summary.json in `dir`.
  void write_outputs(const std::filesystem::path& dir) const;
  nlohmann::ordered_json summary() const;

  const Simulation& sim() const { return *sim_; }
  Simulation& mutable_sim() { return *sim_; }
  const TimeSeries& series() const { return series_; }
  const Frames& frames() const { return frames_; }
  Phase phase() const { return phase_; }
  double settle_end_s() const { return settle_end_s_; }
  std::uint64_t settle_end_step() const { return settle_end_step_; }
  double packing_fraction_settled() const { return packing_settled_; }
  double wall_s() const { return wall_s_; }
  std::uint64_t total_steps() const;  // planned total (known once settling ended)

 private:
  DemRun() = default;
  void sample();
  void snapshot();
  void end_settling();
  std::unique_ptr<Simulation> sim_;
  TimeSeries series_;
  Frames frames_;
  Phase phase_ = Phase::kSettling;
  double settle_end_s_ = 0.0;
  std::uint64_t settle_end_step_ = 0;
  double packing_settled_ = 0.0, settle_max_speed_ = 0.0;
  std::string settle_reason_;
  double wall_s_ = 0.0;
  std::uint64_t sample_every_ = 1, snapshot_every_ = 1, checkpoint_every_ = 1,
                settle_check_every_ = 1;
};

}  // namespace selfcharge::dem
