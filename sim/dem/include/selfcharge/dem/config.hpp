#pragma once
// Configuration of a DEM run (the paper's Methods; docs/contract.md `selfcharge dem`).
// Options are aggregates with in-class defaults that are the paper's values,
// each with `bool IsValid(std::string* error) const` (Ceres style). SI units
// throughout; the unit is in every name. The TOML reader is config_toml.cpp
// (the only translation unit that sees toml++).
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>
#include <utility>

#include "selfcharge/dem/vec3.hpp"

namespace selfcharge::dem {

// How the paper's "area 10 R̄ × 10 R̄" is read (docs/design.md §6). Taken literally
// a 1000-grain bed is a 35-diameter column, while the experiment's bed is
// "about 9 diameters" deep and the 4000-grain pattern runs use 20 × 20
// diameters (~9 deep): so the default reads R̄ as a typo for the diameter.
enum class BoxReading {
  kDiameters,     // lx = ly = 10 D̄ = 20 R̄ (default; 15 mm for R̄ = 0.75 mm)
  kRadiiLiteral,  // lx = ly = 10 R̄ (the text as printed; 7.5 mm)
  kExplicit,      // lx_m / ly_m given in the config
};
const char* to_string(BoxReading r);

struct BoxOptions {
  BoxReading reading = BoxReading::kDiameters;
  double lx_m = 0.015;  // periodic length in x (m)
  double ly_m = 0.015;  // periodic length in y (m)
  bool bottom_wall = true;  // false: free space below, no wall, no kicks
  bool IsValid(std::string* error) const;
};

// The generated bed (used when no explicit [[grain]] scene is given).
struct BedOptions {
  int grains = 1000;              // paper: 10^3 grains
  double radius_mean_m = 0.00075; // paper: R̄ = 0.75 mm
  double radius_sd_rel = 0.10;    // paper: Gaussian, sd 10% of R̄; truncated to R > 0
  double density_kg_m3 = 2400.0;  // paper: glass, 2.4 g/cm³
  // Initial placement: a jittered cubic lattice with this spacing in units of
  // the largest drawn diameter, from which the grains are dropped from rest.
  double lattice_spacing_rel = 1.05;
  bool IsValid(std::string* error) const;
};

// Contact law (Walton & Braun 1986 normal; Cundall & Strack 1979 tangential).
struct ContactOptions {
  // The paper's k_l = 0.07, k_u = 0.08 read as N/mm (70, 80 N/m): read as N/m
  // the grains would sag under their own weight (docs/design.md §6; docs/dem.md,
  // "The model and the readings taken", Units reading).
  double k_load_N_m = 70.0;    // Walton–Braun loading stiffness k_l
  double k_unload_N_m = 80.0;  // Walton–Braun unloading stiffness k_u; e = sqrt(k_l/k_u)
  double friction = 0.4;       // paper: kinetic friction coefficient (Coulomb cap)
  // Tangential spring k_t = kt_over_kl · k_l. 2/7 makes the tangential
  // (stick) oscillation of a sphere as fast as the normal one (Schäfer,
  // Dippel & Wolf 1996), so the dt chosen for the normal contact resolves it.
  double kt_over_kl = 2.0 / 7.0;
  // Viscous damping of the tangential spring, as a fraction of critical
  // damping of the stick oscillation. 0 (default): the paper names no such
  // term; only Coulomb sliding and Walton–Braun hysteresis dissipate.
  double tangential_damping_ratio = 0.0;
  bool IsValid(std::string* error) const;
  double restitution() const;  // sqrt(k_l / k_u)
};

// When a grain touching the bottom gets the kick velocity V, and how much
// (paper: "Any grain that hits the bottom acquires additional upward energy
// defined by a kick velocity V = 2.7 sqrt(2 g R̄) ẑ ... which maintains the
// granular bed in a collisional state"). docs/design.md §6; docs/dem.md, Kick rule.
enum class KickMode {
  // After each step, every grain that overlaps the bottom wall and has
  // v_z < V gets v_z = V (v_x, v_y and spin are kept). The floor acts like a
  // plate moving up at V: a grain leaves with at least V however it arrived,
  // and grains resting on the floor (after settling) are kicked too.
  // It does not fluidise the 1000-grain bed (docs/dem.md, the bed-state table).
  kSetOnTouch,
  // When a wall collision ends (the Walton–Braun force returns to zero),
  // v_z <- max(u, V), u the outgoing speed (KickRestitution).
  kMaxOnRelease,
  // At release v_z <- u + V: the kick adds V to the rebound the contact
  // gives, u = e·|v_in| (the paper's "additional" read as added speed). Not
  // the default: its energy per kick grows with the impact (a lone grain's
  // fixed point is V/(1 − e)), and the paper's charging bed reached the
  // overlap guard with it (docs/dem.md, the bed-state table).
  kAdditive,
  // Default. At release v_z <- sqrt(u² + V²): every kick adds exactly
  // ½ m V² of energy (the paper's "additional upward energy" read
  // literally). Default because no reading reaches the paper's collisional
  // bed, and this one is the literal text with a bounded energy input
  // (docs/dem.md, the bed-state table).
  kQuadrature,
  // quadrature, and a floor contact that lasts is one hit per collision
  // duration t_c = π/(2ω_l) + π/(2ω_u) (ω = sqrt(k/m_i), the duration of that
  // grain's isolated floor collision). A wall contact is kicked,
  // v_z <- sqrt(max(v_z, 0)² + V²), at its release if that comes first (an
  // ordinary collision: exactly quadrature), else when it has lasted t_c,
  // and then once per further t_c while it lasts; a release after the
  // contact's first kick ends a hit already counted and does not kick. The
  // paper's "any grain that hits the bottom" read as "any grain at the
  // bottom, once per collision time": grains pressed to the floor by the bed
  // above are kicked, which the release readings never do after the start.
  // ½ m V² per kick from rest. The contact's age and kicked flag are contact
  // history (ContactHistory, checkpointed).
  kQuadratureLasting,
};
// The outgoing speed u a release kick (max_on_release, additive, quadrature)
// starts from.
enum class KickRestitution {
  // Default. u = the grain's upward speed at the step its wall force returns
  // to zero: the contact's own outgoing speed, e·|v_in| for an isolated
  // impact, and whatever the grain's neighbours did to it during the contact
  // in a dense bed (the kick then only adds to the physics, never replaces it).
  kContact,
  // u = e·|v_in| with e = sqrt(k_l/k_u) of the Walton–Braun law and |v_in|
  // the impact speed the contact's largest overlap implies for an isolated
  // grain, |v_in| = δ_max sqrt(k_l/m) (½ m v² = ½ k_l δ_max²). Equal to
  // kContact for an isolated impact without gravity; it ignores the rest of
  // the bed during the contact.
  kWaltonBraun,
};
const char* to_string(KickRestitution r);
const char* to_string(KickMode m);
// The reading named s (to_string's names); false for an unknown name.
bool kick_mode_from_string(std::string_view s, KickMode& m);

enum class StopWhen { kEnd, kRateKnown };
const char* to_string(StopWhen s);

struct RunOptions {
  bool settle = true;    // settling phase without kicks first
  bool kick = true;      // the bottom wall kicks after settling
  double t_end_s = 10.0; // simulated time after settling
  Vec3 gravity_m_s2{0.0, 0.0, -9.81};
  std::uint64_t seed = 1;
  // Time step. 0: automatic, the contact duration of the lightest pair of
  // grains divided by 1.02 · min_steps_per_collision (paper: "over 10^2 steps
  // per collision"; the 2% margin keeps the discrete count ≥ 100). A given
  // dt_s is rejected when a collision would take fewer steps than that.
  double dt_s = 0.0;
  int min_steps_per_collision = 100;
  // Settling ends when the fastest grain is slower than settle_speed_ratio · V
  // (paper: "velocities become negligibly small (kick velocity/10^3)") or at
  // settle_max_s (paper: "We wait five seconds").
  double settle_max_s = 5.0;
  double settle_speed_ratio = 1e-3;
  double settle_check_interval_s = 0.01;
  // Settling with a global viscous damping at this rate (1/s): after every
  // settling step v and ω are multiplied by exp(−rate·dt); 0 turns it off.
  // Kicks and the agitated phase never see it. 50 by default: without it the
  // paper's contact law (elastic Walton–Braun reloading, undamped tangential
  // spring) keeps a resting bed ringing, settle_speed_ratio is never met and
  // settle_max_s ends settling (docs/dem.md, "The model and the readings
  // taken", Settling).
  double settle_damping_per_s = 50.0;
  KickMode kick_mode = KickMode::kQuadrature;  // docs/dem.md, the bed-state table
  KickRestitution kick_restitution = KickRestitution::kContact;
  // Grains in lasting floor contact never "release": with a release reading
  // (max_on_release, additive, quadrature) every grain touching the floor when
  // kicks start gets one kick from u = max(v_z, 0), which sets the settled bed
  // in motion; afterwards every release counts. false: no such kick.
  bool kick_resting_at_start = true;
  // V = kick_factor · sqrt(2 g R̄); 2.7 is the paper's. Which factor makes the
  // bed collisional: docs/dem.md, "The collisional bed (summary)"
  // (sample_data/dem_collisional.toml).
  double kick_factor = 2.7;
  double kick_speed_m_s = 0.0; // > 0 overrides the formula (e.g. in microgravity)
  // Overlap guard: the run stops with a RuntimeError when any overlap exceeds
  // this fraction of the smaller radius of the contact (the linear contact
  // law and the dt choice assume small overlaps; the overlaps seen: docs/dem.md,
  // "The model and the readings taken", Overlap guard).
  double overlap_guard_rel = 0.25;
  // When a charging run ends. kEnd: at t_end_s. kRateKnown: as soon as the
  // quantity the run is for is measured (t_end_s stays the cap): the growth
  // of log10 q̄ fitted with a 95% half-width <= stop_rate_rel of the rate and
  // followed by stop_flat_s of saturation (q̄ changing by <= stop_flat_decades
  // over it), or a decay measured to that precision or by stop_decay_decades,
  // or q̄ flat over 2 stop_flat_s without a growth region. Checked every
  // stop_check_interval_s of agitation (docs/dem.md, "Runs that stop when
  // their rate is known").
  StopWhen stop_when = StopWhen::kEnd;
  double stop_rate_rel = 0.1;
  double stop_flat_s = 0.2;
  double stop_flat_decades = 0.1;
  double stop_decay_decades = 1.0;
  double stop_check_interval_s = 0.05;
  bool IsValid(std::string* error) const;
};

struct NeighbourOptions {
  // Verlet skin in units of R̄: lists hold pairs closer than R_i + R_j + skin
  // and are rebuilt (from a cell grid, O(N)) when a grain has moved skin/2.
  double skin_rel = 0.3;
  bool IsValid(std::string* error) const;
};

struct OutputOptions {
  double sample_interval_s = 1e-3;     // time series (HDF5 /timeseries)
  double snapshot_interval_s = 0.05;   // H5MD particle frames
  double checkpoint_interval_s = 0.25; // checkpoint.h5 (simulated time)
  bool IsValid(std::string* error) const;
};

// How the run is executed; never changes results (they are bit-identical for
// any thread count, see simulation.cpp).
struct ExecutionOptions {
  // Loops run on OpenMP threads only for at least this many grains. 5000: the
  // paper's 1000- and 4000-grain beds run on one thread, where 2 threads gave
  // no consistent gain (docs/dem.md, "Benchmark: selfcharge vs LAMMPS"); sweeps
  // parallelise over runs instead (docs/design.md §8). `selfcharge dem
  // --threads N` with N > 1 sets this to 0.
  int parallel_min_grains = 5000;
  bool IsValid(std::string* error) const;
};

// Where each grain's six charge domains sit (docs/design.md §6). The paper puts
// them at R_d = 2/3 R̄ for every grain; with a 10% Gaussian radius a
// 1000-grain bed then holds a grain with R < R_d about one time in three, its
// domains outside its surface, and two touching domains can nearly coincide.
enum class DomainRadius {
  // Default. R_d = domain_radius_rel · R̄ for every grain, as the paper says,
  // and the generated radius distribution truncated at R ≥ radius_min_rel · R̄
  // (0.75: 2.5 σ below the mean, 0.6% of the Gaussian redrawn), so a domain is
  // at least R̄/12 inside its grain's surface. Explicit scenes with a grain of
  // R ≤ R_d are refused.
  kMeanTruncated,
  // R_d,i = domain_radius_rel · R_i: domains always a third of the radius
  // inside the surface; the radius distribution is not truncated.
  kScaledPerGrain,
};
const char* to_string(DomainRadius r);

// When a geometric touch counts as the paper's "moment when two grains first
// touch" (neutralisation is applied "only" then, "to prevent spurious
// repetition"). A dense bed's contacts open by nanometres and close again; such
// a re-touch is counted but does not neutralise.
enum class FirstTouchRule {
  // Default. A pair is armed again once its surface gap has exceeded
  // separation_gap_rel · min(R_i, R_j) since it last touched. The default
  // gap, 0.25, is a reading chosen by measurement: on the paper's bed it is
  // the measured gap at which small χe decays and χe ≥ 0.6 grows at a few
  // decades per second, as the paper's Fig. 2b, c; at 0.05 (the earlier
  // default) every χe grows, at tens of decades per second
  // (docs/studies/time_scale.md, "The default").
  kGap,
  // A pair is armed again once it has been apart for separation_time_s.
  kTimeApart,
  // Once per encounter: a pair is armed again only after it has left each
  // other's neighbourhood, its surface gap beyond encounter_gap_D mean
  // diameters (a pair that stays neighbours in the dense bed neutralises
  // once; docs/charging.md, "First touch"; docs/studies/time_scale.md).
  kEncounter,
};
const char* to_string(FirstTouchRule r);

// The charge model (paper Eq. 1–2 and Methods; docs/design.md §6). Errors name the
// field as `charging.<name>`.
struct ChargingOptions {
  // Polarizability χe of Eq. 1, p = χe R_d³ E / k_e; in [0, 1] (paper).
  double chi_e = 1.0;
  // Neutralisation efficiency η of Eq. 2; in [0, 1] (paper). η = 0 leaves every
  // charge unchanged.
  double eta = 1.0;
  // Initial domain charges after settling: uniform in [−a, a], a in pC
  // (paper: [−10⁻², 10⁻²] pC), counter-based in (seed, grain, domain).
  double initial_charge_pC = 0.01;
  // Seed of the initial charges (0: run.seed). A sweep's points share one
  // settled bed (run.seed) and draw their own charges with this.
  std::uint64_t initial_charge_seed = 0;
  DomainRadius domain_radius = DomainRadius::kMeanTruncated;
  double domain_radius_rel = 2.0 / 3.0;  // R_d / R̄ (or / R_i); paper: 2/3
  double radius_min_rel = 0.75;          // truncation of generated radii (kMeanTruncated)
  // Plummer softening of the charge–charge kernel, k q q' / sqrt(r² + ε²),
  // ε = softening_rel · R̄. Guards the near-singular case of two touching
  // domains (finite force when they coincide); at the typical 0.5 mm between
  // touching domains it changes the force by ~1.5 ε²/r² ≈ 3·10⁻⁴.
  double softening_rel = 0.01;
  // Jacobi sweeps of secondary-dipole feedback after p⁰ = α E⁰ (paper: two).
  int dipole_iterations = 2;
  FirstTouchRule first_touch = FirstTouchRule::kGap;
  double separation_gap_rel = 0.25;  // kGap: gap / min(R_i, R_j)
  // The config text sets separation_gap_rel itself (a resume of a checkpoint
  // from before the checkpoints recorded the gap trusts a given value only).
  bool separation_gap_given = false;
  double separation_time_s = 1e-4;   // kTimeApart
  double encounter_gap_D = 1.5;      // kEncounter: surface gap / mean diameter D̄
  bool IsValid(std::string* error) const;
  // True when the model can change anything: χe > 0 or η > 0.
  bool active() const { return chi_e > 0.0 || eta > 0.0; }
};

// How fields and forces are evaluated (electrostatics.hpp).
enum class ElectrostaticsMethod {
  kAuto,     // Default: direct below direct_max_grains grains, near_far above.
  kDirect,   // Reference: every charge and dipole × 9 cells, every step.
  kNearFar,  // Exact near zone every step + far zone refreshed at an interval.
};
const char* to_string(ElectrostaticsMethod m);

struct ElectrostaticsOptions {
  ElectrostaticsMethod method = ElectrostaticsMethod::kAuto;
  int direct_max_grains = 64;
  // Bound on the RMS relative force error of near_far against the direct sum,
  // measured during the run (electrostatics.hpp). 1e-2 by default: above the
  // direct sum's own jumps when a pair's nearest image flips and the far
  // zone's expansion error (docs/charging.md, "Options and their measurements").
  double tolerance = 1e-2;
  // Near zone: grain pairs (and periodic images) whose centres are closer
  // than near_cutoff_rel · D̄ at the last far refresh, exact every step.
  double near_cutoff_rel = 3.0;
  // The far cache follows the pairs whose nearest image flips between
  // refreshes (a pair's separation crossing ±L/2 in x or y swaps the copy at
  // one end of its 3×3 window for one at the other): the swapped copies'
  // fields go into both grains' far rows and held forces at the step of the
  // flip. The flips since the refresh are the largest part of the stale far
  // cache's error, and following them halves it; off by default because
  // the intervals the run adapts to stay the same (the saturated bed's
  // refreshes are forced by far_max_displacement_rel), so it only costs
  // (docs/charging.md, "Options and their measurements").
  bool far_image_flips = false;
  // Initial far-refresh interval (steps); the run adapts it, up to
  // max_far_interval_steps (docs/charging.md, "Options and their measurements").
  int far_interval_steps = 256;
  int max_far_interval_steps = 1024;
  // The near zone too may be evaluated every near_interval_steps only, its
  // forces held in between (multiple time stepping); 1: every step. Kept
  // ≤ the far interval; halved with it when the error is too large.
  int near_interval_steps = 32;
  // Between two near evaluations the held forces and torques are
  // extrapolated linearly from the last two (when no far refresh came
  // between them); false: held constant. Off by default: in a charging bed
  // the charges change between any two evaluations, and the part of that
  // change the held forces do not follow (secondary dipoles, far dipole
  // fields) becomes a slope (docs/charging.md, "near_far: what it does").
  bool near_extrapolate = false;
  // The held near forces carry their own first-order time derivative: at
  // each near evaluation the near zone is evaluated a second time on the
  // configuration predicted half a near interval ahead (centres moved by v δ,
  // domains turned by ω δ, the same charges) and the held forces, torques and
  // energy are applied as held + rate · (steps since the evaluation). Unlike
  // near_extrapolate, the slope holds no charge change (only the grains'
  // motion), so a neutralisation between evaluations is not doubled. Costs a
  // second near evaluation per evaluation. Excludes near_extrapolate and
  // near_inner_rel (both already follow part of the same motion). On by
  // default: the held forces stay nearer the direct sum at wider intervals
  // (docs/charging.md, "Options and their measurements").
  bool near_rate = true;
  // Between two near evaluations, domain charges changed by neutralisation
  // are not seen by the held forces; true: the held forces and torques get
  // the exact change of the charge–charge forces (near zone, and the far
  // zone through the target's monopole and dipole) at the step the charges
  // change; the induced dipoles follow at the next near evaluation. false:
  // held as evaluated (docs/charging.md, "Options and their measurements").
  bool near_charge_updates = true;
  // ... and the far zone: true: every target's cached far field (and its
  // held far-zone force) gets the changed grains' Δq at the step the charges
  // change (one multipole per changed grain at every target, nine copies);
  // false: far targets see a change at the next far refresh
  // (docs/charging.md, "Options and their measurements").
  bool far_charge_updates = true;
  // ... and the induced dipoles: grains within this many D̄ (centre to
  // centre) of a grain whose charges changed get Δp = α ΔE⁰ at once, with
  // the forces it makes on their near zone, and every near grain's dipole
  // feels the field gradient of the changed charges (first order: the
  // secondary dipoles of Δp follow at the next near evaluation). 0: the
  // dipoles follow at the next near evaluation only (docs/charging.md,
  // "Options and their measurements"). Needs near_charge_updates.
  double dipole_follow_rel = 1.5;
  // ... and their Δp reach every far target's cached field too (one dipole
  // per followed grain at every target, nine copies). Off by default: it does
  // not widen the intervals and costs CPU (docs/charging.md, "Not done").
  bool far_dipole_updates = false;
  // The far cache also carries its first-order time derivative, from the
  // far sources' motion at the refresh: each grain's charges moving with
  // v + ω × s give moment rates (ḋ = Σ q u, Ṡ and Ȯ likewise, to octupole),
  // summed by the same far pass; between refreshes the cache is applied as
  // cache + rate · (t − t_refresh). The induced dipoles' far fields are held
  // (their rate is not computed). Costs one more far pass per refresh; on by
  // default because the sources' motion is most of a stale cache's error
  // (docs/charging.md, "Options and their measurements").
  bool far_rate = true;
  // How a measurement adapts the two intervals. true: each by its own error —
  // when "before" exceeds the tolerance, the far interval halves if the
  // stale far cache (the near zone evaluated fresh over it) errs by more
  // than half of it (the held forces carry that error too) unless halving
  // the near interval alone would do (adapt_intervals_apart,
  // electrostatics.hpp), and the near
  // interval if the held forces exceed it; within the tolerance, the far
  // interval doubles when the stale cache errs by less than a quarter of it,
  // the near one when the held forces err by less than half. false: both
  // halve when the larger "before" exceeds the tolerance and double when both
  // errors are below half of it, so the far interval follows the near one's
  // pace (docs/charging.md, "Options and their measurements").
  bool adapt_intervals_apart = true;
  // With adapt_intervals_apart, the far interval doubles when the stale far
  // cache errs by less than far_widen_rel · tolerance (and "before" is within
  // the tolerance). 0.25: at 0.5 the far interval swings through the growth
  // and more measurements exceed the tolerance, for little time saved
  // (docs/charging.md, "Options and their measurements").
  double far_widen_rel = 0.25;
  // Inner zone: near pairs whose centres are closer than this many D̄ at a
  // near evaluation have the change of their forces since that evaluation
  // added at every step in between — on the charges from the neighbours'
  // charges and held induced dipoles, on the held dipoles from the
  // neighbours' charges — at the present positions and orientations against
  // those of the evaluation, with the present charges; the rest of the near
  // zone stays held. Touching grains' facing domains are 0.2–0.5 mm apart
  // and turn with the grains: their forces age fastest. 0 (default): off; its
  // small gain spends most of the margin to the tolerance (docs/charging.md,
  // "Options and their measurements").
  double near_inner_rel = 0.0;
  // A far refresh is also forced when a grain has moved this many R̄ since
  // the last one.
  double far_max_displacement_rel = 0.2;
  // Far zone at a refresh: a cell grid of about far_cell_rel · D̄; a cell (or
  // its part on one side of a target's 3×3 window seam) acts through its
  // multipole (to octupole) when its copy is farther than its radius /
  // far_theta and beyond the near zone, grain by grain otherwise (three
  // levels, each cell 2×2×2 of the next finer; far_cell_rel is the finest).
  double far_cell_rel = 2.0;
  double far_theta = 0.2;
  // The opening angle of two of the refresh's far passes, as a multiple of
  // far_theta (capped at 1): the one over the charges' moment rates (the
  // far cache's rate, applied times the cache's age) and the one over the
  // primary induced dipoles. The secondary dipoles' passes open at 2 ×
  // far_theta. 2 (default): cheaper passes for a small error (docs/charging.md,
  // "Options and their measurements").
  double far_rate_theta_rel = 2.0;
  double far_dipole_theta_rel = 2.0;
  // The far field acts on a target's six charges through its monopole and
  // dipole (false) or also its quadrupole, with the field Hessian at the
  // centre, which also carries the Taylor step of the field and gradient to
  // second order (true). The first leaves ~(R_d / r)² of every far pair
  // (docs/charging.md).
  bool far_target_quadrupole = true;
  // Simulated time between two error measurements against the direct sum
  // (one right after a far refresh, one just before the next). Each costs a
  // direct sum: 0.5 s gives 20 in a 10 s run (its cost: docs/charging.md,
  // "Config keys (defaults)").
  double error_check_interval_s = 0.5;
  // A measurement is also due at the next far refresh once the bed's total
  // domain charge Σ|q| has grown or shrunk by this factor since the last
  // one (1: a factor 2), so that the fast growth of a charging bed, which a
  // time spacing alone passes unmeasured, is measured too (docs/charging.md,
  // "near_far: what it does"). 0: off.
  double error_check_charge_factor = 1.0;
  // While the intervals are below their initial values (tightened by a
  // measurement over the tolerance), the next measurement comes this many
  // far intervals later, doubling with each measurement that leaves the
  // intervals unchanged (up to error_check_interval_s): so that they widen
  // again soon after the cause (e.g. the growth) has passed, instead of one
  // error_check_interval_s later, without a direct sum every few refreshes
  // once they have settled.
  int error_check_refreshes_when_tightened = 8;
  bool IsValid(std::string* error) const;
};

// One grain of an explicit scene (docs/contract.md [[grain]]).
struct GrainSpec {
  Vec3 position_m;
  Vec3 velocity_m_s;
  Vec3 angular_velocity_rad_s;       // optional key (not in docs/contract.md)
  double radius_m = 0.00075;
  std::array<double, 6> charges_pC{}; // +x -x +y -y +z -z body-frame domains
};

struct DemConfig {
  BoxOptions box;
  BedOptions bed;
  ContactOptions contact;
  RunOptions run;
  NeighbourOptions neighbour;
  OutputOptions output;
  ChargingOptions charging;
  ElectrostaticsOptions electrostatics;
  ExecutionOptions execution;
  std::vector<GrainSpec> grains;  // non-empty: explicit scene replaces the bed
  std::string source_text;        // the TOML text (checkpoints check it on resume)
  // Byte ranges [begin, end) of source_text holding the options a resume may
  // change (kResumableKeys: the key, its value and, when they fill their
  // line, the line with its comment), sorted and disjoint. Texts appended to
  // source_text later (a sweep point's tag) keep them valid.
  std::vector<std::pair<std::size_t, std::size_t>> resumable_spans;
  bool IsValid(std::string* error) const;
};

// The options `selfcharge dem --resume` may change from the checkpoint's
// config: how long to run on ([run] t_end_s; not to before the checkpoint)
// and the overlap guard ([run] overlap_guard_rel: a check after each step,
// never a force, so a wider guard continues the same trajectory). Everything
// else changes the physics or the outputs' layout and must be as written.
inline constexpr const char* kResumableKeys[] = {"t_end_s", "overlap_guard_rel"};

// TOML -> DemConfig. Unknown keys, wrong types and invalid values throw
// selfcharge::InputError with one line naming the key and `source`.
DemConfig parse_dem_config(std::string_view toml_text, std::string_view source = "config");
DemConfig load_dem_config(const std::filesystem::path& path);

}  // namespace selfcharge::dem
