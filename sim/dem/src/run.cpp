// Phases, sampling and continuation of a DEM run (run.hpp). No files here:
// observers receive samples, frames and checkpoint points.
#include "selfcharge/dem/run.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "selfcharge/core/error.hpp"
#include "selfcharge/core/progress.hpp"

namespace selfcharge::dem {

const char* to_string(Phase p) {
  switch (p) {
    case Phase::kSettling: return "settling";
    case Phase::kAgitation: return "agitation";
    case Phase::kDone: return "done";
  }
  return "?";
}

namespace {
std::uint64_t every(double interval_s, double dt) {
  return std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(interval_s / dt)));
}
}  // namespace

void set_thread_count(int n) {
  if (n > 0) omp_set_num_threads(n);
}
int thread_count() { return omp_get_max_threads(); }

namespace {
std::uint64_t fnv1a(std::uint64_t h, std::string_view text) {
  for (unsigned char ch : text) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  return h;
}
std::string hex16(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}
constexpr std::uint64_t kFnvBasis = 1469598103934665603ull;
}  // namespace

std::string config_fingerprint(const DemConfig& cfg) { return hex16(fnv1a(kFnvBasis, cfg.source_text)); }

std::string config_resume_fingerprint(const DemConfig& cfg) {
  const std::string_view text = cfg.source_text;
  std::uint64_t h = kFnvBasis;
  std::size_t at = 0;
  for (const auto& [b, e] : cfg.resumable_spans) {
    if (b < at || e > text.size()) break;  // not spans of this text: hash the rest whole
    h = fnv1a(h, text.substr(at, b - at));
    at = e;
  }
  return hex16(fnv1a(h, text.substr(at)));
}

DemRun::DemRun(std::unique_ptr<Simulation> sim) : sim_(std::move(sim)) {
  set_intervals();
  install_charge_model();
}

namespace {
bool scene_has_charges(const DemConfig& cfg) {
  for (const auto& g : cfg.grains)
    for (double q : g.charges_pC)
      if (q != 0.0) return true;
  return false;
}
}  // namespace

void DemRun::install_charge_model() {
  const DemConfig& c = sim_->config();
  // Nothing to model when χe = η = 0 and no grain carries charge: the
  // mechanics pay nothing for it.
  if (!c.charging.active() && !scene_has_charges(c)) return;
  charging_ = install_charging(*sim_);
  initial_total_charge_C_ = total_charge_C(sim_->state());
}

DemRun::DemRun(const DemConfig& cfg) : DemRun(std::make_unique<Simulation>(cfg)) {
  if (cfg.run.settle) {
    phase_ = Phase::kSettling;
    sim_->set_kicks_enabled(false);
    // The damped settling phase (config.hpp RunOptions::settle_damping_per_s).
    sim_->set_velocity_damping(cfg.run.settle_damping_per_s);
  } else {
    end_settling("skipped (run.settle = false)", nullptr);
  }
}

void DemRun::set_intervals() {
  const DemConfig& c = sim_->config();
  const double dt = sim_->dt_s();
  sample_every_ = every(c.output.sample_interval_s, dt);
  snapshot_every_ = every(c.output.snapshot_interval_s, dt);
  checkpoint_every_ = every(c.output.checkpoint_interval_s, dt);
  settle_check_every_ = every(c.run.settle_check_interval_s, dt);
}

std::uint64_t DemRun::total_steps() const {
  const DemConfig& c = sim_->config();
  const auto agitate = static_cast<std::uint64_t>(std::llround(c.run.t_end_s / sim_->dt_s()));
  if (phase_ == Phase::kSettling)
    return static_cast<std::uint64_t>(std::llround(c.run.settle_max_s / sim_->dt_s())) + agitate;
  return settle_.end_step + agitate;
}

void DemRun::end_settling(const char* reason, RunObserver* observer) {
  const DemConfig& c = sim_->config();
  phase_ = Phase::kAgitation;
  settle_.reason = reason;
  settle_.end_s = sim_->time_s();
  settle_.end_step = sim_->step();
  settle_.max_speed_m_s = max_speed(sim_->state());
  // Bulk solid fraction: the slab from 2 R̄ above the floor to 2 R̄ below the
  // bed top (wall layering and the rough surface excluded).
  const double rbar = sim_->radius_mean_m();
  const double top = bed_height(sim_->state());
  settle_.packing_fraction =
      !c.run.settle ? 0.0  // nothing settled: the initial state is not a packing
      : top > 6 * rbar
          ? packing_fraction(sim_->state(), c.box.lx_m, c.box.ly_m, 2 * rbar, top - 2 * rbar)
          : packing_fraction(sim_->state(), c.box.lx_m, c.box.ly_m, 0.0, top);
  start_agitation(observer);
}

void DemRun::start_agitation(RunObserver* observer) {
  const DemConfig& c = sim_->config();
  // Paper Methods: after settling, "we then add charges uniformly
  // distributed on [−10⁻², 10⁻²] pC to all six domains". An explicit scene
  // keeps the charges it gives.
  if (charging_on() && c.grains.empty()) assign_initial_charges(*sim_);
  if (charging_on()) initial_total_charge_C_ = total_charge_C(sim_->state());
  sim_->set_velocity_damping(0.0);
  sim_->set_kicks_enabled(c.run.kick);
  if (total_steps() <= sim_->step()) phase_ = Phase::kDone;
  // A settled bed's resting grains never release: with a release reading
  // they get one kick now (RunOptions::kick_resting_at_start), when there is
  // an agitation to start (a settle-only run ends at rest).
  if (phase_ != Phase::kDone && c.run.kick && c.run.kick_resting_at_start &&
      c.run.kick_mode != KickMode::kSetOnTouch)
    (void)sim_->kick_resting_grains();
  if (observer) observer->on_phase(*this, phase_);
}

Sample DemRun::current_sample() const {
  const Simulation& s = *sim_;
  const GrainState& g = s.state();
  Sample r;
  r.t_s = s.time_s();
  r.step = static_cast<std::int64_t>(s.step());
  r.phase = phase_ == Phase::kSettling ? 0 : 1;
  r.kinetic_J = s.kinetic_energy();
  r.rotational_J = s.rotational_energy();
  r.com_height_m = centre_of_mass_height(g);
  r.bed_height_m = bed_height(g);
  r.delta_z_m = mean_abs_height_spread(g);
  r.max_overlap_rel = s.stats().max_overlap_rel;
  r.overlap_p999_rel = s.overlap_quantile_rel(0.999);
  r.max_speed_m_s = max_speed(g);
  r.contacts = s.stats().contacts;
  r.wall_contacts = s.stats().wall_contacts;
  r.collisions = s.total_contacts();
  r.wall_collisions = s.total_wall_contacts();
  r.gravitational_J = s.gravitational_energy();
  r.elastic_J = s.contact_energy();
  if (charging_on()) {
    r.q_bar_C = mean_abs_grain_charge_C(g);
    r.total_charge_C = total_charge_C(g);
    r.first_touches = charging_.neutralisation->first_touches();
    r.retouches = charging_.neutralisation->retouches();
    r.electrostatic_J = s.extra_energy();
  }
  r.total_J = r.kinetic_J + r.rotational_J + r.gravitational_J + r.elastic_J + r.electrostatic_J;
  return r;
}

void DemRun::start(RunObserver* observer) {
  if (!observer) return;
  observer->on_sample(*this, current_sample());
  observer->on_frame(*this);
}

void DemRun::end_now(RunObserver* observer) {
  if (phase_ == Phase::kDone) return;
  phase_ = Phase::kDone;
  if (!observer) return;
  observer->on_phase(*this, phase_);
  // advance() has already reported this step's sample or frame when it is
  // one of their steps.
  const std::uint64_t st = sim_->step();
  if (st % sample_every_ != 0) observer->on_sample(*this, current_sample());
  if (st % snapshot_every_ != 0) observer->on_frame(*this);
}

bool DemRun::advance(std::uint64_t max_steps, RunObserver* observer, Progress* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const DemConfig& c = sim_->config();
  const double V = sim_->kick_speed_m_s();
  const auto settle_max_steps =
      static_cast<std::uint64_t>(std::llround(c.run.settle_max_s / sim_->dt_s()));
  std::uint64_t taken = 0;
  const double wall_base = wall_s_;
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  while (phase_ != Phase::kDone && (max_steps == 0 || taken < max_steps)) {
    sim_->step_forward();
    ++taken;
    const std::uint64_t st = sim_->step();
    if (phase_ == Phase::kSettling) {
      if (st >= settle_max_steps)
        end_settling("settle_max_s reached", observer);
      else if (st % settle_check_every_ == 0 &&
               max_speed(sim_->state()) < c.run.settle_speed_ratio * V)
        end_settling("max speed below settle_speed_ratio * V", observer);
    } else if (phase_ == Phase::kAgitation && st >= total_steps()) {
      phase_ = Phase::kDone;
      if (observer) observer->on_phase(*this, phase_);
    }
    const bool done = phase_ == Phase::kDone;
    wall_s_ = wall_base + elapsed();
    if (observer) {
      if (st % sample_every_ == 0 || done) observer->on_sample(*this, current_sample());
      if (st % snapshot_every_ == 0 || done) observer->on_frame(*this);
      if (st % checkpoint_every_ == 0 && !done) observer->on_checkpoint(*this);
    }
    if ((st & 63u) == 0) {
      if (progress) {
        progress->set_total(total_steps());  // shorter once settling has ended
        progress->update(st);
      }
      if (stop_ && stop_()) break;
    }
  }
  wall_s_ = wall_base + elapsed();
  // A stop before the end (max_steps) is a continuation point too.
  if (observer && phase_ != Phase::kDone && sim_->step() % checkpoint_every_ != 0)
    observer->on_checkpoint(*this);
  return phase_ == Phase::kDone;
}

RunCheckpoint DemRun::checkpoint_state() const {
  const Simulation& s = *sim_;
  RunCheckpoint cp;
  cp.step = s.step();
  cp.time_s = s.time_s();
  cp.phase = phase_;
  cp.kicks_enabled = s.kicks_enabled();
  cp.total_contacts = s.total_contacts();
  cp.total_wall_contacts = s.total_wall_contacts();
  cp.settle = settle_;
  cp.wall_s = wall_s_;
  cp.grains = s.state();
  cp.contacts = s.contacts();
  cp.charging = charging_on();
  if (cp.charging) cp.charge_state = export_charging(charging_);
  cp.initial_total_charge_C = initial_total_charge_C_;
  return cp;
}

namespace {
// A checkpoint's grain state into a simulation built from the same config:
// radii and masses come from the config (same config, same bed).
void copy_motion(const GrainState& g, GrainState& s) {
  s.position_m = g.position_m;
  s.velocity_m_s = g.velocity_m_s;
  s.angular_velocity_rad_s = g.angular_velocity_rad_s;
  s.orientation = g.orientation;
  s.charges_C = g.charges_C;
  s.force_N = g.force_N;
  s.torque_Nm = g.torque_Nm;
}
}  // namespace

std::unique_ptr<DemRun> DemRun::from_settled(const DemConfig& cfg, const RunCheckpoint& settled) {
  if (settled.phase != Phase::kDone || !settled.charging || settled.settle.reason.empty())
    throw InputError("a settled bed must be the end state of a settle-only run ([run] t_end_s = 0) with the "
                     "first-touch rule installed (pipeline::settle_bed)");
  const RunCheckpoint& cp = settled;
  auto sim = std::make_unique<Simulation>(cfg);
  const std::size_t n = sim->state().size();
  if (cp.grains.size() != n)
    throw InputError("the settled bed holds " + std::to_string(cp.grains.size()) + " grains, the config " +
                     std::to_string(n));
  std::unique_ptr<DemRun> run(new DemRun(std::move(sim)));
  copy_motion(cp.grains, run->sim_->mutable_state());
  run->sim_->restore(cp.time_s, cp.step, cp.total_contacts, cp.total_wall_contacts, cp.contacts);
  // The first-touch memory of the settling (no charge moved while settling).
  if (run->charging_on()) import_charging(run->charging_, cp.charge_state);
  run->settle_ = cp.settle;
  run->phase_ = Phase::kAgitation;
  run->start_agitation(nullptr);
  return run;
}

std::unique_ptr<DemRun> DemRun::from_checkpoint(const DemConfig& cfg, const RunCheckpoint& cp) {
  auto sim = std::make_unique<Simulation>(cfg);
  if (cp.phase == Phase::kAgitation &&
      cp.settle.end_step + static_cast<std::uint64_t>(std::llround(cfg.run.t_end_s / sim->dt_s())) <= cp.step)
    throw InputError("[run] t_end_s = " + std::to_string(cfg.run.t_end_s) +
                     " s of agitation ends at or before the checkpoint (t = " + std::to_string(cp.time_s) +
                     " s, " + std::to_string(cp.time_s - cp.settle.end_s) +
                     " s after settling); give a later t_end_s to continue");
  const std::size_t n = sim->state().size();
  const GrainState& g = cp.grains;
  if (g.size() != n || g.position_m.size() != n || g.orientation.size() != n ||
      g.charges_C.size() != n || g.force_N.size() != n)
    throw InputError("checkpoint holds " + std::to_string(g.size()) + " grains, the config " +
                     std::to_string(n));
  // The charge model is installed first (it evaluates forces once); then the
  // checkpointed state, the charge model's state and the contact history
  // replace what the config built. restore() does not re-evaluate: the
  // checkpoint's forces are the ones the next half kick needs.
  std::unique_ptr<DemRun> run(new DemRun(std::move(sim)));
  if (run->charging_on() != cp.charging)
    throw InputError("the checkpoint's charge model state does not match the config");
  copy_motion(g, run->sim_->mutable_state());
  if (cp.charging) import_charging(run->charging_, cp.charge_state);
  run->initial_total_charge_C_ = cp.initial_total_charge_C;
  run->sim_->restore(cp.time_s, cp.step, cp.total_contacts, cp.total_wall_contacts, cp.contacts);
  run->sim_->set_kicks_enabled(cp.kicks_enabled);
  run->sim_->set_velocity_damping(cp.phase == Phase::kSettling ? cfg.run.settle_damping_per_s : 0.0);
  run->phase_ = cp.phase;
  run->settle_ = cp.settle;
  run->wall_s_ = cp.wall_s;
  return run;
}

}  // namespace selfcharge::dem
