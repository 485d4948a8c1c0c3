#pragma once
// Configuration of a DEM run (the paper's Methods; CONTRACT.md `selfcharge dem`).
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

#include "selfcharge/dem/vec3.hpp"

namespace selfcharge::dem {

// How the paper's "area 10 R̄ × 10 R̄" is read (DESIGN.md §6). Taken literally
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
  // DESIGN.md §6: the paper's k_l = 0.07, k_u = 0.08 read as N/mm. In N/m
  // grains would sag 0.8 R under their own weight; in N/mm the overlap stays
  // ≲ 8% R at the kick speed and a collision lasts 0.5–0.75 ms.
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

// When a grain touching the bottom gets the kick velocity V (paper: "Any grain
// that hits the bottom acquires additional upward energy defined by a kick
// velocity V = 2.7 sqrt(2 g R̄) ẑ").
enum class KickMode {
  // Default. After each step, every grain that overlaps the bottom wall and
  // has v_z < V gets v_z = V (v_x, v_y and spin are kept). The floor acts
  // like a plate moving up at V: a grain leaves with at least V however it
  // arrived, and grains resting on the floor (after settling) are kicked too,
  // which is what turns the settled bed into the agitated one.
  kSetOnTouch,
  // When a wall collision ends (the Walton–Braun force returns to zero),
  // v_z <- max(v_z, V). Grains in lasting contact are never kicked, so a
  // settled bed stays at rest: an option for dilute scenes only.
  kMaxOnRelease,
};
const char* to_string(KickMode m);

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
  KickMode kick_mode = KickMode::kSetOnTouch;
  double kick_factor = 2.7;    // V = kick_factor · sqrt(2 g R̄)
  double kick_speed_m_s = 0.0; // > 0 overrides the formula (e.g. in microgravity)
  // Overlap guard: the run stops with a RuntimeError when any overlap exceeds
  // this fraction of the smaller radius of the contact (the linear contact
  // law and the dt choice assume small overlaps; 8% is typical at V).
  double overlap_guard_rel = 0.25;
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
  // Loops run on OpenMP threads only for at least this many grains. Measured
  // on the project's shared 2-core box, 2 threads gave no consistent gain at
  // 1000 or 4000 grains (0.8× to 1.3× of one thread, depending on the load:
  // a barrier on a busy machine can wait a whole time slice), so by default
  // the paper's beds run on one thread; sweeps parallelise over runs instead
  // (DESIGN.md §8). `selfcharge dem --threads N` with N > 1 sets this to 0.
  int parallel_min_grains = 5000;
  bool IsValid(std::string* error) const;
};

// Parsed and stored now; the charge model comes with the next issue.
struct ChargingOptions {
  double chi_e = 1.0;  // polarizability, [0, 1]
  double eta = 1.0;    // neutralization efficiency, [0, 1]
  bool IsValid(std::string* error) const;
};

// One grain of an explicit scene (CONTRACT.md [[grain]]).
struct GrainSpec {
  Vec3 position_m;
  Vec3 velocity_m_s;
  Vec3 angular_velocity_rad_s;       // optional key (not in CONTRACT.md)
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
  ExecutionOptions execution;
  std::vector<GrainSpec> grains;  // non-empty: explicit scene replaces the bed
  std::string source_text;        // the TOML text (checkpoints check it on resume)
  bool IsValid(std::string* error) const;
};

// TOML -> DemConfig. Unknown keys, wrong types and invalid values throw
// selfcharge::InputError with one line naming the key and `source`.
DemConfig parse_dem_config(std::string_view toml_text, std::string_view source = "config");
DemConfig load_dem_config(const std::filesystem::path& path);

}  // namespace selfcharge::dem
