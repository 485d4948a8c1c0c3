// The force loop and integrator of the DEM (see simulation.hpp for the data
// and execution model). Determinism for any thread count: every pair is
// evaluated once, by exactly the same arithmetic, into its own slot; each grain
// then sums the slots of its pairs in increasing pair order (pairs are sorted
// by (i, j)), so no floating-point sum depends on the thread schedule.
#include "selfcharge/dem/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "selfcharge/core/constants.hpp"
#include "selfcharge/core/random.hpp"
#include "selfcharge/core/error.hpp"

namespace selfcharge::dem {

void GrainState::resize(std::size_t n) {
  position_m.resize(n);
  velocity_m_s.resize(n);
  angular_velocity_rad_s.resize(n);
  orientation.resize(n);
  radius_m.resize(n);
  mass_kg.resize(n);
  charges_C.resize(n);
  force_N.resize(n);
  torque_Nm.resize(n);
}

// ---------------------------------------------------------------- random
// The project's one counter-based generator (core/random.hpp).
double uniform_random(std::uint64_t seed, std::uint64_t stream, std::uint64_t index,
                      std::uint64_t counter) {
  return counter_uniform(seed, stream, index, counter);
}

double normal_random(std::uint64_t seed, std::uint64_t stream, std::uint64_t index,
                     std::uint64_t counter) {
  return counter_normal(seed, stream, index, counter);
}

// ---------------------------------------------------------------- impl
struct Simulation::Impl {
  // Parameters.
  WaltonBraunNormal normal;
  double k_t = 0, inv_k_t = 0, zeta_t = 0, mu = 0;
  double lx = 0, ly = 0, skin = 0, r_max = 0;
  bool wall = true;
  KickMode kick_mode = KickMode::kSetOnTouch;
  KickRestitution kick_restitution = KickRestitution::kContact;
  double guard = 0.25;
  bool parallel = true;  // OpenMP on (never changes results)
  std::vector<double> inv_mass, inv_inertia, inv_radius;

  // Half neighbour list (i < j, sorted) with per-pair history and output slots.
  std::vector<std::uint32_t> pi, pj;
  std::vector<ContactHistory> hist;
  std::vector<Vec3> pair_force;  // force on i
  std::vector<std::uint8_t> pair_touch;  // the pair touches at this evaluation (parallel path)
  std::vector<Vec3> pair_nxft;   // n × F_t (torque_i = R_i n×F_t, torque_j = R_j n×F_t)
  // CSR incidence: grain -> its pair slots in increasing order (slot*2 + side).
  std::vector<std::uint32_t> inc_offset, inc;
  // Wall contacts (one per grain).
  std::vector<ContactHistory> wall_hist;
  std::vector<std::uint8_t> wall_new, wall_released;
  // δ_max of a wall contact that released in this step (set and used within
  // the step: nothing to checkpoint), and e·sqrt(k_l/m_i) = k_l/sqrt(k_u m_i),
  // which turns it into the Walton–Braun outgoing speed e·|v_in|.
  std::vector<double> wall_release_dmax, wall_law_gain;
  // quadrature_lasting: a wall contact of grain i that has lasted this many
  // steps, ceil(t_c/dt) + 1 with t_c its isolated floor collision's duration
  // (the + 1: an isolated collision always releases first), is one more hit.
  std::vector<std::uint32_t> wall_hit_steps;
  // quadrature_lasting: the contact that released in this step had its last
  // kick less than t_c before (set and used within the step, like
  // wall_release_dmax): the release ends that hit and does not kick.
  std::vector<std::uint8_t> wall_release_counted;
  std::vector<Vec3> ref_pos;  // positions at the last rebuild

  // Minimum image for two positions inside [0, L): |d| < L, one shift at most
  // (branches instead of nearbyint, which is a libm call on x86-64).
  Vec3 min_image(Vec3 d) const {
    if (d.x > 0.5 * lx) d.x -= lx;
    else if (d.x < -0.5 * lx) d.x += lx;
    if (d.y > 0.5 * ly) d.y -= ly;
    else if (d.y < -0.5 * ly) d.y += ly;
    return d;
  }

  CundallStrackTangential tangential(double m_eff) const {
    CundallStrackTangential t;
    t.k_t = k_t;
    t.inv_k_t = inv_k_t;
    t.mu = mu;
    t.gamma_t = zeta_t > 0 ? 2.0 * zeta_t * std::sqrt(k_t * m_eff) : 0.0;
    return t;
  }

  // Neighbour rebuild stages (see rebuild()).
  struct CellGrid {
    double cs = 0, zmin = 0;
    int nx = 1, ny = 1, nz = 1;
    std::vector<std::uint32_t> cell_of, start, items;
  };
  CellGrid bin_grains(const GrainState& s) const;
  void find_pairs(const GrainState& s, const CellGrid& g, std::vector<std::uint32_t>& new_i,
                  std::vector<std::uint32_t>& new_j) const;
  void carry_history(std::vector<std::uint32_t>&& new_i, std::vector<std::uint32_t>&& new_j);
  void build_incidence(std::size_t n);
  void rebuild(const GrainState& s);
};

// Neighbour rebuild in four named stages: bin the grains into a cell grid,
// list candidate pairs in (i, j) order, carry the history of touching pairs
// over to the new list, and build the grain -> pair incidence (CSR).
Simulation::Impl::CellGrid Simulation::Impl::bin_grains(const GrainState& s) const {
  const std::size_t n = s.size();
  CellGrid g;
  g.cs = 2.0 * r_max + skin;
  g.nx = std::max(1, static_cast<int>(std::floor(lx / g.cs)));
  g.ny = std::max(1, static_cast<int>(std::floor(ly / g.cs)));
  double zmax = -std::numeric_limits<double>::infinity();
  g.zmin = -zmax;
  for (const auto& p : s.position_m) {
    g.zmin = std::min(g.zmin, p.z);
    zmax = std::max(zmax, p.z);
  }
  if (n == 0) g.zmin = zmax = 0;
  // Free top: grains may fly far up; cap the z cells (the top cell then holds
  // everything above it, still correct since every pair is distance-checked).
  const long nz_cap = std::max<long>(8, static_cast<long>(64 * n / (g.nx * g.ny) + 8));
  g.nz = static_cast<int>(
      std::clamp<long>(static_cast<long>(std::floor((zmax - g.zmin) / g.cs)) + 1, 1, nz_cap));
  const double cwx = lx / g.nx, cwy = ly / g.ny;
  const std::size_t ncell = static_cast<std::size_t>(g.nx) * g.ny * g.nz;
  g.cell_of.resize(n);
  g.start.assign(ncell + 1, 0);
  g.items.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& p = s.position_m[i];
    int cx = std::clamp(static_cast<int>(std::floor(p.x / cwx)), 0, g.nx - 1);
    int cy = std::clamp(static_cast<int>(std::floor(p.y / cwy)), 0, g.ny - 1);
    int cz = std::clamp(static_cast<int>(std::floor((p.z - g.zmin) / g.cs)), 0, g.nz - 1);
    g.cell_of[i] = static_cast<std::uint32_t>((static_cast<std::size_t>(cz) * g.ny + cy) * g.nx + cx);
    g.start[g.cell_of[i] + 1]++;
  }
  for (std::size_t c = 0; c < ncell; ++c) g.start[c + 1] += g.start[c];
  std::vector<std::uint32_t> fill(g.start.begin(), g.start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) g.items[fill[g.cell_of[i]]++] = static_cast<std::uint32_t>(i);
  return g;
}

void Simulation::Impl::find_pairs(const GrainState& s, const CellGrid& g,
                                  std::vector<std::uint32_t>& new_i,
                                  std::vector<std::uint32_t>& new_j) const {
  const std::size_t n = s.size();
  const int nx = g.nx, ny = g.ny, nz = g.nz;
  auto for_candidates = [&](std::size_t i, auto&& emit) {
    const std::uint32_t c = g.cell_of[i];
    const int cx = static_cast<int>(c % nx), cy = static_cast<int>((c / nx) % ny),
              cz = static_cast<int>(c / (static_cast<std::size_t>(nx) * ny));
    std::uint32_t cells[27];
    int nc = 0;
    for (int dz = -1; dz <= 1; ++dz) {
      const int z = cz + dz;
      if (z < 0 || z >= nz) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int y = ((cy + dy) % ny + ny) % ny;
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = ((cx + dx) % nx + nx) % nx;
          const auto id = static_cast<std::uint32_t>((static_cast<std::size_t>(z) * ny + y) * nx + x);
          bool dup = false;
          for (int k = 0; k < nc; ++k) dup = dup || cells[k] == id;
          if (!dup) cells[nc++] = id;
        }
      }
    }
    const Vec3 xi = s.position_m[i];
    const double ri = s.radius_m[i];
    for (int k = 0; k < nc; ++k) {
      for (std::uint32_t a = g.start[cells[k]]; a < g.start[cells[k] + 1]; ++a) {
        const std::uint32_t j = g.items[a];
        if (j <= i) continue;
        const Vec3 d = min_image(s.position_m[j] - xi);
        const double cut = ri + s.radius_m[j] + skin;
        if (dot(d, d) < cut * cut) emit(j);
      }
    }
  };

  const long ln = static_cast<long>(n);
  const bool par = parallel && omp_get_max_threads() > 1;
  new_i.clear();
  new_j.clear();
  if (!par) {
    // One thread: a single pass gives the same (i, j)-ordered list.
    new_i.reserve(pi.size() + n);
    new_j.reserve(pi.size() + n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t first = new_j.size();
      for_candidates(i, [&](std::uint32_t j) {
        new_i.push_back(static_cast<std::uint32_t>(i));
        new_j.push_back(j);
      });
      std::sort(new_j.begin() + static_cast<long>(first), new_j.end());
    }
    return;
  }
  // Threads: two passes (count, fill), laid out in the same (i, j) order.
  std::vector<std::uint32_t> count(n + 1, 0);
#pragma omp parallel for schedule(static)
  for (long i = 0; i < ln; ++i) {
    std::uint32_t c = 0;
    for_candidates(static_cast<std::size_t>(i), [&](std::uint32_t) { ++c; });
    count[static_cast<std::size_t>(i) + 1] = c;
  }
  for (std::size_t i = 0; i < n; ++i) count[i + 1] += count[i];
  new_i.assign(count[n], 0);
  new_j.assign(count[n], 0);
#pragma omp parallel for schedule(static)
  for (long li = 0; li < ln; ++li) {
    const auto i = static_cast<std::size_t>(li);
    std::uint32_t w = count[i];
    for_candidates(i, [&](std::uint32_t j) {
      new_i[w] = static_cast<std::uint32_t>(i);
      new_j[w++] = j;
    });
    std::sort(new_j.begin() + count[i], new_j.begin() + count[i + 1]);
  }
}

void Simulation::Impl::carry_history(std::vector<std::uint32_t>&& new_i,
                                     std::vector<std::uint32_t>&& new_j) {
  // Merge join of two (i, j)-sorted lists; a touching pair must survive.
  const std::size_t np = new_i.size();
  std::vector<ContactHistory> new_hist(np);
  std::size_t a = 0, carried = 0, touching_old = 0;
  for (std::size_t p = 0; p < pi.size(); ++p) touching_old += hist[p].touching;
  for (std::size_t b = 0; b < np && a < pi.size(); ++b) {
    while (a < pi.size() && (pi[a] < new_i[b] || (pi[a] == new_i[b] && pj[a] < new_j[b]))) ++a;
    if (a < pi.size() && pi[a] == new_i[b] && pj[a] == new_j[b]) {
      new_hist[b] = hist[a];
      carried += hist[a].touching;
    }
  }
  if (carried != touching_old)
    throw RuntimeError("internal: neighbour rebuild lost " +
                       std::to_string(touching_old - carried) + " touching contacts");
  pi = std::move(new_i);
  pj = std::move(new_j);
  hist = std::move(new_hist);
  pair_force.assign(np, Vec3{});
  pair_nxft.assign(np, Vec3{});
}

void Simulation::Impl::build_incidence(std::size_t n) {
  const std::size_t np = pi.size();
  inc_offset.assign(n + 1, 0);
  for (std::size_t p = 0; p < np; ++p) {
    inc_offset[pi[p] + 1]++;
    inc_offset[pj[p] + 1]++;
  }
  for (std::size_t i = 0; i < n; ++i) inc_offset[i + 1] += inc_offset[i];
  inc.assign(inc_offset[n], 0);
  std::vector<std::uint32_t> fill(inc_offset.begin(), inc_offset.end() - 1);
  for (std::size_t p = 0; p < np; ++p) {
    inc[fill[pi[p]]++] = static_cast<std::uint32_t>(2 * p);
    inc[fill[pj[p]]++] = static_cast<std::uint32_t>(2 * p + 1);
  }
}

void Simulation::Impl::rebuild(const GrainState& s) {
  const CellGrid grid = bin_grains(s);
  std::vector<std::uint32_t> new_i, new_j;
  find_pairs(s, grid, new_i, new_j);
  carry_history(std::move(new_i), std::move(new_j));
  build_incidence(s.size());
  ref_pos = s.position_m;
}

// ---------------------------------------------------------------- setup
namespace {

// Uniform random rotation (Shoemake 1992) from three counter-based uniforms.
Quat random_orientation(std::uint64_t seed, std::uint64_t i) {
  const double u1 = uniform_random(seed, 4, i, 0), u2 = uniform_random(seed, 4, i, 1),
               u3 = uniform_random(seed, 4, i, 2);
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1), tp = 2 * constants::pi;
  return {a * std::sin(tp * u2), a * std::cos(tp * u2), b * std::sin(tp * u3),
          b * std::cos(tp * u3)};
}

std::string num(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

}  // namespace

Simulation::Simulation(const DemConfig& cfg) : cfg_(cfg), impl_(std::make_unique<Impl>()) {
  std::string err;
  if (!cfg_.IsValid(&err)) throw InputError("invalid DEM config: " + err);
  Impl& m = *impl_;
  m.normal = WaltonBraunNormal::Make(cfg_.contact.k_load_N_m, cfg_.contact.k_unload_N_m);
  m.k_t = cfg_.contact.kt_over_kl * cfg_.contact.k_load_N_m;
  m.inv_k_t = 1.0 / m.k_t;
  m.zeta_t = cfg_.contact.tangential_damping_ratio;
  m.mu = cfg_.contact.friction;
  m.lx = cfg_.box.lx_m;
  m.ly = cfg_.box.ly_m;
  m.wall = cfg_.box.bottom_wall;
  m.kick_mode = cfg_.run.kick_mode;
  m.kick_restitution = cfg_.run.kick_restitution;
  m.guard = cfg_.run.overlap_guard_rel;

  const double rho = cfg_.bed.density_kg_m3;
  auto mass_of = [rho](double r) { return rho * 4.0 / 3.0 * constants::pi * r * r * r; };
  if (!cfg_.grains.empty()) {
    const std::size_t n = cfg_.grains.size();
    state_.resize(n);
    double rsum = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const GrainSpec& g = cfg_.grains[i];
      Vec3 p = g.position_m;
      p.x -= m.lx * std::floor(p.x / m.lx);
      p.y -= m.ly * std::floor(p.y / m.ly);
      state_.position_m[i] = p;
      state_.velocity_m_s[i] = g.velocity_m_s;
      state_.angular_velocity_rad_s[i] = g.angular_velocity_rad_s;
      state_.orientation[i] = Quat{};
      state_.radius_m[i] = g.radius_m;
      for (int k = 0; k < 6; ++k) state_.charges_C[i][k] = g.charges_pC[k] * constants::pC_to_C;
      rsum += g.radius_m;
    }
    radius_mean_ = rsum / static_cast<double>(n);
  } else {
    // Generated bed (paper Methods): Gaussian radii, sd 10% of R̄, truncated
    // by redrawing to R > 0, or to R ≥ charging.radius_min_rel · R̄ when the
    // domains sit at the paper's R_d = 2/3 R̄ (DomainRadius::kMeanTruncated:
    // no grain smaller than its domain radius); dropped from rest from a
    // jittered lattice.
    const auto n = static_cast<std::size_t>(cfg_.bed.grains);
    state_.resize(n);
    const double rbar = cfg_.bed.radius_mean_m, sd = cfg_.bed.radius_sd_rel * rbar;
    const double r_floor = cfg_.charging.domain_radius == DomainRadius::kMeanTruncated
                               ? cfg_.charging.radius_min_rel * rbar
                               : 0.0;
    double rmax = 0;
    for (std::size_t i = 0; i < n; ++i) {
      double r = 0;
      for (std::uint64_t k = 0; r <= r_floor; ++k) r = rbar + sd * normal_random(cfg_.run.seed, 1, i, k);
      state_.radius_m[i] = r;
      rmax = std::max(rmax, r);
    }
    const double a = cfg_.bed.lattice_spacing_rel * 2.0 * rmax;
    const int nx = std::max(1, static_cast<int>(std::floor(m.lx / a)));
    const int ny = std::max(1, static_cast<int>(std::floor(m.ly / a)));
    const double ax = m.lx / nx, ay = m.ly / ny;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t layer = i / static_cast<std::size_t>(nx * ny);
      const std::size_t in = i % static_cast<std::size_t>(nx * ny);
      const double gap_x = std::max(0.0, ax - 2 * rmax), gap_y = std::max(0.0, ay - 2 * rmax),
                   gap_z = std::max(0.0, a - 2 * rmax);
      auto jit = [&](int c, double gap) {
        return (uniform_random(cfg_.run.seed, 2, i, static_cast<std::uint64_t>(c)) - 0.5) * gap;
      };
      state_.position_m[i] = {(static_cast<double>(in % nx) + 0.5) * ax + jit(0, gap_x),
                              (static_cast<double>(in / nx) + 0.5) * ay + jit(1, gap_y),
                              rmax + 0.5 * gap_z + static_cast<double>(layer) * a + jit(2, gap_z)};
      state_.orientation[i] = random_orientation(cfg_.run.seed, i);
    }
    radius_mean_ = rbar;
  }
  const std::size_t n = state_.size();
  m.inv_mass.resize(n);
  m.inv_inertia.resize(n);
  m.inv_radius.resize(n);
  m.r_max = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = state_.radius_m[i];
    state_.mass_kg[i] = mass_of(r);
    m.inv_mass[i] = 1.0 / state_.mass_kg[i];
    m.inv_inertia[i] = 1.0 / (0.4 * state_.mass_kg[i] * r * r);  // solid sphere, 2/5 m R²
    m.inv_radius[i] = 1.0 / r;
    m.r_max = std::max(m.r_max, r);
  }
  m.skin = cfg_.neighbour.skin_rel * radius_mean_;
  m.parallel = static_cast<long>(n) >= cfg_.execution.parallel_min_grains;
  if (2.0 * (2.0 * m.r_max + m.skin) > std::min(m.lx, m.ly))
    throw InputError("box " + num(m.lx) + " m x " + num(m.ly) +
                     " m is too small for grains of radius " + num(m.r_max) +
                     " m: the periodic lengths must be at least 2 (2 R_max + skin); "
                     "enlarge [box] lx_m/ly_m or lower [neighbour] skin_rel");

  // Time step from the shortest collision (paper: "over 10^2 steps per collision").
  std::vector<double> masses(state_.mass_kg);
  std::sort(masses.begin(), masses.end());
  double dur = std::numeric_limits<double>::infinity();
  if (n >= 2) dur = m.normal.duration(masses[0] * masses[1] / (masses[0] + masses[1]));
  if (m.wall && n >= 1) dur = std::min(dur, m.normal.duration(masses[0]));
  if (!std::isfinite(dur)) dur = m.normal.duration(mass_of(radius_mean_) / 2);
  min_contact_duration_ = dur;
  const int nmin = cfg_.run.min_steps_per_collision;
  if (cfg_.run.dt_s > 0) {
    dt_ = cfg_.run.dt_s;
    if (dur / dt_ < nmin)
      throw InputError("[run] dt_s = " + num(dt_) + " s is too large: the shortest collision (" +
                       num(dur) + " s) would take " + num(dur / dt_) + " steps, fewer than " +
                       "min_steps_per_collision = " + std::to_string(nmin) +
                       "; use dt_s <= " + num(dur / nmin) + " or dt_s = 0 (automatic)");
  } else {
    dt_ = dur / (1.02 * nmin);
  }

  // Kick speed V = 2.7 sqrt(2 g R̄) (paper), g = |gravity| (standard g if zero).
  double g = norm(cfg_.run.gravity_m_s2);
  if (g == 0.0) g = constants::g_m_s2;
  kick_speed_ = cfg_.run.kick_speed_m_s > 0 ? cfg_.run.kick_speed_m_s
                                            : cfg_.run.kick_factor * std::sqrt(2.0 * g * radius_mean_);

  m.wall_hist.assign(n, ContactHistory{});
  m.wall_new.assign(n, 0);
  m.wall_released.assign(n, 0);
  m.wall_release_dmax.assign(n, 0.0);
  m.wall_law_gain.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    m.wall_law_gain[i] = cfg_.contact.k_load_N_m / std::sqrt(cfg_.contact.k_unload_N_m * state_.mass_kg[i]);
  m.wall_release_counted.assign(n, 0);
  m.wall_hit_steps.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    m.wall_hit_steps[i] = static_cast<std::uint32_t>(std::ceil(m.normal.duration(state_.mass_kg[i]) / dt_)) + 1;
  reinitialise();
}

double kicked_speed(KickMode mode, double u, double V) {
  switch (mode) {
    case KickMode::kSetOnTouch:
    case KickMode::kMaxOnRelease: return std::max(u, V);
    case KickMode::kAdditive: return u + V;
    case KickMode::kQuadrature:
    case KickMode::kQuadratureLasting: return std::sqrt(u * u + V * V);
  }
  return V;
}

void Simulation::set_velocity_damping(double rate_per_s) {
  damping_rate_ = rate_per_s > 0 ? rate_per_s : 0.0;
  damping_factor_ = std::exp(-damping_rate_ * dt_);
}

namespace {
// quadrature_lasting: a kick counts the contact's hit and restarts its count.
inline void count_hit(ContactHistory& h) {
  h.age_steps = 0;
  h.kicked = 1;
}

// The start kick of a grain resting on the floor is that contact's release:
// the contact is unloaded now (δ_max raised so that δ_0 = (1 − k_l/k_u) δ_max
// = δ, force zero), so the same contact does not release, and kick, again as
// the grain leaves. Only a new loading (δ > δ_0) makes a new collision. The
// contact's recoverable energy, ½ k_u (δ − δ_0)² (~1e-11 J at rest), is
// dropped with it. (With k_l = k_u there is no δ_0 and the contact keeps its
// elastic force: it releases, and kicks, once more when it opens.)
void unload_after_kick(ContactHistory& h, double delta, double plastic) {
  if (plastic > 0 && delta > 0) {
    h.delta_max_m = std::max(h.delta_max_m, delta / plastic);
    h.loaded = 0;
  }
  count_hit(h);
}
}  // namespace

std::int64_t Simulation::kick_resting_grains() {
  Impl& m = *impl_;
  if (!m.wall) return 0;
  std::int64_t k = 0;
  for (std::size_t i = 0; i < state_.size(); ++i) {
    ContactHistory& h = m.wall_hist[i];
    if (!h.touching) continue;
    Vec3& v = state_.velocity_m_s[i];
    v.z = kicked_speed(m.kick_mode, std::max(v.z, 0.0), kick_speed_);
    unload_after_kick(h, state_.radius_m[i] - state_.position_m[i].z, m.normal.plastic);
    ++k;
  }
  return k;
}

Simulation::~Simulation() = default;

void Simulation::add_force_term(std::unique_ptr<ForceTerm> term) {
  terms_.push_back(std::move(term));
  reinitialise();
}
void Simulation::set_contact_hook(std::unique_ptr<ContactHook> hook) { hook_ = std::move(hook); }

void Simulation::reinitialise() {
  impl_->rebuild(state_);
  ++rebuilds_;
  evaluate_forces(false);
}

// ---------------------------------------------------------------- forces
// Force evaluation is a pure function of (state, committed contact history):
// evaluating twice, or after reinitialise()/restore(), gives the same bits and
// leaves the history unchanged (docs/design.md §6, "Pure force evaluation").
// History (Walton–Braun δ_max, Cundall–Strack ξ, touching flags) is advanced
// once per step, by the commit stage of step_forward(), and the force of a
// contact is always computed from the history *after* that advance by the
// same function, so a re-evaluation reproduces the step's force exactly.
namespace {

// Geometry of one touching contact: unit normal from i to the other body,
// overlap, tangential relative velocity of the contact points.
struct ContactGeometry {
  Vec3 nrm;
  double delta = 0;
  Vec3 vt;
};

// Commit stage of one contact: a new touch starts from an empty history;
// δ_max and ξ are advanced by one step (contact.hpp holds the formulas).
void advance_history(ContactHistory& h, const ContactGeometry& g, const WaltonBraunNormal& normal,
                     const CundallStrackTangential& tangential, double dt) {
  if (!h.touching) {
    h = ContactHistory{};
    h.fresh = 1;
  } else {
    h.fresh = 0;
  }
  const double fn = normal.evaluate(g.delta, h.delta_max_m);
  (void)tangential.evaluate(g.nrm, g.vt, fn, dt, h.xi_m);
  h.touching = 1;
  h.loaded = fn > 0.0;
}

// Pure stage: normal force magnitude and tangential force on i from a history
// that has been advanced to this state. (After a Coulomb cap ξ was set back to
// −(F_t + γ v_t)/k_t, so −k_t ξ − γ v_t is the capped force again.)
struct ContactForce {
  double fn;
  Vec3 ft;
};
ContactForce contact_force(const ContactHistory& h, const ContactGeometry& g,
                           const WaltonBraunNormal& normal, const CundallStrackTangential& t) {
  const double dmax = std::max(h.delta_max_m, g.delta);
  const double fn = std::max(0.0, normal.k_unload * (g.delta - normal.plastic * dmax));
  return {fn, -t.k_t * h.xi_m - t.gamma_t * g.vt};
}

// The history a contact would have after this state's commit, without
// committing it: the committed one if it touches, else a fresh advance.
const ContactHistory& history_for_force(const ContactHistory& committed, ContactHistory& scratch,
                                        const ContactGeometry& g, const WaltonBraunNormal& normal,
                                        const CundallStrackTangential& t, double dt) {
  if (committed.touching) return committed;
  scratch = ContactHistory{};
  advance_history(scratch, g, normal, t, dt);
  return scratch;
}

}  // namespace

void Simulation::evaluate_forces(bool commit) {
  contact_forces(commit);
  if (commit) raise_first_touches();
  else stats_.new_contacts = stats_.new_wall_contacts = 0;
  for (auto& term : terms_) term->add_forces_at_step(state_, step_, t_, state_.force_N, state_.torque_Nm);
}

namespace {

// Counters of one contact evaluation (reduced over threads).
struct ContactCounts {
  std::int64_t contacts = 0, fresh = 0, wall_contacts = 0, wall_fresh = 0;
  double max_rel = 0.0;
};

// The contact kernels of one evaluation: grain–grain pairs (Walton–Braun
// normal + Cundall–Strack tangential) and the bottom wall. With `commit`
// they advance the history (once per step); without, they only read it.
struct ContactEvaluator {
  Simulation::Impl& m;
  GrainState& s;
  bool commit;
  double dt;
  Vec3 gravity;
  const Vec3* __restrict xs;
  const Vec3* __restrict vs;
  const Vec3* __restrict ws;
  const double* __restrict rs;
  const std::uint32_t* __restrict pis;
  const std::uint32_t* __restrict pjs;
  ContactHistory* __restrict hs;
  const double* __restrict inv_r;
  WaltonBraunNormal normal;
  double lx, ly;

  ContactEvaluator(Simulation::Impl& impl, GrainState& state, bool c, double step_dt, Vec3 g)
      : m(impl), s(state), commit(c), dt(step_dt), gravity(g),
        xs(state.position_m.data()), vs(state.velocity_m_s.data()),
        ws(state.angular_velocity_rad_s.data()), rs(state.radius_m.data()),
        pis(impl.pi.data()), pjs(impl.pj.data()), hs(impl.hist.data()),
        inv_r(impl.inv_radius.data()), normal(impl.normal), lx(impl.lx), ly(impl.ly) {}

  // Pair p. Returns false when it does not touch (a commit then clears its
  // history); otherwise the force on i and n × F_t.
  __attribute__((always_inline)) bool pair(std::size_t p, Vec3& fi, Vec3& nxft, std::int64_t& c_contacts,
                                           std::int64_t& c_fresh, double& c_max) const {
    const std::uint32_t i = pis[p], j = pjs[p];
    ContactHistory& h = hs[p];
    Vec3 d = xs[j] - xs[i];
    if (d.x > 0.5 * lx) d.x -= lx;
    else if (d.x < -0.5 * lx) d.x += lx;
    if (d.y > 0.5 * ly) d.y -= ly;
    else if (d.y < -0.5 * ly) d.y += ly;
    const double ri = rs[i], rj = rs[j], sum_r = ri + rj;
    const double d2 = dot(d, d);
    if (d2 >= sum_r * sum_r) {
      if (commit && h.touching) h = ContactHistory{};
      return false;
    }
    const double dist = std::sqrt(d2);
    ContactGeometry g;
    g.nrm = d * (1.0 / dist);
    g.delta = sum_r - dist;
    const Vec3 vrel = vs[i] - vs[j] + cross(ri * ws[i] + rj * ws[j], g.nrm);
    g.vt = vrel - dot(vrel, g.nrm) * g.nrm;
    const double m_eff =
        m.zeta_t > 0 ? s.mass_kg[i] * s.mass_kg[j] / (s.mass_kg[i] + s.mass_kg[j]) : 0.0;
    const CundallStrackTangential tang = m.tangential(m_eff);
    ContactHistory scratch;
    const ContactHistory* hf = &h;
    if (commit) {
      c_fresh += !h.touching;
      advance_history(h, g, normal, tang, dt);
    } else {
      hf = &history_for_force(h, scratch, g, normal, tang, dt);
    }
    const ContactForce cf = contact_force(*hf, g, normal, tang);
    fi = cf.ft - cf.fn * g.nrm;
    nxft = cross(g.nrm, cf.ft);
    ++c_contacts;
    c_max = std::max(c_max, g.delta * std::max(inv_r[i], inv_r[j]));
    return true;
  }

  // The bottom wall acting on grain i, added to f and tq last.
  void wall(std::size_t i, Vec3& f, Vec3& tq, std::int64_t& c_contacts, std::int64_t& c_fresh,
            double& c_max) const {
    if (commit) {
      m.wall_new[i] = 0;
      m.wall_released[i] = 0;
    }
    if (!m.wall) return;
    const double ri = s.radius_m[i];
    ContactHistory& h = m.wall_hist[i];
    const double delta = ri - s.position_m[i].z;
    if (delta > 0.0) {
      ContactGeometry g;
      g.nrm = {0.0, 0.0, -1.0};  // from the grain to the wall
      g.delta = delta;
      const Vec3 vrel = s.velocity_m_s[i] + cross(ri * s.angular_velocity_rad_s[i], g.nrm);
      g.vt = vrel - dot(vrel, g.nrm) * g.nrm;
      const CundallStrackTangential tang = m.tangential(s.mass_kg[i]);
      ContactHistory scratch;
      const ContactHistory* hf = &h;
      if (commit) {
        const bool was_loaded = h.loaded;
        if (!h.touching) {
          m.wall_new[i] = 1;
          ++c_fresh;
        }
        advance_history(h, g, normal, tang, dt);
        if (h.age_steps < std::numeric_limits<std::uint32_t>::max()) ++h.age_steps;
        m.wall_released[i] = was_loaded && !h.loaded;
        m.wall_release_dmax[i] = h.delta_max_m;
        m.wall_release_counted[i] = h.kicked && h.age_steps < m.wall_hit_steps[i];
      } else {
        hf = &history_for_force(h, scratch, g, normal, tang, dt);
      }
      const ContactForce cf = contact_force(*hf, g, normal, tang);
      f += cf.ft - cf.fn * g.nrm;
      tq += ri * cross(g.nrm, cf.ft);
      ++c_contacts;
      c_max = std::max(c_max, delta / ri);
    } else if (commit && h.touching) {
      m.wall_released[i] = h.loaded;
      m.wall_release_dmax[i] = h.delta_max_m;
      m.wall_release_counted[i] = h.kicked && h.age_steps + 1 < m.wall_hit_steps[i];
      h = ContactHistory{};
    }
  }
};

// Serial: evaluate each pair and scatter at once. Grain k receives m g, then
// its pairs in increasing pair order, then the wall: exactly the order of the
// parallel gather below, so the bits are the same.
ContactCounts sum_contacts_serial(const ContactEvaluator& ev) {
  GrainState& s = ev.s;
  const std::size_t n = s.size();
  ContactCounts c;
  for (std::size_t i = 0; i < n; ++i) {
    s.force_N[i] = s.mass_kg[i] * ev.gravity;
    s.torque_Nm[i] = Vec3{};
  }
  Vec3* __restrict fo = s.force_N.data();
  Vec3* __restrict to = s.torque_Nm.data();
  const std::size_t npairs = ev.m.pi.size();
  for (std::size_t p = 0; p < npairs; ++p) {
    Vec3 fi, nxft;
    if (!ev.pair(p, fi, nxft, c.contacts, c.fresh, c.max_rel)) continue;
    const std::uint32_t i = ev.pis[p], j = ev.pjs[p];
    fo[i] += fi;
    to[i] += ev.rs[i] * nxft;
    fo[j] -= fi;
    to[j] += ev.rs[j] * nxft;
  }
  for (std::size_t i = 0; i < n; ++i)
    ev.wall(i, s.force_N[i], s.torque_Nm[i], c.wall_contacts, c.wall_fresh, c.max_rel);
  return c;
}

// Parallel: every pair into its own slot (marked when touching), then each
// grain gathers its touching slots in increasing pair order (CSR) — no
// atomics, no thread-dependent sums. One team for both loops (one fork/join;
// the implicit barrier of the first loop orders the slot writes before the
// gather).
ContactCounts sum_contacts_parallel(const ContactEvaluator& ev) {
  Simulation::Impl& m = ev.m;
  GrainState& s = ev.s;
  const long np = static_cast<long>(m.pi.size()), ln = static_cast<long>(s.size());
  std::int64_t contacts = 0, fresh = 0, wall_contacts = 0, wall_fresh = 0;
  double max_rel = 0.0;
  std::vector<std::uint8_t>& touch = m.pair_touch;
  touch.assign(m.pi.size(), 0);
#pragma omp parallel
  {
#pragma omp for schedule(static) reduction(+ : contacts, fresh) reduction(max : max_rel)
    for (long lp = 0; lp < np; ++lp) {
      const auto p = static_cast<std::size_t>(lp);
      touch[p] = ev.pair(p, m.pair_force[p], m.pair_nxft[p], contacts, fresh, max_rel);
    }
#pragma omp for schedule(static) reduction(+ : wall_contacts, wall_fresh) reduction(max : max_rel)
    for (long li = 0; li < ln; ++li) {
      const auto i = static_cast<std::size_t>(li);
      const double ri = s.radius_m[i];
      Vec3 f = s.mass_kg[i] * ev.gravity, tq{};
      for (std::uint32_t e = m.inc_offset[i]; e < m.inc_offset[i + 1]; ++e) {
        const std::uint32_t slot = m.inc[e] >> 1;
        if (!touch[slot]) continue;
        if (m.inc[e] & 1u)
          f -= m.pair_force[slot];
        else
          f += m.pair_force[slot];
        tq += ri * m.pair_nxft[slot];
      }
      ev.wall(i, f, tq, wall_contacts, wall_fresh, max_rel);
      s.force_N[i] = f;
      s.torque_Nm[i] = tq;
    }
  }
  return {contacts, fresh, wall_contacts, wall_fresh, max_rel};
}

}  // namespace

void Simulation::contact_forces(bool commit) {
  Impl& m = *impl_;
  const ContactEvaluator ev(m, state_, commit, dt_, cfg_.run.gravity_m_s2);
  const bool par = m.parallel && omp_get_max_threads() > 1;
  const ContactCounts c = par ? sum_contacts_parallel(ev) : sum_contacts_serial(ev);
  stats_.contacts = c.contacts;
  stats_.wall_contacts = c.wall_contacts;
  stats_.max_overlap_rel = c.max_rel;
  if (commit) {
    stats_.new_contacts = c.fresh;
    stats_.new_wall_contacts = c.wall_fresh;
  }
}

void Simulation::raise_first_touches() {
  Impl& m = *impl_;
  const GrainState& s = state_;
  total_contacts_ += stats_.new_contacts;
  total_wall_contacts_ += stats_.new_wall_contacts;
  if (!hook_) return;
  // The hook sees every step (it may keep per-pair state between touches);
  // events are the geometric first touches of this step, sorted by (i, j).
  std::vector<ContactEvent> events;
  if (stats_.new_contacts > 0 || stats_.new_wall_contacts > 0) {
    for (std::size_t p = 0; p < m.pi.size(); ++p)
      if (m.hist[p].touching && m.hist[p].fresh) {
        const Vec3 d = m.min_image(s.position_m[m.pj[p]] - s.position_m[m.pi[p]]);
        events.push_back({m.pi[p], m.pj[p], d * (1.0 / norm(d))});
      }
    for (std::size_t i = 0; i < s.size(); ++i)
      if (m.wall_new[i]) events.push_back({static_cast<std::uint32_t>(i), kWall, {0, 0, -1}});
    std::sort(events.begin(), events.end(), [](const ContactEvent& a, const ContactEvent& b) {
      return a.i != b.i ? a.i < b.i : a.j < b.j;
    });
  }
  hook_->on_first_touch(events, state_, step_);
}

// ---------------------------------------------------------------- step
void Simulation::step_forward() {
  Impl& m = *impl_;
  GrainState& s = state_;
  const long ln = static_cast<long>(s.size());
  const double dt = dt_, hdt = 0.5 * dt_;
  const double half_skin2 = 0.25 * m.skin * m.skin;
  const bool par = m.parallel && omp_get_max_threads() > 1;
  // Local copies and raw pointers: the loops below store to double arrays,
  // which would otherwise force reloads of every member on each iteration.
  Vec3* __restrict x = s.position_m.data();
  Vec3* __restrict v = s.velocity_m_s.data();
  Vec3* __restrict w = s.angular_velocity_rad_s.data();
  Quat* __restrict q = s.orientation.data();
  const Vec3* __restrict f = s.force_N.data();
  const Vec3* __restrict tq = s.torque_Nm.data();
  const double* __restrict im = m.inv_mass.data();
  const double* __restrict ii = m.inv_inertia.data();
  const Vec3* __restrict ref = m.ref_pos.data();
  const double lx = m.lx, ly = m.ly;

  // Velocity Verlet: half kick, drift (positions, orientations), ...
  auto drift = [&](std::size_t i) -> int {
    v[i] += (hdt * im[i]) * f[i];
    w[i] += (hdt * ii[i]) * tq[i];
    Vec3 p = x[i] + dt * v[i];
    // Wrap into [0, L): a grain moves far less than L per step.
    if (p.x < 0.0) p.x += lx;
    else if (p.x >= lx) p.x -= lx;
    if (p.y < 0.0) p.y += ly;
    else if (p.y >= ly) p.y -= ly;
    if (p.x >= lx) p.x = 0.0;  // -tiny + L rounds to L
    if (p.y >= ly) p.y = 0.0;
    x[i] = p;
    q[i] = advance(q[i], w[i], dt);
    Vec3 d = p - ref[i];
    if (d.x > 0.5 * lx) d.x -= lx;
    else if (d.x < -0.5 * lx) d.x += lx;
    if (d.y > 0.5 * ly) d.y -= ly;
    else if (d.y < -0.5 * ly) d.y += ly;
    return dot(d, d) > half_skin2;
  };
  int need_rebuild = 0;
  if (par) {
#pragma omp parallel for schedule(static) reduction(max : need_rebuild)
    for (long li = 0; li < ln; ++li) need_rebuild = std::max(need_rebuild, drift(static_cast<std::size_t>(li)));
  } else {
    for (long li = 0; li < ln; ++li) need_rebuild |= drift(static_cast<std::size_t>(li));
  }
  if (need_rebuild) {
    m.rebuild(s);
    ++rebuilds_;
  }
  // ... forces at the new positions with the half-step velocities (as LAMMPS) ...
  ++step_;
  t_ = static_cast<double>(step_) * dt_;
  // Contacts (committing their history), first touches to the hook (which
  // may change charges), then the force terms with the charges after it.
  evaluate_forces(true);

  // ... second half kick, then the bottom-wall kick rule (simulation.hpp).
  const double V = kick_speed_;
  const bool kick = kicks_enabled_ && m.wall;
  const KickMode mode = m.kick_mode;
  const bool on_touch = mode == KickMode::kSetOnTouch;
  const bool law = m.kick_restitution == KickRestitution::kWaltonBraun;
  const bool damp = damping_rate_ > 0;
  const double damp_f = damping_factor_;
  const bool lasting = mode == KickMode::kQuadratureLasting;
  ContactHistory* __restrict wh = m.wall_hist.data();
  const std::uint32_t* __restrict hit_steps = m.wall_hit_steps.data();
  const std::uint8_t* __restrict released = m.wall_released.data();
  const std::uint8_t* __restrict counted = m.wall_release_counted.data();
  const double* __restrict rel_dmax = m.wall_release_dmax.data();
  const double* __restrict law_gain = m.wall_law_gain.data();
  auto close = [&](std::size_t i) -> int {
    v[i] += (hdt * im[i]) * f[i];
    w[i] += (hdt * ii[i]) * tq[i];
    if (damp) {  // settling only (exact exponential decay over the step)
      v[i] *= damp_f;
      w[i] *= damp_f;
    }
    if (!kick) return 0;
    if (on_touch) {
      if (wh[i].touching && v[i].z < V) {
        v[i].z = V;
        return 1;
      }
      return 0;
    }
    // Release readings: the kick acts once per wall collision, when its
    // Walton–Braun force has returned to zero (simulation.hpp kicked_speed).
    if (!released[i]) {
      // quadrature_lasting: a floor contact that has lasted one collision
      // duration since it began or since the last kick is one more hit
      // (config.hpp KickMode::kQuadratureLasting).
      // The contact is left loaded (unloading it here would let a grain
      // held down by the bed sink by F/k_u per kick); its release as the
      // grain leaves is this hit's end, not a new one (below).
      if (!lasting || !wh[i].touching || wh[i].age_steps < hit_steps[i]) return 0;
      v[i].z = kicked_speed(mode, std::max(v[i].z, 0.0), V);
      count_hit(wh[i]);
      return 1;
    }
    if (lasting) {
      // A release within t_c of this contact's last kick ends that hit.
      if (counted[i]) return 0;
      if (wh[i].touching) count_hit(wh[i]);  // (an opened contact's history is already reset)
    }
    const double u = law ? rel_dmax[i] * law_gain[i] : std::max(v[i].z, 0.0);
    if (mode == KickMode::kMaxOnRelease && u >= V) {  // a fast rebound is left as it is
      if (law) v[i].z = u;
      return 0;
    }
    v[i].z = kicked_speed(mode, u, V);
    return 1;
  };
  std::int64_t kicks = 0;
  if (par) {
#pragma omp parallel for schedule(static) reduction(+ : kicks)
    for (long li = 0; li < ln; ++li) kicks += close(static_cast<std::size_t>(li));
  } else {
    for (long li = 0; li < ln; ++li) kicks += close(static_cast<std::size_t>(li));
  }
  stats_.kicks = kicks;

  if (stats_.max_overlap_rel > m.guard) {
    // Find the worst contact for the message (rare path, serial).
    std::string where;
    double worst = 0;
    for (std::size_t p = 0; p < m.pi.size(); ++p) {
      const std::uint32_t i = m.pi[p], j = m.pj[p];
      const double dist = norm(m.min_image(s.position_m[j] - s.position_m[i]));
      const double rel = (s.radius_m[i] + s.radius_m[j] - dist) / std::min(s.radius_m[i], s.radius_m[j]);
      if (rel > worst) {
        worst = rel;
        where = "grains " + std::to_string(i) + " and " + std::to_string(j);
      }
    }
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double rel = (s.radius_m[i] - s.position_m[i].z) / s.radius_m[i];
      if (m.wall && rel > worst) {
        worst = rel;
        where = "grain " + std::to_string(i) + " and the bottom wall";
      }
    }
    throw RuntimeError("overlap guard: " + where + " overlap by " + num(100 * worst) +
                       "% of the smaller radius at t = " + num(t_) + " s (limit " +
                       num(100 * m.guard) + "%, [run] overlap_guard_rel); the contacts are too " +
                       "soft for these speeds: lower the speeds or dt_s, or raise the stiffness");
  }
}

// ---------------------------------------------------------------- energies
double Simulation::kinetic_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < state_.size(); ++i)
    e += 0.5 * state_.mass_kg[i] * dot(state_.velocity_m_s[i], state_.velocity_m_s[i]);
  return e;
}
double Simulation::rotational_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < state_.size(); ++i)
    e += 0.5 / impl_->inv_inertia[i] *
         dot(state_.angular_velocity_rad_s[i], state_.angular_velocity_rad_s[i]);
  return e;
}
double Simulation::gravitational_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < state_.size(); ++i)
    e -= state_.mass_kg[i] * dot(cfg_.run.gravity_m_s2, state_.position_m[i]);
  return e;
}
double Simulation::contact_energy() const {
  const Impl& m = *impl_;
  double e = 0;
  for (std::size_t p = 0; p < m.pi.size(); ++p) {
    if (!m.hist[p].touching) continue;
    const Vec3 d = m.min_image(state_.position_m[m.pj[p]] - state_.position_m[m.pi[p]]);
    const double delta = state_.radius_m[m.pi[p]] + state_.radius_m[m.pj[p]] - norm(d);
    e += m.normal.recoverable_energy(delta, m.hist[p].delta_max_m) +
         0.5 * m.k_t * dot(m.hist[p].xi_m, m.hist[p].xi_m);
  }
  for (std::size_t i = 0; i < state_.size(); ++i) {
    const ContactHistory& h = m.wall_hist[i];
    if (!h.touching) continue;
    const double delta = state_.radius_m[i] - state_.position_m[i].z;
    e += m.normal.recoverable_energy(delta, h.delta_max_m) + 0.5 * m.k_t * dot(h.xi_m, h.xi_m);
  }
  return e;
}
double Simulation::extra_energy() const {
  double e = 0;
  for (const auto& t : terms_) e += t->energy(state_);
  return e;
}

double Simulation::overlap_quantile_rel(double q) const {
  const Impl& m = *impl_;
  const GrainState& s = state_;
  std::vector<double> rel;
  // Geometric overlaps of the neighbour-list pairs, as the guard's largest
  // (stats().max_overlap_rel) is taken, whatever the committed history says.
  for (std::size_t p = 0; p < m.pi.size(); ++p) {
    const std::uint32_t i = m.pi[p], j = m.pj[p];
    const double delta = s.radius_m[i] + s.radius_m[j] - norm(m.min_image(s.position_m[j] - s.position_m[i]));
    if (delta > 0) rel.push_back(delta / std::min(s.radius_m[i], s.radius_m[j]));
  }
  if (m.wall)
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double delta = s.radius_m[i] - s.position_m[i].z;
      if (delta > 0) rel.push_back(delta / s.radius_m[i]);
    }
  if (rel.empty()) return 0.0;
  // Nearest rank: the smallest value with at least q of the values at or below it.
  const auto n = rel.size();
  const auto rank = static_cast<std::size_t>(std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(n)));
  const std::size_t k = rank == 0 ? 0 : rank - 1;
  std::nth_element(rel.begin(), rel.begin() + static_cast<std::ptrdiff_t>(k), rel.end());
  return rel[k];
}

// ---------------------------------------------------------------- history I/O
std::vector<PairContact> Simulation::contacts() const {
  const Impl& m = *impl_;
  std::vector<PairContact> out;
  for (std::size_t p = 0; p < m.pi.size(); ++p)
    if (m.hist[p].touching) out.push_back({m.pi[p], m.pj[p], m.hist[p]});
  for (std::size_t i = 0; i < m.wall_hist.size(); ++i)
    if (m.wall_hist[i].touching || m.wall_hist[i].loaded)
      out.push_back({static_cast<std::uint32_t>(i), kWall, m.wall_hist[i]});
  std::sort(out.begin(), out.end(), [](const PairContact& a, const PairContact& b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  });
  return out;
}

void Simulation::restore(double t_s, std::uint64_t step, std::int64_t total_contacts,
                         std::int64_t total_wall_contacts,
                         const std::vector<PairContact>& contacts) {
  (void)t_s;
  Impl& m = *impl_;
  step_ = step;
  t_ = static_cast<double>(step_) * dt_;
  total_contacts_ = total_contacts;
  total_wall_contacts_ = total_wall_contacts;
  for (auto& h : m.hist) h = ContactHistory{};
  m.rebuild(state_);
  ++rebuilds_;
  for (auto& h : m.hist) h = ContactHistory{};
  for (auto& h : m.wall_hist) h = ContactHistory{};
  std::size_t p = 0;
  for (const PairContact& c : contacts) {
    if (c.i >= state_.size()) throw InputError("checkpoint contact refers to grain " + std::to_string(c.i));
    if (c.j == kWall) {
      m.wall_hist[c.i] = c.history;
      continue;
    }
    while (p < m.pi.size() && (m.pi[p] < c.i || (m.pi[p] == c.i && m.pj[p] < c.j))) ++p;
    if (p >= m.pi.size() || m.pi[p] != c.i || m.pj[p] != c.j)
      throw InputError("checkpoint contact " + std::to_string(c.i) + "-" + std::to_string(c.j) +
                       " is not a neighbour pair of the checkpointed positions");
    m.hist[p] = c.history;
  }
}

// ---------------------------------------------------------------- diagnostics
double bed_height(const GrainState& s, double quantile) {
  if (s.size() == 0) return 0.0;
  std::vector<double> tops(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) tops[i] = s.position_m[i].z + s.radius_m[i];
  const auto k = static_cast<std::size_t>(
      std::clamp(std::ceil(quantile * static_cast<double>(s.size())) - 1.0, 0.0,
                 static_cast<double>(s.size() - 1)));
  std::nth_element(tops.begin(), tops.begin() + static_cast<long>(k), tops.end());
  return tops[k];
}

double centre_of_mass_height(const GrainState& s) {
  double mz = 0, mt = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    mz += s.mass_kg[i] * s.position_m[i].z;
    mt += s.mass_kg[i];
  }
  return mt > 0 ? mz / mt : 0.0;
}

double mean_abs_height_spread(const GrainState& s) {
  const double zc = centre_of_mass_height(s);
  double acc = 0;
  for (std::size_t i = 0; i < s.size(); ++i) acc += std::abs(zc - s.position_m[i].z);
  return s.size() ? acc / static_cast<double>(s.size()) : 0.0;
}

double packing_fraction(const GrainState& s, double lx, double ly, double z_lo, double z_hi) {
  if (!(z_hi > z_lo)) return 0.0;
  // Volume of a sphere of radius r (centre at 0) below height h: π(r+h)²(2r−h)/3.
  auto below = [](double r, double h) {
    if (h <= -r) return 0.0;
    if (h >= r) return 4.0 / 3.0 * constants::pi * r * r * r;
    return constants::pi * (r + h) * (r + h) * (2 * r - h) / 3.0;
  };
  double v = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double r = s.radius_m[i], z = s.position_m[i].z;
    v += below(r, z_hi - z) - below(r, z_lo - z);
  }
  return v / (lx * ly * (z_hi - z_lo));
}

double max_speed(const GrainState& s) {
  double v2 = 0;
  for (const auto& v : s.velocity_m_s) v2 = std::max(v2, dot(v, v));
  return std::sqrt(v2);
}

}  // namespace selfcharge::dem
