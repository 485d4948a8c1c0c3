// The measured bed-state table of docs/dem.md: for each kick reading, the
// agitated bed from ONE settled state per box (mechanics only).
//
//   bed_state CONFIG.toml OUT.json [agitation_s] [variant ...]
//
// CONFIG is a generated-bed config (e.g. sample_data/dem_bed.toml; the
// charge model must be off). A variant is a kick reading with optional
// changes of the config, `READING[:key=value]...`, keys in any order:
//   kf=F  kick_factor F (V = F sqrt(2 g R̄)); default the config's,
//   kx=S  both Walton–Braun stiffnesses × S (k_l/k_u, hence the
//         restitution, unchanged; the automatic dt follows, ∝ 1/sqrt(S)),
//   e=E   Walton–Braun restitution E in (0, 1]: k_u = k_l / E² (after kx),
//         k_l kept — the binary restitution of the linear hysteretic law is
//         e = sqrt(k_l/k_u) (Walton & Braun 1986), and k_l sets the overlap
//         of a loading contact, so the loading side stays the paper's,
//   ku=K  k_u × K directly (after kx; e = sqrt(k_l/(K k_u))); not with e=,
//   mu=M  Coulomb friction M >= 0 (paper 0.4),
//   td=Z  tangential_damping_ratio Z in [0, 1].
// Default variants: set_on_touch, max_on_release, additive, quadrature.
// The bed is settled once per normal stiffness pair (k_l, k_u) (no kicks,
// the config's settling rule; a stiffness change needs its own settle, since
// the overlaps and dt differ), its state kept in memory as a continuation
// point (RunCheckpoint), and every variant of that pair continues from that
// same state for agitation_s (default 0.6 s) — so variants of one pair differ
// only by the kick, the friction and the tangential damping (those act from
// the first kicked step on; the settled packing is the config's). A release reading gets the one start kick of its resting grains
// (kick_resting_at_start), as a run of that reading would.
//
// Measured over the agitation after its first 0.1 s (frames every 5 ms):
// the dense top and the 99th-percentile grain top (in D̄), per one-D̄ slice
// the grains, solid fraction, granular temperature, touching pairs and the
// collision rate (grain–grain first touches by the height of the pair's
// midpoint, per second), the highest slice with collisions, whether the bed
// reaches >= 1.5 x its settled p99 height with collisions in every slice up
// to there ("collisional"), the largest overlap over every step (and over the
// averaging window alone), an overlap-guard trip
// (the time, the message) if there is one, and the CPU time of the settle
// and of each variant; per frame the p99 top and the kinetic energy per grain,
// and their means over the window's two halves (is it stationary?). Not a ctest: each variant costs minutes of CPU.
// bed_state_table.py turns OUT.json into the docs' table rows.
#include <algorithm>
#include <ctime>
#include <map>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "selfcharge/analysis/bed_frame.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/dem/run.hpp"
#include "selfcharge/io/json.hpp"

using namespace selfcharge;
using namespace selfcharge::dem;

namespace {

constexpr std::size_t kSlices = 40;
constexpr double kTransient = 0.1;  // s of agitation left out of the averages
constexpr double kFrame = 0.005;    // s between measured frames

// Grain–grain first touches by the height of the pair's midpoint.
struct CollisionCounter : ContactHook {
  double slice_m = 0;
  bool counting = false;
  std::vector<double> by_slice = std::vector<double>(kSlices, 0.0);
  double wall = 0;
  void on_first_touch(std::span<const ContactEvent> ev, GrainState& s, std::uint64_t) override {
    if (!counting) return;
    for (const ContactEvent& e : ev) {
      if (e.j == kWall) {
        wall += 1;
        continue;
      }
      const double z = 0.5 * (s.position_m[e.i].z + s.position_m[e.j].z);
      by_slice[std::min(kSlices - 1, static_cast<std::size_t>(std::max(0.0, z) / slice_m))] += 1;
    }
  }
};

struct Profile {
  std::vector<double> grains = std::vector<double>(kSlices, 0.0), phi = grains, temp = grains,
                      contacts = grains;
  double p99 = 0, dense = 0, max_top = 0;
  int frames = 0;
  // Per frame, to see whether the window is stationary: time from the first
  // kick, p99 top, kinetic energy per grain (translational + rotational).
  std::vector<double> t_s, p99_m, ke_J;
};

double p99_top(const GrainState& s) {
  std::vector<double> tops(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) tops[i] = s.position_m[i].z + s.radius_m[i];
  std::sort(tops.begin(), tops.end());
  return tops[std::min(tops.size() - 1, static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(tops.size()))) - 1)];
}

// One frame's slices, dense top and p99 top as the dem job's frame
// observables compute them (analysis::frame_observables).
void add_frame(const DemRun& run, Profile& p) {
  const Simulation& sim = run.sim();
  const GrainState& s = sim.state();
  const analysis::FrameObservables f = analysis::frame_observables(run, kSlices);
  double top = 0;
  for (std::size_t i = 0; i < s.size(); ++i) top = std::max(top, s.position_m[i].z + s.radius_m[i]);
  for (std::size_t k = 0; k < kSlices; ++k) {
    p.grains[k] += f.grains[k];
    p.temp[k] += f.temperature_m2_s2[k];
    p.phi[k] += f.solid_fraction[k];
    p.contacts[k] += f.contacts[k];
  }
  p.dense += f.dense_top_m;
  p.p99_m.push_back(f.p99_top_m);
  p.ke_J.push_back((sim.kinetic_energy() + sim.rotational_energy()) / static_cast<double>(s.size()));
  p.p99 += f.p99_top_m;
  p.max_top = std::max(p.max_top, top);
  ++p.frames;
}

double cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

KickMode parse_mode(const std::string& m) {
  KickMode k{};
  if (!kick_mode_from_string(m, k)) throw InputError("unknown kick reading '" + m + "'");
  return k;
}

struct Variant {
  std::string spec;
  KickMode mode = KickMode::kQuadrature;
  double kick_factor = -1;  // < 0: the config's
  double k_scale = 1;
  double restitution = -1;  // < 0: the config's k_u (after k_scale)
  double ku_scale = 1;
  double friction = -1;     // < 0: the config's
  double tangential_damping = -1;  // < 0: the config's
};

Variant parse_variant(const std::string& spec) {
  Variant v;
  v.spec = spec;
  std::size_t pos = spec.find(':');
  v.mode = parse_mode(spec.substr(0, pos));
  while (pos != std::string::npos) {
    const std::size_t next = spec.find(':', pos + 1);
    const std::string kv = spec.substr(pos + 1, next == std::string::npos ? std::string::npos : next - pos - 1);
    const std::size_t eq = kv.find('=');
    if (eq == std::string::npos) throw InputError("variant '" + spec + "': '" + kv + "' is not key=value");
    const std::string key = kv.substr(0, eq);
    double val = 0;
    try {
      val = std::stod(kv.substr(eq + 1));
    } catch (const std::exception&) {
      throw InputError("variant '" + spec + "': '" + kv + "' needs a number");
    }
    if (key == "kf" && std::isfinite(val) && val >= 0) v.kick_factor = val;
    else if (key == "kx" && std::isfinite(val) && val > 0) v.k_scale = val;
    else if (key == "e" && std::isfinite(val) && val > 0 && val <= 1) v.restitution = val;
    else if (key == "ku" && std::isfinite(val) && val > 0) v.ku_scale = val;
    else if (key == "mu" && std::isfinite(val) && val >= 0) v.friction = val;
    else if (key == "td" && std::isfinite(val) && val >= 0 && val <= 1) v.tangential_damping = val;
    else
      throw InputError("variant '" + spec + "': unknown or invalid '" + kv +
                       "' (kf=F >= 0, kx=S > 0, e=E in (0, 1], ku=K > 0, mu=M >= 0, td=Z in [0, 1])");
    pos = next;
  }
  if (v.restitution > 0 && v.ku_scale != 1)
    throw InputError("variant '" + spec + "': give e= or ku=, not both");
  return v;
}

// The normal contact of a variant: both stiffnesses × kx, then k_u from the
// restitution (k_u = k_l/e²) or × ku.
DemConfig with_stiffness(DemConfig c, const Variant& v) {
  c.contact.k_load_N_m *= v.k_scale;
  c.contact.k_unload_N_m *= v.k_scale;
  if (v.restitution > 0) c.contact.k_unload_N_m = c.contact.k_load_N_m / (v.restitution * v.restitution);
  c.contact.k_unload_N_m *= v.ku_scale;
  return c;
}

// Everything of a variant but the normal contact (which needs its own settle).
DemConfig with_kick_and_tangential(DemConfig c, const Variant& v) {
  if (v.kick_factor >= 0) c.run.kick_factor = v.kick_factor;
  if (v.friction >= 0) c.contact.friction = v.friction;
  if (v.tangential_damping >= 0) c.contact.tangential_damping_ratio = v.tangential_damping;
  return c;
}

struct Settled {
  RunCheckpoint cp;
  double p99_m = 0;
  io::Json info;
};

io::Json run_reading(const DemConfig& base, const RunCheckpoint& settled, double settled_p99,
                     KickMode mode, double agitation_s) {
  const double cpu0 = cpu_s();
  DemConfig c = base;
  c.run.kick = true;
  c.run.kick_mode = mode;
  c.run.t_end_s = agitation_s;
  RunCheckpoint cp = settled;
  cp.phase = Phase::kAgitation;
  cp.kicks_enabled = true;
  auto run = DemRun::from_checkpoint(c, cp);
  Simulation& sim = run->mutable_sim();
  const double D = 2 * sim.radius_mean_m();
  if (mode != KickMode::kSetOnTouch && c.run.kick_resting_at_start) (void)sim.kick_resting_grains();
  auto counter = std::make_unique<CollisionCounter>();
  CollisionCounter* cc = counter.get();
  cc->slice_m = D;
  sim.set_contact_hook(std::move(counter));
  Profile p;
  const double t0 = sim.time_s();
  const auto frame_every = static_cast<std::uint64_t>(std::llround(kFrame / sim.dt_s()));
  double max_overlap = 0, guard_t = -1;
  std::string guard_msg;
  const std::int64_t col0 = sim.total_contacts(), wall0 = sim.total_wall_contacts();
  std::int64_t col_window0 = -1, wall_window0 = -1;
  // One step per advance: the largest overlap is taken over every step (a
  // sample every frame would miss the peaks of single collisions).
  double max_overlap_window = 0;
  std::uint64_t steps = 0;
  try {
    while (!run->advance(1, nullptr, nullptr)) {
      const double ov = sim.stats().max_overlap_rel;
      max_overlap = std::max(max_overlap, ov);
      if (cc->counting) max_overlap_window = std::max(max_overlap_window, ov);
      if (++steps % frame_every != 0) continue;
      if (sim.time_s() - t0 >= kTransient) {
        if (!cc->counting) {
          cc->counting = true;
          col_window0 = sim.total_contacts();
          wall_window0 = sim.total_wall_contacts();
        }
        add_frame(*run, p);
        p.t_s.push_back(sim.time_s() - t0);
      }
    }
    max_overlap = std::max(max_overlap, sim.stats().max_overlap_rel);  // the last step
  } catch (const RuntimeError& e) {
    guard_t = sim.time_s() - t0;
    guard_msg = e.what();
    max_overlap = std::max(max_overlap, sim.stats().max_overlap_rel);  // the step that tripped
  }
  const double window = sim.time_s() - t0 - kTransient;
  io::Json j;
  j["reading"] = to_string(mode);
  j["kick_factor"] = c.run.kick_factor;
  j["k_load_N_m"] = c.contact.k_load_N_m;
  j["k_unload_N_m"] = c.contact.k_unload_N_m;
  j["restitution"] = c.contact.restitution();
  j["friction"] = c.contact.friction;
  j["tangential_damping_ratio"] = c.contact.tangential_damping_ratio;
  j["dt_s"] = sim.dt_s();
  j["cpu_s"] = cpu_s() - cpu0;
  j["box"] = to_string(c.box.reading);
  j["box_side_m"] = c.box.lx_m;
  j["kick_speed_m_s"] = sim.kick_speed_m_s();
  j["agitation_s"] = sim.time_s() - t0;
  j["window_s"] = window;
  j["frames"] = p.frames;
  j["settled_p99_D"] = settled_p99 / D;
  j["max_overlap_rel"] = max_overlap;
  j["max_overlap_window_rel"] = max_overlap_window;  // after the first kTransient
  j["overlap_guard_tripped"] = guard_t >= 0;
  j["overlap_guard_t_s"] = guard_t >= 0 ? io::Json(guard_t) : io::Json(nullptr);
  j["overlap_guard_message"] = guard_msg;
  j["collisions_per_s"] = window > 0 && col_window0 >= 0 ? io::Json(static_cast<double>(sim.total_contacts() - col_window0) / window) : io::Json(nullptr);
  j["wall_collisions_per_s"] = window > 0 && wall_window0 >= 0 ? io::Json(static_cast<double>(sim.total_wall_contacts() - wall_window0) / window) : io::Json(nullptr);
  (void)col0;
  (void)wall0;
  if (p.frames == 0) return j;
  const double nf = p.frames;
  const double p99 = p.p99 / nf, dense = p.dense / nf;
  j["p99_top_D"] = p99 / D;
  j["dense_top_D"] = dense / D;
  j["max_top_D"] = p.max_top / D;
  io::Json h = io::Json::array(), g = h, phi = h, T = h, ct = h, rate = h, rate_per_grain = h;
  std::size_t top_collisions = 0;
  for (std::size_t k = 0; k < kSlices; ++k) {
    h.push_back(static_cast<double>(k) + 0.5);
    g.push_back(p.grains[k] / nf);
    phi.push_back(p.phi[k] / nf);
    T.push_back(p.temp[k] / nf);
    ct.push_back(p.contacts[k] / nf);
    const double r = cc->by_slice[k] / window;
    rate.push_back(r);
    rate_per_grain.push_back(p.grains[k] > 0 ? r / (p.grains[k] / nf) : 0.0);
    if (cc->by_slice[k] > 0) top_collisions = k + 1;
  }
  // Collisional up to 1.5 x the settled height: the mean p99 top reaches it
  // and every slice up to there has collisions.
  const std::size_t need = static_cast<std::size_t>(std::ceil(1.5 * settled_p99 / D));
  bool throughout = true;
  for (std::size_t k = 0; k < std::min(need, kSlices); ++k) throughout = throughout && cc->by_slice[k] > 0;
  // Stationarity: the mean p99 top and kinetic energy over the first and the
  // second half of the window's frames.
  {
    const std::size_t h2 = p.p99_m.size() / 2;
    auto mean = [](const std::vector<double>& v, std::size_t a, std::size_t b) {
      double m = 0;
      for (std::size_t k = a; k < b; ++k) m += v[k];
      return b > a ? m / static_cast<double>(b - a) : 0.0;
    };
    j["p99_top_halves_D"] = {mean(p.p99_m, 0, h2) / D, mean(p.p99_m, h2, p.p99_m.size()) / D};
    j["kinetic_energy_halves_J_per_grain"] = {mean(p.ke_J, 0, h2), mean(p.ke_J, h2, p.ke_J.size())};
    io::Json pd = io::Json::array();
    for (double v : p.p99_m) pd.push_back(v / D);
    j["frames_series"] = {{"t_s", p.t_s}, {"p99_top_D", pd}, {"kinetic_energy_J_per_grain", p.ke_J}};
  }
  j["highest_slice_with_collisions_D"] = static_cast<double>(top_collisions);
  j["reaches_1_5_settled_with_collisions"] = p99 >= 1.5 * settled_p99 && throughout;
  j["by_height"] = {{"height_D", h},
                    {"grains", g},
                    {"solid_fraction", phi},
                    {"granular_temperature_m2_s2", T},
                    {"contacts", ct},
                    {"collisions_per_s", rate},
                    {"collisions_per_grain_per_s", rate_per_grain}};
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: bed_state CONFIG.toml OUT.json [agitation_s] [READING[:kf=F][:kx=S][:e=E|:ku=K][:mu=M][:td=Z] ...]\n");
    return 2;
  }
  try {
    DemConfig base = load_dem_config(argv[1]);
    if (base.charging.active() || !base.grains.empty())
      throw InputError(std::string(argv[1]) + ": the bed-state table is for generated beds with chi_e = eta = 0");
    double agitation = 0.6;
    if (argc > 3) {
      char* end = nullptr;
      agitation = std::strtod(argv[3], &end);
      if (end == argv[3] || *end != '\0' || !(agitation > 0.1))
        throw InputError(std::string("agitation_s must be a number > 0.1 (the transient left out), got '") + argv[3] + "'");
    }
    std::vector<Variant> variants;
    for (int a = 4; a < argc; ++a) variants.push_back(parse_variant(argv[a]));
    if (variants.empty())
      for (const char* m : {"set_on_touch", "max_on_release", "additive", "quadrature"})
        variants.push_back(parse_variant(m));
    for (const Variant& v : variants) {
      const DemConfig c = with_kick_and_tangential(with_stiffness(base, v), v);
      std::string err;
      if (!c.IsValid(&err)) throw InputError("variant '" + v.spec + "': " + err);
    }
    io::Json out;
    out["config"] = argv[1];
    out["agitation_s"] = agitation;
    out["settles"] = io::Json::array();
    out["readings"] = io::Json::array();
    std::map<std::pair<double, double>, Settled> settled;  // by (k_l, k_u)
    for (const Variant& v : variants) {
      const DemConfig vc = with_stiffness(base, v);
      const std::pair<double, double> key{vc.contact.k_load_N_m, vc.contact.k_unload_N_m};
      auto it = settled.find(key);
      if (it == settled.end()) {
        // Settle once per stiffness (no kicks), keep the state.
        const double cpu0 = cpu_s();
        DemConfig sc = vc;
        sc.run.kick = false;
        sc.run.t_end_s = 0.0;
        DemRun settle(sc);
        settle.advance(0, nullptr, nullptr);
        Settled st;
        st.cp = settle.checkpoint_state();
        st.p99_m = p99_top(settle.sim().state());
        const double D = 2 * settle.sim().radius_mean_m();
        st.info = {{"k_scale", v.k_scale},
                   {"k_load_N_m", sc.contact.k_load_N_m},
                   {"k_unload_N_m", sc.contact.k_unload_N_m},
                   {"dt_s", settle.sim().dt_s()},
                   {"end_s", settle.settle().end_s},
                   {"reason", settle.settle().reason},
                   {"max_speed_m_s", settle.settle().max_speed_m_s},
                   {"packing_fraction", settle.settle().packing_fraction},
                   {"p99_top_D", st.p99_m / D},
                   {"wall_s", settle.wall_s()},
                   {"cpu_s", cpu_s() - cpu0}};
        std::fprintf(stderr,
                     "bed_state: k x%g settled at %.4g s (%s), max speed %.3g m/s, p99 top %.2f D, "
                     "dt %.3g s, %.4g s CPU\n",
                     v.k_scale, settle.settle().end_s, settle.settle().reason.c_str(),
                     settle.settle().max_speed_m_s, st.p99_m / D, settle.sim().dt_s(),
                     st.info["cpu_s"].get<double>());
        out["settles"].push_back(st.info);
        if (key == std::pair{base.contact.k_load_N_m, base.contact.k_unload_N_m}) out["settle"] = st.info;
        it = settled.emplace(key, std::move(st)).first;
      }
      const DemConfig rc = with_kick_and_tangential(vc, v);
      io::Json j = run_reading(rc, it->second.cp, it->second.p99_m, v.mode, agitation);
      j["variant"] = v.spec;
      j["k_scale"] = v.k_scale;
      std::fprintf(stderr,
                   "bed_state: %-24s p99 %.2f D, dense %.2f D, max %.1f D, collisions %.3g/s, "
                   "max overlap %.3g, guard %s, collisional %s, %.4g s CPU\n",
                   v.spec.c_str(), j.value("p99_top_D", 0.0), j.value("dense_top_D", 0.0),
                   j.value("max_top_D", 0.0),
                   j["collisions_per_s"].is_null() ? 0.0 : j["collisions_per_s"].get<double>(),
                   j["max_overlap_rel"].get<double>(),
                   j["overlap_guard_tripped"].get<bool>() ? "TRIPPED" : "ok",
                   j.value("reaches_1_5_settled_with_collisions", false) ? "yes" : "no",
                   j["cpu_s"].get<double>());
      out["readings"].push_back(j);
      // After every variant, to a temporary then renamed: a long run keeps what it has.
      const std::string tmp = std::string(argv[2]) + ".tmp";
      {
        std::ofstream f(tmp);
        f << out.dump(1) << "\n";
        if (!f) throw RuntimeError("cannot write " + tmp);
      }
      if (std::rename(tmp.c_str(), argv[2]) != 0) throw RuntimeError("cannot rename " + tmp + " to " + argv[2]);
    }
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "bed_state: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bed_state: error: %s\n", e.what());
    return 1;
  }
}
