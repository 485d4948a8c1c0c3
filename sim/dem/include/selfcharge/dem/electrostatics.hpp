#pragma once
// Electrostatics of the charge model (paper Eq. 1 and Methods; docs/design.md §6).
//
// Sources: six permanent point charges q_ik per grain at r_ik = x_i + R_d,i a_ik
// (a_ik the space-frame domain axes, +x −x +y −y +z −z in the body frame) and
// one induced point dipole p_i at each centre. Periodic copies: the paper's
// 3×3 sum ("8 copies in the horizontal plane"), read here as centred on the
// nearest image of each pair: grain j is seen from i at d_ij = minimum image
// of x_j − x_i plus the nine shifts {−L, 0, L}² (a grain also sees its own
// eight copies). Centring on the nearest image keeps the sum translation
// invariant; the reading "the cell as stored" would make forces jump whenever
// any grain crosses a cell face.
//
// Induction (Eq. 1): p⁰_i = α_i E⁰_i, α_i = χe R_d,i³ / k_e, E⁰_i the field at
// i's centre from the permanent charges of every other grain and image; then
// `dipole_iterations` Jacobi sweeps of secondary-dipole feedback (paper: two),
// p^(m+1) = α (E⁰ + T p^(m)), i.e. increments p'_m = (αT)^m α E⁰ and
// p = Σ_{m=0..n} p'_m.
//
// One total energy (no separate compensation term):
//   U = U_qq − ½ Σ_i p_i · E⁰_i,  U_qq = ½ Σ k q q' / sqrt(r² + ε²),
// which is −½ E⁰·(α + αTα + … + α(Tα)ⁿ)E⁰, the polarisation energy of the
// truncated series. Its exact gradient (with T symmetric):
//   dU = dU_qq − dE⁰·p − ½ Σ_{a+b≤n−1} p'_a · dT · p'_b,
// so the force on a permanent charge is q (E_perm + E_dip[p]) (the field of
// the other grains' charges and of their dipoles p), the force on grain i's
// dipole is (p_i·∇)E⁰ + Σ_b (Σ_{a≤n−1−b} p'_a,i · ∇) E_dip[p'_b], and the
// torque comes from the permanent charges only: the induced dipole is slaved
// to the field and exerts no torque (paper Methods). For a slaved dipole
// (p·∇)E already contains the work of polarising it (F = −∇(−½ αE²)), which
// is the paper's "first energy compensation term"; a second term on top would
// count it twice.
//
// The induced charge on a domain pair is δ_ik = p_i · a_ik / (2 R_d,i)
// (charge.hpp uses it at neutralisation).
//
// Methods (ElectrostaticsOptions::method):
//  - direct: every source of every grain × 9 cells at every evaluation; the
//    reference and test oracle, O(36 · 9 N²).
//  - near_far: pairs whose centres were closer than near_cutoff_rel · D̄ at the
//    last far refresh are summed exactly (near list, images kept as lattice
//    shifts); the rest (the far zone) is evaluated at the refresh as a field
//    E, gradient G and Hessian H at each grain's centre and applied until
//    the next refresh through the target's monopole, dipole and quadrupole
//    (far_target_quadrupole), F = Q E + G d + ½ Σ_k q_k H:s_k s_k,
//    τ = d × E + Σ_k q_k s_k × (G s_k + ½ H:s_k s_k), with the centre moved
//    by a second-order Taylor step (monopole and dipole, first order, when
//    the option is off). The far sources are multipoles: every grain's six
//    charges to octupole about its centre (induced dipoles exact) for every
//    grain's nearest image, and for the eight other copies, beyond an
//    opening radius max(r_cell / far_theta, cutoff + r_cell), the
//    cells of a three-level grid (finest about far_cell_rel · D̄, each cell
//    2×2×2 of the next finer), to octupole. The 3×3 window of a target has
//    its seam at x_i ± L/2 (wrapped): a cell cut by it is split into its two
//    sides (prefix sums over its grains sorted by x, or by y), each with one
//    nearest-image wrap; cells cut along both axes descend. Grain copies are
//    taken exactly as the direct sum takes them (own nearest image, the same
//    cutoff test as the near list), so near and far zones partition the
//    direct sum. The far field is refreshed every `interval` steps, or
//    earlier when a grain has moved far_max_displacement_rel · R̄ since the
//    last refresh; in between it is applied with its first-order time
//    derivative from the far sources' motion at the refresh (far_rate: the
//    same pass over the charges' moment rates). The near zone every
//    near_interval_steps, the forces and torques in between applied with
//    their own rate from a second evaluation on the configuration predicted
//    half an interval ahead (near_rate), or extrapolated linearly from the
//    last two near evaluations when both saw the same far cache
//    (near_extrapolate), held otherwise; with near_inner_rel, the inner
//    pairs' forces (charges and the held dipoles) follow the grains' motion
//    at every step in between.
//    Charges changed by neutralisation between evaluations reach
//    the held forces at once: exactly in the changed grains' near zones
//    (near_charge_updates) and through the changed grains' Δq multipoles in
//    every target's far cache (far_charge_updates). The term measures its
//    RMS relative force error against the
//    direct sum every error_check_interval_s at a far refresh (the first
//    after one initial far interval, so short runs measure too): "before" is the
//    larger of the applied (extrapolated) forces and the old far cache with
//    an exact near zone, "after" the fresh evaluation. When "after" exceeds
//    the tolerance the near zone is widened by 1.5; otherwise each interval
//    follows its own error (adapt_intervals_apart below): the far interval
//    halves when the stale far cache errs by more than half the tolerance
//    (unless halving the near interval alone would do) and
//    doubles below a quarter, the near interval halves when the held forces
//    err by more than the tolerance and doubles below half (up to their
//    maxima); it throws RuntimeError when the tolerance cannot be met.
// A scene with no charge pays one O(6N) scan per step; χe = 0 skips all
// induction passes.
#include <cstdint>
#include <memory>
#include <span>
#include <variant>
#include <vector>

#include "selfcharge/dem/config.hpp"
#include "selfcharge/dem/simulation.hpp"
#include "selfcharge/dem/vec3.hpp"

namespace selfcharge::dem {

// The fixed parameters of the model for one scene.
struct ElectrostaticsModel {
  double lx_m = 0, ly_m = 0;       // periodic lengths
  std::vector<double> rd_m;        // domain radius per grain
  std::vector<double> alpha;       // χe R_d³ / k_e per grain (C·m per V/m)
  double softening_m = 0;          // ε of the charge–charge kernel
  int dipole_iterations = 2;
};
// From the config and the built grains (domain radii from charge.hpp).
ElectrostaticsModel make_electrostatics_model(const DemConfig& cfg, const GrainState& s,
                                              double radius_mean_m);

// One full evaluation.
struct ElectrostaticsResult {
  std::vector<Vec3> force_N, torque_Nm;
  std::vector<Vec3> dipole_Cm;  // induced dipoles p_i
  std::vector<Vec3> field_V_m;  // E⁰_i at the centres (permanent charges of others)
  double energy_J = 0;          // U (see above)
};
// The reference: direct sum over all sources × 9 cells.
ElectrostaticsResult evaluate_direct(const GrainState& s, const ElectrostaticsModel& m);

// sqrt(Σ|F − F_ref|² / Σ|F_ref|²) over grains (0 when F_ref is all zero).
double rms_relative_error(std::span<const Vec3> f, std::span<const Vec3> f_ref);

// How one error measurement adapts the far and near intervals
// (ElectrostaticsOptions::adapt_intervals_apart). before_fresh_near: the
// near zone evaluated fresh over the stale far cache; before_held: the held
// near forces (they carry the stale far cache too); after: right after the
// refresh. Over the tolerance (the larger "before" above tol) the near
// interval halves when the held forces exceed tol, and the far one when its
// stale cache exceeds tol / 2 — unless halving the near interval alone
// would bring the held forces within 0.9 tol, reading their error as
// far² + near² with the near part halving (and the stale far part itself
// ≤ 0.9 tol). Within it, the far interval doubles when its stale cache errs
// by less than far_widen_rel · tol, the near one when the held forces err by
// less than tol / 2 (both only with after < tol / 2), up to the maxima;
// the near interval never exceeds the far one.
struct Intervals {
  std::int64_t far_steps = 0, near_steps = 0;
};
Intervals adapt_intervals_apart(Intervals now, double before_fresh_near, double before_held, double after,
                                double tol, double far_widen_rel, std::int64_t max_far_steps,
                                std::int64_t max_near_steps);

// Everything an exact resume of the term needs, as plain data (the run
// driver stores it in its checkpoint and gives it back before continuing).
// Vectors are per grain, flattened in grain order.
struct ElectrostaticsState {
  std::int64_t method = 0;                 // resolved ElectrostaticsMethod (direct/near_far)
  std::int64_t cache_valid = 0;            // near_far: far cache holds a refresh
  std::uint64_t last_refresh_step = 0;
  std::int64_t interval_steps = 0;         // current far-refresh interval
  double near_cutoff_m = 0;                // current near-zone radius
  std::uint64_t next_check_step = 0;       // first step of the next error measurement
  double error_after_refresh = 0, error_before_refresh = 0, error_max = 0;
  std::int64_t error_checks = 0, refreshes = 0;
  std::vector<double> dipole_Cm;           // 3 per grain: p of the last evaluation
  std::vector<double> far;                 // far cache, one row per grain (src/electrostatics/far_cache.hpp)
  std::vector<std::int64_t> near_offset;   // CSR over targets (n + 1)
  std::vector<std::int64_t> near_source;   // j * 25 + (tx + 2) * 5 + (ty + 2)
  std::int64_t near_interval_steps = 1;    // current near-zone interval
  std::int64_t near_valid = 0;             // `held` holds an evaluation
  std::uint64_t last_near_step = 0;
  std::vector<double> held;                // 6 per grain: force (3), torque (3) of the last near evaluation
  double held_energy_J = 0;
  // The near evaluation before it (near_extrapolate: the linear
  // extrapolation of the held forces; kept only with that option, and only
  // when no far refresh came between the two).
  std::int64_t prev_valid = 0;
  std::uint64_t prev_near_step = 0;
  std::vector<double> held_prev;           // 6 per grain
  double held_prev_energy_J = 0;
  // near_rate: the held forces' time derivative per step (6 per grain) and
  // the energy's, from the evaluation on the predicted configuration (empty
  // when off or not yet evaluated).
  std::vector<double> held_rate;
  double held_rate_energy_J = 0;
  double energy_J = 0;                     // energy() at the export
  // Domain charges the held forces were made with (6 per grain): charges
  // changed since (neutralisation) are corrected for in the held forces.
  std::vector<double> held_charges_C;
  // One row per error measurement (kCheckColumns): step, time (s), RMS
  // relative force error just before (the larger of the next two) and right
  // after the refresh, before it with the near zone evaluated fresh and with
  // the held near forces, the far and near intervals and
  // near cutoff it left, and the bed's Σ|q| (C) at it.
  std::vector<double> checks;
  // far_image_flips: the pairs (i < j) that may change their nearest image
  // before the next refresh (their separation within the grains' allowed
  // motion of ±L/2 in x or y at the refresh), each as i · N + j, by their
  // distance from a flip, and the
  // image shift their far fields now carry, (sx + 2) · 5 + (sy + 2) of the
  // nearest image's lattice offset from the continuous separation.
  std::vector<std::int64_t> flip_pair;
  std::vector<std::int64_t> flip_shift;
  std::vector<double> flip_margin_m;       // their distance from a flip at the refresh, ascending
  double flip_reach_m = 0;                 // twice the largest displacement since the refresh, so far
  // Per grain (9): E⁰ at the centre (3) and the total field gradient there
  // (6: xx yy zz xy xz yz) of the last near evaluation, kept up to date with
  // charge changes so that the induced dipoles can follow them.
  std::vector<double> near_fields;
  // far_rate: the far cache's time derivative (same layout as `far`, per
  // second; empty when off).
  std::vector<double> far_rate;
  // near_inner_rel: the inner pairs of the last near evaluation (CSR over
  // targets, codes as near_source) and the grains' geometry then (21 per
  // grain: centre, unwrapped as the near list's, and the six domain offsets).
  std::vector<std::int64_t> inner_offset;
  std::vector<std::int64_t> inner_source;
  std::vector<double> inner_geometry;
};
inline constexpr std::size_t kCheckColumns = 10;

// The fields of ElectrostaticsState for the checkpoint writer and reader,
// in writing order: adding a piece of state is one line here (and one
// member above). Scalars are written as attributes of the state's group,
// vectors as datasets with units and long_name. `optional`: absent from
// checkpoints written before the field was kept; a reader leaves it at its
// default (the term rebuilds it). `columns` > 0: a 2-D dataset of rows of
// that many columns.
struct ElectrostaticsStateField {
  using Member = std::variant<std::int64_t ElectrostaticsState::*, std::uint64_t ElectrostaticsState::*,
                              double ElectrostaticsState::*, std::vector<double> ElectrostaticsState::*,
                              std::vector<std::int64_t> ElectrostaticsState::*>;
  const char* name;
  Member member;
  const char* units;
  const char* long_name;
  bool optional = false;
  std::size_t columns = 0;
};
std::span<const ElectrostaticsStateField> electrostatics_state_fields();
// The columns of a row of ElectrostaticsState::checks.
enum CheckColumn : std::size_t {
  kCheckStep = 0,
  kCheckTime = 1,
  kCheckBefore = 2,            // the larger of the next two
  kCheckAfter = 3,
  kCheckBeforeFreshNear = 4,   // near zone evaluated now over the stale far cache
  kCheckBeforeHeld = 5,        // the held near forces
  kCheckFarInterval = 6,       // intervals and near cutoff it left
  kCheckNearInterval = 7,
  kCheckNearCutoff = 8,
  kCheckSumAbsCharge = 9,      // the bed's Σ|q| (C)
};

class ElectrostaticsTerm : public ForceTerm {
 public:
  // dt_s: the simulation step (turns error_check_interval_s into steps).
  ElectrostaticsTerm(const DemConfig& cfg, ElectrostaticsModel model, double radius_mean_m,
                     double dt_s);
  ~ElectrostaticsTerm() override;

  // Without a step number (a stand-alone evaluation): full refresh, no
  // error check; the same as the direct sum for direct.
  void add_forces(const GrainState& state, double t_s, std::span<Vec3> force_N,
                  std::span<Vec3> torque_Nm) override;
  void add_forces_at_step(const GrainState& state, std::uint64_t step, double t_s,
                          std::span<Vec3> force_N, std::span<Vec3> torque_Nm) override;
  // U of the last evaluation (near_far: near zone now + far zone at the refresh).
  double energy(const GrainState& state) const override;

  // Induced dipoles p_i of the last evaluation (zero before the first one).
  const std::vector<Vec3>& induced_dipoles_Cm() const;
  const ElectrostaticsModel& model() const;
  ElectrostaticsMethod method() const;  // resolved: kDirect or kNearFar
  double tolerance() const;
  // Measured RMS relative force errors against the direct sum (near_far; 0
  // for direct, which is the reference): the last measurement right after a
  // refresh and just before one, and the largest of all so far.
  double error_after_refresh() const;
  double error_before_refresh() const;
  double measured_rel_force_error() const;
  std::int64_t error_checks() const;
  // Every measurement so far, kCheckColumns per row (ElectrostaticsState::checks).
  std::span<const double> check_history() const;
  std::int64_t refreshes() const;
  std::int64_t interval_steps() const;
  double near_cutoff_m() const;

  ElectrostaticsState export_state() const;
  void import_state(const ElectrostaticsState& st);

  // Wall time spent in each part of add_forces_at_step since construction
  // (omp_get_wtime; not checkpointed): far refreshes with their error
  // measurements, near evaluations, the corrections for charges changed by
  // neutralisation, and the per-step application of the held forces.
  struct Timings {
    double refresh_s = 0, check_s = 0, near_s = 0, charge_updates_s = 0, apply_s = 0, image_flips_s = 0;
    std::int64_t near_evaluations = 0, charge_update_calls = 0;
    std::int64_t image_flips = 0;  // pairs whose nearest-image flip the far cache followed (far_image_flips)
  };
  const Timings& timings() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace selfcharge::dem
