// When to refresh and when to measure the error, and how the refresh and near
// intervals adapt to the measured error.
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"
#include "selfcharge/dem/charge.hpp"
#include "direct_sum.hpp"
#include "far_tree.hpp"
#include "geometry.hpp"
#include "multipole.hpp"
#include "term_impl.hpp"

#include <sstream>

namespace selfcharge::dem {

using namespace es;

namespace {
std::string num(double v) { return format_significant(v, 3); }
}  // namespace

bool ElectrostaticsTerm::Impl::refresh_due(const GrainState& s, std::uint64_t step) const {
  if (!st.cache_valid) return true;
  if (step < st.last_refresh_step) return true;
  if (step - st.last_refresh_step >= static_cast<std::uint64_t>(st.interval_steps)) return true;
  const double lim2 = max_disp * max_disp;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3 ref = far_centre(i);
    const Vec3 d = min_image(s.position_m[i] - ref, model.lx_m, model.ly_m);
    if (dot(d, d) > lim2) return true;
  }
  return false;
}

bool ElectrostaticsTerm::Impl::check_due(std::uint64_t step, double sum_abs_q) const {
  if (step >= st.next_check_step) return true;
  const double c = opt.error_check_charge_factor;
  if (c <= 0 || st.checks.empty()) return false;
  const double last = st.checks[st.checks.size() - kCheckColumns + kCheckSumAbsCharge];
  if (!(last > 0)) return sum_abs_q > 0;
  const double r = sum_abs_q / last;
  return r >= 1 + c || r * (1 + c) <= 1;
}

Intervals adapt_intervals_apart(Intervals now, double before_fresh_near, double before_held, double after,
                                double tol, double far_widen_rel, std::int64_t max_far_steps,
                                std::int64_t max_near_steps) {
  Intervals next = now;
  if (std::max(before_fresh_near, before_held) > tol) {
    // The held forces carry the stale far cache too: their error is read
    // as far² + near², the near part (linear in the near interval)
    // halving with it. When halving the near interval alone would bring
    // them back within 0.9 of the tolerance, the far interval stays:
    // halving it buys little (with its rate the stale cache's error grows
    // slower than its age: 2.6e-3 at 64 steps, 3.4e-3 at 128 on the
    // saturated bed) and, once halved, it did not widen again
    // (docs/charging.md, "Halving the far interval only when it helps").
    const double near_part2 = std::max(0.0, before_held * before_held - before_fresh_near * before_fresh_near);
    const bool near_alone = before_held > tol &&
                            before_fresh_near * before_fresh_near + 0.25 * near_part2 <= 0.81 * tol * tol &&
                            before_fresh_near <= 0.9 * tol;
    if (before_fresh_near > 0.5 * tol && !near_alone) next.far_steps = std::max<std::int64_t>(1, now.far_steps / 2);
    if (before_held > tol) next.near_steps = std::max<std::int64_t>(1, now.near_steps / 2);
  } else {
    if (before_fresh_near < far_widen_rel * tol && after < 0.5 * tol)
      next.far_steps = std::min<std::int64_t>(max_far_steps, 2 * now.far_steps);
    if (before_held < 0.5 * tol && after < 0.5 * tol)
      next.near_steps = std::min(max_near_steps, 2 * now.near_steps);
  }
  next.near_steps = std::min(next.near_steps, next.far_steps);
  return next;
}

void ElectrostaticsTerm::Impl::check_and_adapt(const GrainState& s, std::uint64_t step, double t_s,
                                               double sum_abs_q) {
  // Called at a due refresh: the stale cache gives the worst error of the
  // interval, the fresh one the error of the near/far split itself.
  const ElectrostaticsResult ref = evaluate_direct(s, model);
  std::vector<Vec3> f, t;
  // Two stale errors: the near zone evaluated now over the stale far cache,
  // and the held forces (near zone as old as its interval, extrapolated).
  // Both as the run would apply them at this step without the refresh: with
  // the charges changed since the last evaluation already followed.
  if (st.near_valid && opt.near_charge_updates) correct_for_charge_changes(s, false, tau_at(step));
  double before_fresh_near = 0, before_held = 0;
  if (st.near_valid) {
    std::vector<Vec3> held(s.size()), held_t(s.size());
    applied(step, s.size(), held, held_t, false);
    add_inner_change(s, held, held_t);
    before_held = rms_relative_error(held, ref.force_N);
  }
  if (st.cache_valid) {
    evaluate_near_far(s, f, t, tau_at(step));
    before_fresh_near = rms_relative_error(f, ref.force_N);
  }
  const double before = std::max(before_fresh_near, before_held);
  refresh(s, step);
  evaluate_near_far(s, f, t);
  const double after = rms_relative_error(f, ref.force_N);
  st.error_before_refresh = before;
  st.error_after_refresh = after;
  st.error_max = std::max({st.error_max, before, after});
  ++st.error_checks;
  const double tol = opt.tolerance;
  if (after > tol) {
    // The split itself is too coarse: widen the near zone, refresh again.
    const double cap = 0.5 * std::min(model.lx_m, model.ly_m) * 3.0;
    if (st.near_cutoff_m * 1.5 > cap)
      throw RuntimeError("electrostatics.tolerance = " + num(tol) +
                         " cannot be met: the near_far force error right after a refresh is " +
                         num(after) + " with a near zone of " + num(st.near_cutoff_m) +
                         " m; raise electrostatics.tolerance or use electrostatics.method = direct");
    st.near_cutoff_m *= 1.5;
    refresh(s, step);
  } else if (opt.adapt_intervals_apart) {
    // Each interval by its own error (adapt_intervals_apart, electrostatics.hpp).
    const std::int64_t near_cap =
        std::min<std::int64_t>(opt.max_far_interval_steps, 2 * std::max<std::int64_t>(1, opt.near_interval_steps));
    const Intervals next = adapt_intervals_apart({st.interval_steps, st.near_interval_steps}, before_fresh_near,
                                                 before_held, after, tol, opt.far_widen_rel,
                                                 opt.max_far_interval_steps, near_cap);
    st.interval_steps = next.far_steps;
    st.near_interval_steps = next.near_steps;
  } else if (before > tol) {
    st.interval_steps = std::max<std::int64_t>(1, st.interval_steps / 2);
    st.near_interval_steps = std::max<std::int64_t>(1, st.near_interval_steps / 2);
  } else if (before < 0.5 * tol && after < 0.5 * tol) {
    st.interval_steps = std::min<std::int64_t>(opt.max_far_interval_steps, 2 * st.interval_steps);
    st.near_interval_steps = std::min<std::int64_t>(
        std::min<std::int64_t>(st.interval_steps, 2 * std::max<std::int64_t>(1, opt.near_interval_steps)),
        2 * st.near_interval_steps);
  }
  // While tightened, the next measurement comes error_check_refreshes_when_
  // tightened far intervals later, doubling with every measurement that
  // leaves the intervals as they were (up to error_check_interval_s): soon
  // after a change, rarely once the intervals have settled.
  const bool tightened = st.interval_steps < opt.far_interval_steps ||
                         st.near_interval_steps < std::min(opt.near_interval_steps, opt.far_interval_steps);
  std::uint64_t spacing = check_every;
  if (tightened) {
    int same = 0;
    for (std::size_t r = st.checks.size() / kCheckColumns; r-- > 0 && same < 40;) {
      const double* row = &st.checks[r * kCheckColumns];
      if (row[kCheckFarInterval] != static_cast<double>(st.interval_steps) ||
          row[kCheckNearInterval] != static_cast<double>(st.near_interval_steps))
        break;
      ++same;
    }
    const double sp = static_cast<double>(opt.error_check_refreshes_when_tightened) *
                      static_cast<double>(st.interval_steps) * std::ldexp(1.0, same);
    spacing = sp < static_cast<double>(check_every) ? static_cast<std::uint64_t>(sp) : check_every;
  }
  st.next_check_step = step + spacing;
  st.checks.insert(st.checks.end(),
                   {static_cast<double>(step), t_s, before, after, before_fresh_near, before_held, static_cast<double>(st.interval_steps),
                    static_cast<double>(st.near_interval_steps), st.near_cutoff_m, sum_abs_q});
}

}  // namespace selfcharge::dem
