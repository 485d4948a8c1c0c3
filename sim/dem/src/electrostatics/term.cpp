// ElectrostaticsTerm: construction, the force term itself (add_forces,
// add_forces_at_step), its readings, and its checkpointed state.
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "selfcharge/core/error.hpp"
#include "selfcharge/dem/charge.hpp"
#include "direct_sum.hpp"
#include "far_tree.hpp"
#include "geometry.hpp"
#include "multipole.hpp"
#include "term_impl.hpp"

namespace selfcharge::dem {

using namespace es;

ElectrostaticsTerm::ElectrostaticsTerm(const DemConfig& cfg, ElectrostaticsModel model,
                                       double radius_mean_m, double dt_s)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.model = std::move(model);
  m.opt = cfg.electrostatics;
  m.radius_mean = radius_mean_m;
  m.dt = dt_s;
  const std::size_t n = m.model.rd_m.size();
  m.method = m.opt.method;
  if (m.method == ElectrostaticsMethod::kAuto)
    m.method = static_cast<long>(n) <= m.opt.direct_max_grains ? ElectrostaticsMethod::kDirect
                                                                : ElectrostaticsMethod::kNearFar;
  m.check_every = static_cast<std::uint64_t>(
      std::max<long long>(1, std::llround(m.opt.error_check_interval_s / dt_s)));
  m.max_disp = m.opt.far_max_displacement_rel * radius_mean_m;
  m.st.method = static_cast<std::int64_t>(m.method);
  m.st.interval_steps = m.opt.far_interval_steps;
  m.st.near_cutoff_m = m.opt.near_cutoff_rel * 2.0 * radius_mean_m;
  m.st.next_check_step = m.check_every;  // reset at the first refresh (add_forces_at_step)
  m.st.near_interval_steps = std::min(m.opt.near_interval_steps, m.opt.far_interval_steps);
  m.dipoles.assign(n, Vec3{});
}

ElectrostaticsTerm::~ElectrostaticsTerm() = default;

void ElectrostaticsTerm::add_forces(const GrainState& state, double t_s, std::span<Vec3> force_N,
                                    std::span<Vec3> torque_Nm) {
  (void)t_s;
  Impl& m = *impl_;
  if (!any_charge(state)) {
    m.dipoles.assign(state.size(), Vec3{});
    m.energy = 0;
    return;
  }
  if (m.method == ElectrostaticsMethod::kDirect) {
    const ElectrostaticsResult r = evaluate_direct(state, m.model);
    for (std::size_t i = 0; i < state.size(); ++i) {
      force_N[i] += r.force_N[i];
      torque_Nm[i] += r.torque_Nm[i];
    }
    m.dipoles = r.dipole_Cm;
    m.energy = r.energy_J;
    return;
  }
  m.refresh(state, m.st.last_refresh_step);
  std::vector<Vec3> f, t;
  m.evaluate_near_far(state, f, t);
  for (std::size_t i = 0; i < state.size(); ++i) {
    force_N[i] += f[i];
    torque_Nm[i] += t[i];
  }
}

void ElectrostaticsTerm::add_forces_at_step(const GrainState& state, std::uint64_t step, double t_s,
                                            std::span<Vec3> force_N, std::span<Vec3> torque_Nm) {
  Impl& m = *impl_;
  if (m.method == ElectrostaticsMethod::kDirect || !any_charge(state)) {
    add_forces(state, t_s, force_N, torque_Nm);
    return;
  }
  // Purity: a second call at the same step finds the refresh and the near
  // evaluation done and adds the same held forces; adaptation only changes
  // later decisions.
  // The first measurement one initial far interval (or one check interval,
  // if sooner) after the term's first refresh, wherever the run starts
  // charging: so that "before" has a stale cache to measure and a run
  // shorter than a check interval still measures.
  if (!m.st.cache_valid && m.st.refreshes == 0)
    m.st.next_check_step = step + std::min<std::uint64_t>(
        m.check_every, static_cast<std::uint64_t>(std::max(1, m.opt.far_interval_steps)));
  double t0 = omp_get_wtime();
  auto lap = [&t0](double& acc) {
    const double t1 = omp_get_wtime();
    acc += t1 - t0;
    t0 = t1;
  };
  // Flips of nearest images since the last step, before anything reads the
  // far cache or the held forces (an error measurement included).
  m.follow_image_flips(state, step);
  lap(m.timings.image_flips_s);
  const bool far_due = m.refresh_due(state, step);
  const bool near_due = far_due || !m.st.near_valid || step < m.st.last_near_step ||
                        step - m.st.last_near_step >= static_cast<std::uint64_t>(m.st.near_interval_steps);
  if (far_due) {
    const double sq = sum_abs_charge(state);
    if (m.check_due(step, sq)) {
      m.check_and_adapt(state, step, t_s, sq);
      lap(m.timings.check_s);
    } else {
      m.refresh(state, step);
      lap(m.timings.refresh_s);
    }
  }
  const std::size_t n = state.size();
  if (near_due) {
    // The far cache must learn the charges changed since the last
    // evaluation here too (a refresh rebuilds it): otherwise every change
    // that falls just before a near evaluation stays unseen by far targets
    // until the next refresh, and shorter near intervals would miss more.
    if (!far_due && m.st.near_valid && m.opt.near_charge_updates) {
      m.correct_for_charge_changes(state, true);
      lap(m.timings.charge_updates_s);
      ++m.timings.charge_update_calls;
    }
    std::vector<Vec3> f, t;
    // near_rate: the predicted configuration first (its evaluation leaves
    // dipoles, energy and near fields behind; the present one overwrites them).
    std::vector<Vec3> fp, tp;
    double ep = 0;
    const std::int64_t rate_steps = m.opt.near_rate ? m.st.near_interval_steps / 2 : 0;
    if (rate_steps > 0) {
      const double h = static_cast<double>(rate_steps) * m.dt;
      GrainState pred = state;
      for (std::size_t i = 0; i < n; ++i) {
        pred.position_m[i] += h * state.velocity_m_s[i];
        pred.orientation[i] = advance(state.orientation[i], state.angular_velocity_rad_s[i], h);
      }
      m.evaluate_near_far(pred, fp, tp, m.tau_at(step + static_cast<std::uint64_t>(rate_steps)));
      ep = m.energy;
    }
    m.evaluate_near_far(state, f, t, m.tau_at(step));
    // The last evaluation becomes the previous one, kept for the
    // extrapolation (near_extrapolate) only, and only when both saw the same
    // far cache.
    m.st.prev_valid = m.opt.near_extrapolate && m.st.near_valid && !far_due && step > m.st.last_near_step &&
                      m.st.last_near_step >= m.st.last_refresh_step;
    if (m.st.prev_valid) {
      m.st.held_prev = m.st.held;
      m.st.held_prev_energy_J = m.st.held_energy_J;
      m.st.prev_near_step = m.st.last_near_step;
    } else {
      m.st.held_prev.clear();
    }
    m.st.held.resize(6 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const double v[6] = {f[i].x, f[i].y, f[i].z, t[i].x, t[i].y, t[i].z};
      std::copy(v, v + 6, m.st.held.begin() + static_cast<long>(6 * i));
    }
    m.st.held_energy_J = m.energy;
    m.st.held_rate.clear();
    m.st.held_rate_energy_J = 0;
    if (rate_steps > 0) {
      const double inv = 1.0 / static_cast<double>(rate_steps);
      m.st.held_rate.resize(6 * n);
      for (std::size_t i = 0; i < n; ++i) {
        const Vec3 df = inv * (fp[i] - f[i]), dtq = inv * (tp[i] - t[i]);
        const double v[6] = {df.x, df.y, df.z, dtq.x, dtq.y, dtq.z};
        std::copy(v, v + 6, m.st.held_rate.begin() + static_cast<long>(6 * i));
      }
      m.st.held_rate_energy_J = inv * (ep - m.energy);
    }
    m.st.near_valid = 1;
    m.st.last_near_step = step;
    m.hold_charges(state);
    m.hold_inner(state);
    lap(m.timings.near_s);
    ++m.timings.near_evaluations;
  } else if (m.opt.near_charge_updates) {
    m.correct_for_charge_changes(state, false, m.tau_at(step));
    lap(m.timings.charge_updates_s);
    ++m.timings.charge_update_calls;
  }
  m.energy = m.applied(step, n, force_N, torque_Nm, true);
  if (!near_due) m.energy += m.add_inner_change(state, force_N, torque_Nm);
  lap(m.timings.apply_s);
}

const ElectrostaticsTerm::Timings& ElectrostaticsTerm::timings() const { return impl_->timings; }

double ElectrostaticsTerm::energy(const GrainState& state) const {
  (void)state;
  return impl_->energy;
}

const std::vector<Vec3>& ElectrostaticsTerm::induced_dipoles_Cm() const { return impl_->dipoles; }
const ElectrostaticsModel& ElectrostaticsTerm::model() const { return impl_->model; }
ElectrostaticsMethod ElectrostaticsTerm::method() const { return impl_->method; }
double ElectrostaticsTerm::tolerance() const { return impl_->opt.tolerance; }
double ElectrostaticsTerm::error_after_refresh() const { return impl_->st.error_after_refresh; }
double ElectrostaticsTerm::error_before_refresh() const { return impl_->st.error_before_refresh; }
double ElectrostaticsTerm::measured_rel_force_error() const { return impl_->st.error_max; }
std::int64_t ElectrostaticsTerm::error_checks() const { return impl_->st.error_checks; }
std::span<const double> ElectrostaticsTerm::check_history() const { return impl_->st.checks; }
std::int64_t ElectrostaticsTerm::refreshes() const { return impl_->st.refreshes; }
std::int64_t ElectrostaticsTerm::interval_steps() const { return impl_->st.interval_steps; }
double ElectrostaticsTerm::near_cutoff_m() const { return impl_->st.near_cutoff_m; }

ElectrostaticsState ElectrostaticsTerm::export_state() const {
  ElectrostaticsState st = impl_->st;
  st.dipole_Cm.clear();
  st.energy_J = impl_->energy;
  for (const Vec3& p : impl_->dipoles) st.dipole_Cm.insert(st.dipole_Cm.end(), {p.x, p.y, p.z});
  return st;
}

void ElectrostaticsTerm::import_state(const ElectrostaticsState& st) {
  Impl& m = *impl_;
  const std::size_t n = m.model.rd_m.size();
  if (st.method != static_cast<std::int64_t>(m.method) || st.dipole_Cm.size() != 3 * n ||
      (st.cache_valid && (st.far.size() != m.stride() * n || st.near_offset.size() != n + 1)))
    throw InputError("electrostatics checkpoint state does not match this scene (grains, method "
                     "or charging.dipole_iterations differ, or the checkpoint was written by a build "
                     "with another far-cache layout)");
  if ((st.near_valid && st.held.size() != 6 * n) || (st.prev_valid && st.held_prev.size() != 6 * n) ||
      (st.near_valid && !st.held_charges_C.empty() && st.held_charges_C.size() != 6 * n))
    throw InputError("electrostatics checkpoint state: held forces do not match the grains");
  if (!st.inner_offset.empty() &&
      (st.inner_offset.size() != n + 1 || st.inner_geometry.size() != 21 * n ||
       static_cast<std::size_t>(st.inner_offset.back()) != st.inner_source.size()))
    throw InputError("electrostatics checkpoint state: the inner zone does not match the grains");
  // A rate is rebuilt at the next refresh; until then an absent one means none.
  if (!st.far_rate.empty() && st.far_rate.size() != st.far.size())
    throw InputError("electrostatics checkpoint state: the far-cache rate does not match the far cache");
  if (!st.held_rate.empty() && st.held_rate.size() != 6 * n)
    throw InputError("electrostatics checkpoint state: the held forces' rate does not match the grains");
  m.st = st;
  m.st.dipole_Cm.clear();
  m.inner_cache = Impl::InnerCache{};
  m.energy = st.energy_J;
  m.dipoles.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    m.dipoles[i] = {st.dipole_Cm[3 * i], st.dipole_Cm[3 * i + 1], st.dipole_Cm[3 * i + 2]};
}

std::span<const ElectrostaticsStateField> electrostatics_state_fields() {
  using S = ElectrostaticsState;
  static const ElectrostaticsStateField kFields[] = {
      {"method", &S::method, "1", "resolved method: 0 direct, 1 near_far"},
      {"cache_valid", &S::cache_valid, "1", "the far cache holds a refresh"},
      {"last_refresh_step", &S::last_refresh_step, "1", "step of the last far refresh"},
      {"interval_steps", &S::interval_steps, "1", "current far-refresh interval"},
      {"near_cutoff_m", &S::near_cutoff_m, "m", "current near-zone radius"},
      {"next_check_step", &S::next_check_step, "1", "first step of the next error measurement"},
      {"error_after_refresh", &S::error_after_refresh, "1", "last measured error right after a refresh"},
      {"error_before_refresh", &S::error_before_refresh, "1", "last measured error just before a refresh"},
      {"error_max", &S::error_max, "1", "largest measured error"},
      {"error_checks", &S::error_checks, "1", "error measurements so far"},
      {"refreshes", &S::refreshes, "1", "far refreshes so far"},
      {"dipole_Cm", &S::dipole_Cm, "C m", "induced dipoles"},
      {"far", &S::far, "1", "far-zone cache"},
      {"near_offset", &S::near_offset, "1", "near-zone CSR offsets"},
      {"near_source", &S::near_source, "1", "near-zone sources"},
      {"near_interval_steps", &S::near_interval_steps, "1", "current near-zone interval"},
      {"near_valid", &S::near_valid, "1", "held holds a near evaluation"},
      {"last_near_step", &S::last_near_step, "1", "step of the last near evaluation"},
      {"held_energy_J", &S::held_energy_J, "J", "energy of the held near evaluation"},
      {"prev_valid", &S::prev_valid, "1", "held_prev holds the evaluation before"},
      {"prev_near_step", &S::prev_near_step, "1", "step of the evaluation before"},
      {"held_prev_energy_J", &S::held_prev_energy_J, "J", "its energy"},
      {"energy_J", &S::energy_J, "J", "energy() at the export"},
      {"held", &S::held, "N, N m", "held near-zone forces and torques"},
      {"held_prev", &S::held_prev, "N, N m", "the near evaluation before (extrapolation)"},
      {"held_charges_C", &S::held_charges_C, "C", "domain charges of the held forces", true},
      {"checks", &S::checks, "1",
       "error measurements: step, time_s, before, after, before (fresh near), before (held), far and "
       "near interval (steps), near cutoff (m), sum |q| (C)",
       true, kCheckColumns},
      {"flip_pair", &S::flip_pair, "1", "far_image_flips: pairs near a nearest-image flip, i * N + j", true},
      {"flip_margin_m", &S::flip_margin_m, "m", "far_image_flips: each pair's distance from a flip at the refresh", true},
      {"flip_reach_m", &S::flip_reach_m, "m", "far_image_flips: twice the largest displacement since the refresh", true},
      {"flip_shift", &S::flip_shift, "1", "far_image_flips: the image shift each pair's far field carries", true},
      {"near_fields", &S::near_fields, "V/m, V/m^2", "E0 and total field gradient at each centre (9 per grain)", true},
      {"far_rate", &S::far_rate, "per s", "time derivative of the far cache (far_rate; empty when off)", true},
      {"held_rate", &S::held_rate, "N, N m per step",
       "time derivative of the held forces and torques (near_rate; empty when off)", true},
      {"held_rate_energy_J", &S::held_rate_energy_J, "J per step", "time derivative of the held energy", true},
      {"inner_offset", &S::inner_offset, "1", "inner zone (near_inner_rel): CSR offsets over targets", true},
      {"inner_source", &S::inner_source, "1", "inner zone: source grain * 25 + image code", true},
      {"inner_geometry", &S::inner_geometry, "m",
       "inner zone: centres and domain offsets at the last near evaluation (21 per grain)", true},
  };
  return kFields;
}

}  // namespace selfcharge::dem
