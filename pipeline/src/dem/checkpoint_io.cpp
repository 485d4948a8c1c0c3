// checkpoint.h5: the plain RunCheckpoint of a DEM run, written and read back
// (the continuation is bit-identical to the uninterrupted run).
#include <unistd.h>

#include <filesystem>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "h5_layout.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"
#include "selfcharge/core/interrupt.hpp"
#include "selfcharge/dem/electrostatics.hpp"
#include "selfcharge/io/h5.hpp"
#include "selfcharge/pipeline/dem.hpp"

namespace selfcharge::pipeline {

using dem::GrainState;
using dem::PairContact;
using dem::Vec3;
using dem::kWall;

namespace {
std::vector<double> to_double(const std::vector<std::uint64_t>& v) {
  return std::vector<double>(v.begin(), v.end());
}
std::vector<std::int64_t> to_i64(const std::vector<double>& v) {
  std::vector<std::int64_t> o(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) o[i] = static_cast<std::int64_t>(v[i]);
  return o;
}

// The electrostatics' state, field by field from its table
// (dem::electrostatics_state_fields): scalars as attributes of `group`,
// vectors as datasets in it.
template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

void write_electrostatics_state(io::H5Writer& w, const std::string& group, const dem::ElectrostaticsState& e) {
  for (const auto& f : dem::electrostatics_state_fields()) {
    const std::string path = group + "/" + f.name;
    std::visit(Overloaded{
                   [&](std::int64_t dem::ElectrostaticsState::*m) { w.set_attr(group, f.name, e.*m); },
                   [&](std::uint64_t dem::ElectrostaticsState::*m) {
                     w.set_attr(group, f.name, static_cast<std::int64_t>(e.*m));
                   },
                   [&](double dem::ElectrostaticsState::*m) { w.set_attr(group, f.name, e.*m); },
                   [&](std::vector<double> dem::ElectrostaticsState::*m) {
                     const auto& v = e.*m;
                     const std::vector<std::size_t> dims =
                         f.columns ? std::vector<std::size_t>{v.size() / f.columns, f.columns}
                                   : std::vector<std::size_t>{v.size()};
                     w.write(path, std::span<const double>(v), dims, {f.units, f.long_name});
                   },
                   [&](std::vector<std::int64_t> dem::ElectrostaticsState::*m) {
                     const auto& v = e.*m;
                     w.write(path, std::span<const std::int64_t>(v), {v.size()}, {f.units, f.long_name});
                   }},
               f.member);
  }
}

void read_electrostatics_state(const io::H5Reader& r, const std::string& group, dem::ElectrostaticsState& e) {
  for (const auto& f : dem::electrostatics_state_fields()) {
    const std::string path = group + "/" + f.name;
    auto i64 = [&] { return static_cast<std::int64_t>(r.attr_double(group, f.name)); };
    std::visit(Overloaded{
                   [&](std::int64_t dem::ElectrostaticsState::*m) {
                     if (!f.optional || r.has_attr(group, f.name)) e.*m = i64();
                   },
                   [&](std::uint64_t dem::ElectrostaticsState::*m) {
                     if (!f.optional || r.has_attr(group, f.name)) e.*m = static_cast<std::uint64_t>(i64());
                   },
                   [&](double dem::ElectrostaticsState::*m) {
                     if (!f.optional || r.has_attr(group, f.name)) e.*m = r.attr_double(group, f.name);
                   },
                   [&](std::vector<double> dem::ElectrostaticsState::*m) {
                     if (!f.optional || r.exists(path)) e.*m = r.read(path).data;
                   },
                   [&](std::vector<std::int64_t> dem::ElectrostaticsState::*m) {
                     if (!f.optional || r.exists(path)) e.*m = to_i64(r.read(path).data);
                   }},
               f.member);
  }
}

// The charge model's continuation state (charge.hpp ChargingCheckpoint).
void write_charge_state(io::H5Writer& w, const dem::RunCheckpoint& cp) {
  w.create_group("/charging");
  w.set_attr("/charging", "enabled", static_cast<std::int64_t>(cp.charging));
  w.set_attr("/charging", "initial_total_charge_C", cp.initial_total_charge_C);
  if (!cp.charging) return;
  const std::string E = "/charging/electrostatics";
  w.create_group(E);
  write_electrostatics_state(w, E, cp.charge_state.electrostatics);
  const dem::NeutralisationState& nt = cp.charge_state.neutralisation;
  const std::string N = "/charging/neutralisation";
  w.create_group(N);
  w.set_attr(N, "first_touches", nt.first_touches);
  w.set_attr(N, "retouches", nt.retouches);
  w.set_attr(N, "wall_touches", nt.wall_touches);
  w.write(N + "/pair_i", std::span<const std::int64_t>(nt.pair_i), {nt.pair_i.size()}, {"1", "touched pairs not yet separated: i"});
  w.write(N + "/pair_j", std::span<const std::int64_t>(nt.pair_j), {nt.pair_j.size()}, {"1", "j"});
  const auto steps = to_double(nt.last_touch_step);
  w.write(N + "/last_touch_step", std::span<const double>(steps), {steps.size()}, {"1", "last step in touch"});
}

void read_charge_state(const io::H5Reader& r, dem::RunCheckpoint& cp) {
  cp.charging = r.attr_double("/charging", "enabled") != 0.0;
  cp.initial_total_charge_C = r.attr_double("/charging", "initial_total_charge_C");
  if (!cp.charging) return;
  read_electrostatics_state(r, "/charging/electrostatics", cp.charge_state.electrostatics);
  auto i64 = [&](const std::string& o, const char* k) {
    return static_cast<std::int64_t>(r.attr_double(o, k));
  };
  dem::NeutralisationState& nt = cp.charge_state.neutralisation;
  const std::string N = "/charging/neutralisation";
  nt.first_touches = i64(N, "first_touches");
  nt.retouches = i64(N, "retouches");
  nt.wall_touches = i64(N, "wall_touches");
  nt.pair_i = to_i64(r.read(N + "/pair_i").data);
  nt.pair_j = to_i64(r.read(N + "/pair_j").data);
  for (double v : r.read(N + "/last_touch_step").data)
    nt.last_touch_step.push_back(static_cast<std::uint64_t>(v));
}
}  // namespace

void write_checkpoint(const std::filesystem::path& path, const dem::DemConfig& cfg,
                      const dem::RunCheckpoint& cp, const StreamCounts& counts) {
  const GrainState& g = cp.grains;
  const std::size_t n = g.size();
  io::H5Writer w(path);
  w.create_group("/meta");
  w.set_attr("/meta", "format", std::string(kCheckpointFormat));
  w.set_attr("/meta", "config_fnv1a", dem::config_fingerprint(cfg));
  // The same without the options a resume may change (dem::kResumableKeys).
  w.set_attr("/meta", "config_fnv1a_resumable", dem::config_resume_fingerprint(cfg));
  w.set_attr("/meta", "first_touch_gap_rel", cfg.charging.separation_gap_rel);
  w.set_attr("/meta", "step", static_cast<std::int64_t>(cp.step));
  w.set_attr("/meta", "time_s", cp.time_s);
  w.set_attr("/meta", "phase", static_cast<std::int64_t>(cp.phase));
  w.set_attr("/meta", "kicks_enabled", static_cast<std::int64_t>(cp.kicks_enabled));
  w.set_attr("/meta", "total_contacts", cp.total_contacts);
  w.set_attr("/meta", "total_wall_contacts", cp.total_wall_contacts);
  w.set_attr("/meta", "settle_end_s", cp.settle.end_s);
  w.set_attr("/meta", "settle_end_step", static_cast<std::int64_t>(cp.settle.end_step));
  w.set_attr("/meta", "settle_reason", cp.settle.reason.empty() ? std::string("-") : cp.settle.reason);
  w.set_attr("/meta", "settle_max_speed_m_s", cp.settle.max_speed_m_s);
  w.set_attr("/meta", "packing_fraction_settled", cp.settle.packing_fraction);
  w.set_attr("/meta", "wall_s", cp.wall_s);
  w.set_attr("/meta", "grains", static_cast<std::int64_t>(n));
  w.set_attr("/meta", "stream_samples", static_cast<std::int64_t>(counts.samples));
  w.set_attr("/meta", "stream_frames", static_cast<std::int64_t>(counts.frames));
  auto put3 = [&](const char* name, const std::vector<Vec3>& v, const char* units) {
    const auto f = flat3(v);
    w.write(std::string("/state/") + name, std::span<const double>(f), {n, 3}, {units, name});
  };
  put3("position_m", g.position_m, "m");
  put3("velocity_m_s", g.velocity_m_s, "m/s");
  put3("angular_velocity_rad_s", g.angular_velocity_rad_s, "rad/s");
  put3("force_N", g.force_N, "N");
  put3("torque_Nm", g.torque_Nm, "N m");
  std::vector<double> q;
  for (const auto& o : g.orientation) q.insert(q.end(), {o.w, o.x, o.y, o.z});
  std::vector<double> ch;
  for (const auto& c : g.charges_C) ch.insert(ch.end(), c.begin(), c.end());
  w.write("/state/orientation", std::span<const double>(q), {n, 4}, {"1", "quaternion w x y z"});
  w.write("/state/charges_C", std::span<const double>(ch), {n, 6}, {"C", "domain charges"});
  // Contact history (LAMMPS' lesson: a restart without it is a different run).
  std::vector<std::int64_t> ci, cj, flags;
  std::vector<double> dmax, xi;
  for (const auto& c : cp.contacts) {
    ci.push_back(c.i);
    cj.push_back(c.j == kWall ? -1 : static_cast<std::int64_t>(c.j));
    // Bits 0, 1, 2: touching, loaded, kicked; from bit 3 the wall contact's
    // age in steps (ContactHistory; both 0 in checkpoints written before them).
    flags.push_back(c.history.touching | (c.history.loaded << 1) | (c.history.kicked << 2) |
                    (static_cast<std::int64_t>(c.history.age_steps) << 3));
    dmax.push_back(c.history.delta_max_m);
    xi.insert(xi.end(), {c.history.xi_m.x, c.history.xi_m.y, c.history.xi_m.z});
  }
  const std::size_t m = cp.contacts.size();
  w.write("/contacts/i", std::span<const std::int64_t>(ci), {m}, {"1", "grain i"});
  w.write("/contacts/j", std::span<const std::int64_t>(cj), {m}, {"1", "grain j (-1: bottom wall)"});
  w.write("/contacts/flags", std::span<const std::int64_t>(flags), {m}, {"1", "1 touching | 2 loaded | 4 kicked | 8 x wall contact age (steps)"});
  w.write("/contacts/delta_max_m", std::span<const double>(dmax), {m}, {"m", "Walton-Braun max overlap"});
  w.write("/contacts/xi_m", std::span<const double>(xi), {m, 3}, {"m", "Cundall-Strack spring"});
  write_charge_state(w, cp);
  w.close();
}

namespace {
dem::RunCheckpoint read_state(const io::H5Reader& r, const std::filesystem::path& path, StreamCounts* counts);
}  // namespace

dem::RunCheckpoint read_settled_bed(const std::filesystem::path& path) {
  io::H5Reader r(path);
  if (!r.exists("/meta") || r.attr_string("/meta", "format") != kCheckpointFormat)
    throw InputError(path.string() + " is not a settled bed of this selfcharge version; remove it to settle again");
  return read_state(r, path, nullptr);
}

dem::RunCheckpoint settle_bed(const dem::DemConfig& config, const std::filesystem::path& path) {
  dem::DemConfig cfg = config;
  cfg.run.t_end_s = 0;
  // The neutralisation hook settles with the bed, so that the pairs touching
  // at the end of settling are disarmed as in a run that settles itself; no
  // grain carries charge while settling, so chi_e and eta change nothing.
  cfg.charging.chi_e = 0;
  cfg.charging.eta = 1;
  if (!cfg.grains.empty()) throw InputError("a settled bed is of a generated bed ([bed] grains), not of a scene");
  if (!cfg.run.settle) throw InputError("a settled bed needs [run] settle = true");
  dem::DemRun run(cfg);
  // SIGINT/SIGTERM stop the settling (nothing is written: the rerun settles again).
  run.set_stop_check([] { return interrupt_signal() != 0; });
  if (!run.advance(0, nullptr, nullptr))
    throw RuntimeError("interrupted by " + interrupt_signal_name() + " while settling the shared bed");
  const dem::RunCheckpoint cp = run.checkpoint_state();
  // Shards of one sweep (--shard, Slurm arrays) may settle at the same time:
  // each writes its own temporary, and the renames land the same bed.
  const std::filesystem::path tmp = path.string() + ".partial-" + std::to_string(::getpid());
  write_checkpoint(tmp, cfg, cp, {0, 0});
  std::filesystem::rename(tmp, path);
  return cp;
}

dem::RunCheckpoint read_checkpoint(const std::filesystem::path& path, const dem::DemConfig& cfg,
                                   StreamCounts* counts) {
  io::H5Reader r(path);
  if (!r.exists("/meta") || r.attr_string("/meta", "format") != kCheckpointFormat)
    throw InputError(path.string() + " is not a checkpoint of this selfcharge version; start the run "
                     "again without {resume}");
  // The same text, or one that differs only in the resumable options
  // ([run] t_end_s, overlap_guard_rel); checkpoints written before those
  // existed need the same text.
  auto resumable_matches = [&] {
    try {
      return r.attr_string("/meta", "config_fnv1a_resumable") == dem::config_resume_fingerprint(cfg);
    } catch (const InputError&) {
      return false;  // a checkpoint from before the resumable options
    }
  };
  if (r.attr_string("/meta", "config_fnv1a") != dem::config_fingerprint(cfg) && !resumable_matches())
    throw InputError("the config differs from the one " + path.string() +
                     " was written with in more than [run] t_end_s and overlap_guard_rel (the options "
                     "a resume may change); {resume} with that config file");
  // The same text can mean another model when a default changed between the
  // build that wrote the checkpoint and this one: the first-touch gap's
  // default went from 0.05 to 0.25. The checkpoint records the gap it ran
  // with; before it did, the gap was the text's own, or else the default of
  // then, 0.05. A resume under another gap would continue with other
  // physics, so it is refused.
  if (cfg.charging.first_touch == dem::FirstTouchRule::kGap) {
    const bool recorded = r.has_attr("/meta", "first_touch_gap_rel");
    const double ran = recorded ? r.attr_double("/meta", "first_touch_gap_rel")
                                : (cfg.charging.separation_gap_given ? cfg.charging.separation_gap_rel : 0.05);
    if (ran != cfg.charging.separation_gap_rel)
      throw InputError(path.string() + " ran with the first-touch gap " + format_number(ran) + " R" +
                       (recorded ? "" : " (the default of the build that wrote it)") + "; this config gives " +
                       format_number(cfg.charging.separation_gap_rel) +
                       " R, so a resume would change the model: finish it with that build, or start again without "
                       "{resume}");
  }
  return read_state(r, path, counts);
}

namespace {
dem::RunCheckpoint read_state(const io::H5Reader& r, const std::filesystem::path& path, StreamCounts* counts) {
  dem::RunCheckpoint cp;
  const auto n = static_cast<std::size_t>(r.attr_double("/meta", "grains"));
  GrainState& g = cp.grains;
  g.resize(n);
  g.position_m = unflat3(r.read("/state/position_m").data);
  g.velocity_m_s = unflat3(r.read("/state/velocity_m_s").data);
  g.angular_velocity_rad_s = unflat3(r.read("/state/angular_velocity_rad_s").data);
  g.force_N = unflat3(r.read("/state/force_N").data);
  g.torque_Nm = unflat3(r.read("/state/torque_Nm").data);
  const auto q = r.read("/state/orientation").data;
  const auto ch = r.read("/state/charges_C").data;
  if (g.position_m.size() != n || q.size() != 4 * n || ch.size() != 6 * n)
    throw InputError(path.string() + ": state arrays have the wrong size");
  for (std::size_t i = 0; i < n; ++i) {
    g.orientation[i] = {q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]};
    for (int k = 0; k < 6; ++k) g.charges_C[i][k] = ch[6 * i + k];
  }
  const auto ci = r.read("/contacts/i").data, cj = r.read("/contacts/j").data,
             fl = r.read("/contacts/flags").data, dm = r.read("/contacts/delta_max_m").data,
             xi = r.read("/contacts/xi_m").data;
  cp.contacts.resize(ci.size());
  for (std::size_t k = 0; k < ci.size(); ++k) {
    PairContact& c = cp.contacts[k];
    c.i = static_cast<std::uint32_t>(ci[k]);
    c.j = cj[k] < 0 ? kWall : static_cast<std::uint32_t>(cj[k]);
    const auto f = static_cast<std::int64_t>(fl[k]);
    c.history.touching = static_cast<std::uint8_t>(f & 1);
    c.history.loaded = static_cast<std::uint8_t>((f >> 1) & 1);
    c.history.kicked = static_cast<std::uint8_t>((f >> 2) & 1);
    c.history.age_steps = static_cast<std::uint32_t>(f >> 3);
    c.history.delta_max_m = dm[k];
    c.history.xi_m = {xi[3 * k], xi[3 * k + 1], xi[3 * k + 2]};
  }
  cp.step = static_cast<std::uint64_t>(r.attr_double("/meta", "step"));
  cp.time_s = r.attr_double("/meta", "time_s");
  cp.phase = static_cast<dem::Phase>(static_cast<std::int64_t>(r.attr_double("/meta", "phase")));
  cp.kicks_enabled = r.attr_double("/meta", "kicks_enabled") != 0.0;
  cp.total_contacts = static_cast<std::int64_t>(r.attr_double("/meta", "total_contacts"));
  cp.total_wall_contacts = static_cast<std::int64_t>(r.attr_double("/meta", "total_wall_contacts"));
  cp.settle.end_s = r.attr_double("/meta", "settle_end_s");
  cp.settle.end_step = static_cast<std::uint64_t>(r.attr_double("/meta", "settle_end_step"));
  cp.settle.reason = r.attr_string("/meta", "settle_reason");
  if (cp.settle.reason == "-") cp.settle.reason.clear();
  cp.settle.max_speed_m_s = r.attr_double("/meta", "settle_max_speed_m_s");
  cp.settle.packing_fraction = r.attr_double("/meta", "packing_fraction_settled");
  cp.wall_s = r.attr_double("/meta", "wall_s");
  read_charge_state(r, cp);
  if (counts) {
    counts->samples = static_cast<std::size_t>(r.attr_double("/meta", "stream_samples"));
    counts->frames = static_cast<std::size_t>(r.attr_double("/meta", "stream_frames"));
  }
  return cp;
}
}  // namespace

bool dem_resumable(const std::filesystem::path& dir) {
  std::error_code ec;
  return std::filesystem::exists(dir / "checkpoint.h5", ec) &&
         (std::filesystem::exists(dir / kStreamAtCheckpointName, ec) || std::filesystem::exists(dir / kStreamName, ec));
}

void remove_dem_continuation(const std::filesystem::path& dir) {
  std::error_code ec;
  for (const char* name : {"checkpoint.h5", kStreamName, kStreamAtCheckpointName}) std::filesystem::remove(dir / name, ec);
}

}  // namespace selfcharge::pipeline
