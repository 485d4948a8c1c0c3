// Phases, sampling, checkpoints and resume of a DEM run (run.hpp).
#include "selfcharge/dem/run.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "selfcharge/core/error.hpp"
#include "selfcharge/core/progress.hpp"
#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/io/h5.hpp"
#include "selfcharge/io/json.hpp"
#include "selfcharge/io/plot.hpp"

namespace selfcharge::dem {

namespace {
std::uint64_t every(double interval_s, double dt) {
  return std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(interval_s / dt)));
}
}  // namespace

DemRun::DemRun(const DemConfig& cfg) : sim_(std::make_unique<Simulation>(cfg)) {
  const double dt = sim_->dt_s();
  sample_every_ = every(cfg.output.sample_interval_s, dt);
  snapshot_every_ = every(cfg.output.snapshot_interval_s, dt);
  checkpoint_every_ = every(cfg.output.checkpoint_interval_s, dt);
  settle_check_every_ = every(cfg.run.settle_check_interval_s, dt);
  if (cfg.run.settle) {
    phase_ = Phase::kSettling;
    sim_->set_kicks_enabled(false);
  } else {
    settle_reason_ = "skipped ([run] settle = false)";
    end_settling();
  }
  sample();
  snapshot();
}

std::uint64_t DemRun::total_steps() const {
  const DemConfig& c = sim_->config();
  const auto agitate = static_cast<std::uint64_t>(std::llround(c.run.t_end_s / sim_->dt_s()));
  if (phase_ == Phase::kSettling)
    return static_cast<std::uint64_t>(std::llround(c.run.settle_max_s / sim_->dt_s())) + agitate;
  return settle_end_step_ + agitate;
}

void DemRun::end_settling() {
  const DemConfig& c = sim_->config();
  phase_ = Phase::kAgitation;
  settle_end_s_ = sim_->time_s();
  settle_end_step_ = sim_->step();
  settle_max_speed_ = max_speed(sim_->state());
  // Bulk solid fraction: the slab from 2 R̄ above the floor to 2 R̄ below the
  // bed top (wall layering and the rough surface excluded).
  const double rbar = sim_->radius_mean_m();
  const double top = bed_height(sim_->state());
  packing_settled_ = !c.run.settle ? 0.0  // nothing settled: the initial state is not a packing
                     : top > 6 * rbar ? packing_fraction(sim_->state(), c.box.lx_m, c.box.ly_m,
                                                      2 * rbar, top - 2 * rbar)
                                    : packing_fraction(sim_->state(), c.box.lx_m, c.box.ly_m, 0.0, top);
  sim_->set_kicks_enabled(c.run.kick);
  if (total_steps() <= sim_->step()) phase_ = Phase::kDone;
}

void DemRun::sample() {
  const Simulation& s = *sim_;
  const GrainState& g = s.state();
  series_.t_s.push_back(s.time_s());
  series_.step.push_back(static_cast<std::int64_t>(s.step()));
  series_.phase.push_back(static_cast<std::int64_t>(phase_ == Phase::kSettling ? 0 : 1));
  series_.kinetic_J.push_back(s.kinetic_energy());
  series_.rotational_J.push_back(s.rotational_energy());
  series_.com_height_m.push_back(centre_of_mass_height(g));
  series_.bed_height_m.push_back(bed_height(g));
  series_.delta_z_m.push_back(mean_abs_height_spread(g));
  series_.max_overlap_rel.push_back(s.stats().max_overlap_rel);
  series_.max_speed_m_s.push_back(max_speed(g));
  series_.contacts.push_back(s.stats().contacts);
  series_.wall_contacts.push_back(s.stats().wall_contacts);
  series_.collisions.push_back(s.total_contacts());
  series_.wall_collisions.push_back(s.total_wall_contacts());
}

void DemRun::snapshot() {
  const Simulation& s = *sim_;
  const GrainState& g = s.state();
  frames_.t_s.push_back(s.time_s());
  frames_.step.push_back(static_cast<std::int64_t>(s.step()));
  frames_.phase.push_back(static_cast<std::int64_t>(phase_ == Phase::kSettling ? 0 : 1));
  auto push3 = [](std::vector<double>& d, const Vec3& v) { d.insert(d.end(), {v.x, v.y, v.z}); };
  for (std::size_t i = 0; i < g.size(); ++i) {
    push3(frames_.position_m, g.position_m[i]);
    push3(frames_.velocity_m_s, g.velocity_m_s[i]);
    push3(frames_.angular_velocity_rad_s, g.angular_velocity_rad_s[i]);
    const Quat& q = g.orientation[i];
    frames_.orientation.insert(frames_.orientation.end(), {q.w, q.x, q.y, q.z});
  }
}

bool DemRun::advance(std::uint64_t max_steps, const std::filesystem::path& checkpoint,
                     Progress* progress) {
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
      if (st >= settle_max_steps) {
        settle_reason_ = "settle_max_s reached";
        end_settling();
      } else if (st % settle_check_every_ == 0 &&
                 max_speed(sim_->state()) < c.run.settle_speed_ratio * V) {
        settle_reason_ = "max speed below settle_speed_ratio * V";
        end_settling();
      }
    } else if (phase_ == Phase::kAgitation && st >= total_steps()) {
      phase_ = Phase::kDone;
    }
    const bool done = phase_ == Phase::kDone;
    if (st % sample_every_ == 0 || done) sample();
    if (st % snapshot_every_ == 0 || done) snapshot();
    if (!checkpoint.empty() && st % checkpoint_every_ == 0) {
      wall_s_ = wall_base + elapsed();
      write_checkpoint(checkpoint);
    }
    if (progress && (st & 63u) == 0) progress->update(st);
  }
  wall_s_ = wall_base + elapsed();
  if (!checkpoint.empty() && phase_ != Phase::kDone) write_checkpoint(checkpoint);
  return phase_ == Phase::kDone;
}

// ---------------------------------------------------------------- checkpoint
namespace {
constexpr const char* kFormat = "selfcharge-dem-checkpoint-1";

// FNV-1a of the config text: resume refuses a different config. (A hash, not
// the text, because HDF5 attributes are limited to 64 KiB and scenes can be long.)
std::string config_hash(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : text) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::vector<double> flat3(const std::vector<Vec3>& v) {
  std::vector<double> o;
  o.reserve(3 * v.size());
  for (const auto& a : v) o.insert(o.end(), {a.x, a.y, a.z});
  return o;
}
std::vector<Vec3> unflat3(const std::vector<double>& d) {
  std::vector<Vec3> o(d.size() / 3);
  for (std::size_t i = 0; i < o.size(); ++i) o[i] = {d[3 * i], d[3 * i + 1], d[3 * i + 2]};
  return o;
}
std::vector<std::int64_t> to_i64(const std::vector<double>& d) {
  std::vector<std::int64_t> o(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) o[i] = static_cast<std::int64_t>(d[i]);
  return o;
}

struct SeriesField {
  const char* name;
  std::vector<double> TimeSeries::* d = nullptr;
  std::vector<std::int64_t> TimeSeries::* i = nullptr;
  const char* units;
  const char* long_name;
};
const SeriesField kSeries[] = {
    {"time_s", &TimeSeries::t_s, nullptr, "s", "simulated time"},
    {"step", nullptr, &TimeSeries::step, "1", "step number"},
    {"phase", nullptr, &TimeSeries::phase, "1", "0 settling (no kicks), 1 agitation"},
    {"kinetic_energy_J", &TimeSeries::kinetic_J, nullptr, "J", "translational kinetic energy"},
    {"rotational_energy_J", &TimeSeries::rotational_J, nullptr, "J", "rotational kinetic energy"},
    {"com_height_m", &TimeSeries::com_height_m, nullptr, "m", "centre-of-mass height z_c"},
    {"bed_height_m", &TimeSeries::bed_height_m, nullptr, "m",
     "bed height: 95% quantile of grain tops z_i + R_i"},
    {"delta_z_m", &TimeSeries::delta_z_m, nullptr, "m", "mean |z_c - z_i|"},
    {"max_overlap_rel", &TimeSeries::max_overlap_rel, nullptr, "1",
     "largest overlap / smaller radius"},
    {"max_speed_m_s", &TimeSeries::max_speed_m_s, nullptr, "m/s", "largest grain speed"},
    {"contacts", nullptr, &TimeSeries::contacts, "1", "grain-grain contacts now"},
    {"wall_contacts", nullptr, &TimeSeries::wall_contacts, "1", "grains touching the wall now"},
    {"collisions", nullptr, &TimeSeries::collisions, "1",
     "cumulative grain-grain collisions (first touches)"},
    {"wall_collisions", nullptr, &TimeSeries::wall_collisions, "1",
     "cumulative grain-wall collisions (first touches)"},
};

void write_series(io::H5Writer& w, const std::string& group, const TimeSeries& s) {
  for (const auto& f : kSeries) {
    const std::string path = group + "/" + f.name;
    if (f.d) {
      const auto& v = s.*(f.d);
      w.write(path, std::span<const double>(v), {v.size()}, {f.units, f.long_name});
    } else {
      const auto& v = s.*(f.i);
      w.write(path, std::span<const std::int64_t>(v), {v.size()}, {f.units, f.long_name});
    }
  }
}
void read_series(const io::H5Reader& r, const std::string& group, TimeSeries& s) {
  for (const auto& f : kSeries) {
    const auto d = r.read(group + "/" + f.name).data;
    if (f.d) s.*(f.d) = d;
    else s.*(f.i) = to_i64(d);
  }
}
}  // namespace

void DemRun::write_checkpoint(const std::filesystem::path& path) const {
  const Simulation& s = *sim_;
  const GrainState& g = s.state();
  const std::size_t n = g.size();
  io::H5Writer w(path);
  w.create_group("/meta");
  w.set_attr("/meta", "format", std::string(kFormat));
  w.set_attr("/meta", "config_fnv1a", config_hash(s.config().source_text));
  w.set_attr("/meta", "step", static_cast<std::int64_t>(s.step()));
  w.set_attr("/meta", "time_s", s.time_s());
  w.set_attr("/meta", "dt_s", s.dt_s());
  w.set_attr("/meta", "box_lx_m", s.config().box.lx_m);
  w.set_attr("/meta", "box_ly_m", s.config().box.ly_m);
  w.set_attr("/meta", "kick_speed_m_s", s.kick_speed_m_s());
  w.set_attr("/meta", "skin_m", s.config().neighbour.skin_rel * s.radius_mean_m());
  w.set_attr("/meta", "phase", static_cast<std::int64_t>(phase_));
  w.set_attr("/meta", "settle_end_s", settle_end_s_);
  w.set_attr("/meta", "settle_end_step", static_cast<std::int64_t>(settle_end_step_));
  w.set_attr("/meta", "packing_fraction_settled", packing_settled_);
  w.set_attr("/meta", "settle_max_speed_m_s", settle_max_speed_);
  w.set_attr("/meta", "settle_reason", settle_reason_.empty() ? std::string("-") : settle_reason_);
  w.set_attr("/meta", "wall_s", wall_s_);
  w.set_attr("/meta", "kicks_enabled", static_cast<std::int64_t>(s.kicks_enabled()));
  w.set_attr("/meta", "total_contacts", s.total_contacts());
  w.set_attr("/meta", "total_wall_contacts", s.total_wall_contacts());
  w.set_attr("/meta", "grains", static_cast<std::int64_t>(n));

  auto put3 = [&](const char* name, const std::vector<Vec3>& v, const char* units) {
    const auto f = flat3(v);
    w.write(std::string("/state/") + name, std::span<const double>(f), {n, 3}, {units, name});
  };
  put3("position_m", g.position_m, "m");
  put3("velocity_m_s", g.velocity_m_s, "m/s");
  put3("angular_velocity_rad_s", g.angular_velocity_rad_s, "rad/s");
  put3("force_N", g.force_N, "N");
  put3("torque_Nm", g.torque_Nm, "N m");
  std::vector<double> q, ch;
  for (std::size_t i = 0; i < n; ++i) {
    q.insert(q.end(), {g.orientation[i].w, g.orientation[i].x, g.orientation[i].y, g.orientation[i].z});
    ch.insert(ch.end(), g.charges_C[i].begin(), g.charges_C[i].end());
  }
  w.write("/state/orientation", std::span<const double>(q), {n, 4}, {"1", "quaternion w x y z"});
  w.write("/state/charges_C", std::span<const double>(ch), {n, 6}, {"C", "domain charges"});
  w.write("/state/radius_m", std::span<const double>(g.radius_m), {n}, {"m", "radius"});

  // Contact history (LAMMPS' lesson: a restart without it is a different run).
  const auto contacts = s.contacts();
  std::vector<std::int64_t> ci, cj, flags;
  std::vector<double> dmax, xi;
  for (const auto& c : contacts) {
    ci.push_back(c.i);
    cj.push_back(c.j == kWall ? -1 : static_cast<std::int64_t>(c.j));
    flags.push_back(c.history.touching | (c.history.loaded << 1));
    dmax.push_back(c.history.delta_max_m);
    xi.insert(xi.end(), {c.history.xi_m.x, c.history.xi_m.y, c.history.xi_m.z});
  }
  const std::size_t m = contacts.size();
  w.write("/contacts/i", std::span<const std::int64_t>(ci), {m}, {"1", "grain i"});
  w.write("/contacts/j", std::span<const std::int64_t>(cj), {m}, {"1", "grain j (-1: bottom wall)"});
  w.write("/contacts/flags", std::span<const std::int64_t>(flags), {m}, {"1", "1 touching | 2 loaded"});
  w.write("/contacts/delta_max_m", std::span<const double>(dmax), {m}, {"m", "Walton-Braun max overlap"});
  w.write("/contacts/xi_m", std::span<const double>(xi), {m, 3}, {"m", "Cundall-Strack spring"});

  write_series(w, "/series", series_);
  const std::size_t nf = frames_.size();
  w.write("/frames/time_s", std::span<const double>(frames_.t_s), {nf}, {"s", "time"});
  w.write("/frames/step", std::span<const std::int64_t>(frames_.step), {nf}, {"1", "step"});
  w.write("/frames/phase", std::span<const std::int64_t>(frames_.phase), {nf}, {"1", "phase"});
  w.write("/frames/position_m", std::span<const double>(frames_.position_m), {nf, n, 3}, {"m", ""});
  w.write("/frames/velocity_m_s", std::span<const double>(frames_.velocity_m_s), {nf, n, 3}, {"m/s", ""});
  w.write("/frames/angular_velocity_rad_s", std::span<const double>(frames_.angular_velocity_rad_s),
          {nf, n, 3}, {"rad/s", ""});
  w.write("/frames/orientation", std::span<const double>(frames_.orientation), {nf, n, 4}, {"1", ""});
  w.close();
}

std::unique_ptr<DemRun> DemRun::from_checkpoint(const DemConfig& cfg,
                                               const std::filesystem::path& path) {
  if (!std::filesystem::exists(path))
    throw InputError("--resume: no checkpoint " + path.string() + " (start without --resume)");
  io::H5Reader r(path);
  if (r.attr_string("/meta", "format") != kFormat)
    throw InputError(path.string() + " is not a selfcharge DEM checkpoint");
  if (r.attr_string("/meta", "config_fnv1a") != config_hash(cfg.source_text))
    throw InputError("--resume: the config differs from the one " + path.string() +
                     " was written with; resume with the same config file");
  auto run = std::make_unique<DemRun>(cfg);
  Simulation& s = *run->sim_;
  GrainState& g = s.mutable_state();
  const std::size_t n = g.size();
  if (static_cast<std::size_t>(r.attr_double("/meta", "grains")) != n)
    throw InputError(path.string() + ": grain count differs from the config");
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
  std::vector<PairContact> contacts(ci.size());
  for (std::size_t k = 0; k < ci.size(); ++k) {
    PairContact& c = contacts[k];
    c.i = static_cast<std::uint32_t>(ci[k]);
    c.j = cj[k] < 0 ? kWall : static_cast<std::uint32_t>(cj[k]);
    const auto f = static_cast<int>(fl[k]);
    c.history.touching = static_cast<std::uint8_t>(f & 1);
    c.history.loaded = static_cast<std::uint8_t>((f >> 1) & 1);
    c.history.delta_max_m = dm[k];
    c.history.xi_m = {xi[3 * k], xi[3 * k + 1], xi[3 * k + 2]};
  }
  s.restore(r.attr_double("/meta", "time_s"),
            static_cast<std::uint64_t>(r.attr_double("/meta", "step")),
            static_cast<std::int64_t>(r.attr_double("/meta", "total_contacts")),
            static_cast<std::int64_t>(r.attr_double("/meta", "total_wall_contacts")), contacts);
  s.set_kicks_enabled(r.attr_double("/meta", "kicks_enabled") != 0.0);
  run->phase_ = static_cast<Phase>(static_cast<std::int64_t>(r.attr_double("/meta", "phase")));
  run->settle_end_s_ = r.attr_double("/meta", "settle_end_s");
  run->settle_end_step_ = static_cast<std::uint64_t>(r.attr_double("/meta", "settle_end_step"));
  run->packing_settled_ = r.attr_double("/meta", "packing_fraction_settled");
  run->settle_max_speed_ = r.attr_double("/meta", "settle_max_speed_m_s");
  run->settle_reason_ = r.attr_string("/meta", "settle_reason");
  if (run->settle_reason_ == "-") run->settle_reason_.clear();
  run->wall_s_ = r.attr_double("/meta", "wall_s");
  run->series_ = TimeSeries{};
  read_series(r, "/series", run->series_);
  Frames& f = run->frames_;
  f.t_s = r.read("/frames/time_s").data;
  f.step = to_i64(r.read("/frames/step").data);
  f.phase = to_i64(r.read("/frames/phase").data);
  f.position_m = r.read("/frames/position_m").data;
  f.velocity_m_s = r.read("/frames/velocity_m_s").data;
  f.angular_velocity_rad_s = r.read("/frames/angular_velocity_rad_s").data;
  f.orientation = r.read("/frames/orientation").data;
  return run;
}


// ---------------------------------------------------------------- outputs
namespace {

// XDMF 3 (plain XML) for ParaView: one temporal collection of Polyvertex
// grids, one per H5MD frame, with hyperslabs into dem.h5. Open dem.xdmf with
// the "Xdmf3 Reader", then a Glyph filter: Sphere, Scale Array = radius_m,
// Scale Factor 2 (ParaView's sphere glyph has radius 0.5). See docs/dem.md.
std::string xdmf_text(const std::string& h5name, const Frames& f, std::size_t n) {
  const std::size_t nf = f.size();
  std::string x =
      "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
      "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n <Domain>\n"
      "  <Grid Name=\"grains\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  auto slab = [&](std::size_t k, std::size_t comps, const std::string& ds) {
    const std::string nn = std::to_string(n), cc = std::to_string(comps);
    return "      <DataItem ItemType=\"HyperSlab\" Dimensions=\"" + nn + " " + cc + "\">\n" +
           "       <DataItem Dimensions=\"3 3\" Format=\"XML\">" + std::to_string(k) +
           " 0 0 1 1 1 1 " + nn + " " + cc + "</DataItem>\n" +
           "       <DataItem Dimensions=\"" + std::to_string(nf) + " " + nn + " " + cc +
           "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + h5name + ":" + ds +
           "</DataItem>\n      </DataItem>\n";
  };
  char tbuf[64];
  for (std::size_t k = 0; k < nf; ++k) {
    std::snprintf(tbuf, sizeof tbuf, "%.9g", f.t_s[k]);
    x += "   <Grid Name=\"frame" + std::to_string(k) + "\" GridType=\"Uniform\">\n";
    x += "    <Time Value=\"" + std::string(tbuf) + "\"/>\n";
    x += "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" + std::to_string(n) +
         "\" NodesPerElement=\"1\"/>\n";
    x += "    <Geometry GeometryType=\"XYZ\">\n" + slab(k, 3, "/particles/all/position/value") +
         "    </Geometry>\n";
    x += "    <Attribute Name=\"radius_m\" AttributeType=\"Scalar\" Center=\"Node\">\n"
         "      <DataItem Dimensions=\"" + std::to_string(n) +
         "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + h5name +
         ":/particles/all/radius</DataItem>\n    </Attribute>\n";
    x += "    <Attribute Name=\"velocity_m_s\" AttributeType=\"Vector\" Center=\"Node\">\n" +
         slab(k, 3, "/particles/all/velocity/value") + "    </Attribute>\n";
    x += "    <Attribute Name=\"angular_velocity_rad_s\" AttributeType=\"Vector\" Center=\"Node\">\n" +
         slab(k, 3, "/particles/all/angular_velocity/value") + "    </Attribute>\n";
    x += "   </Grid>\n";
  }
  x += "  </Grid>\n </Domain>\n</Xdmf>\n";
  return x;
}

}  // namespace

void DemRun::write_outputs(const std::filesystem::path& dir) const {
  const Simulation& s = *sim_;
  const GrainState& g = s.state();
  const std::size_t n = g.size(), nf = frames_.size();
  const DemConfig& c = s.config();
  {
    io::H5Writer w(dir / "dem.h5");
    w.set_attr("/", "creator", std::string("selfcharge dem"));
    w.set_attr("/", "dt_s", s.dt_s());
    w.set_attr("/", "settle_end_s", settle_end_s_);
    w.set_attr("/", "kick_speed_m_s", s.kick_speed_m_s());
    w.set_attr("/", "box_reading", std::string(to_string(c.box.reading)));
    write_series(w, "/timeseries", series_);
    // H5MD 1.1 particle group (https://www.nongnu.org/h5md/h5md.html).
    w.create_group("/h5md");
    w.set_attr("/h5md", "version", std::vector<std::int64_t>{1, 1});
    w.create_group("/h5md/author");
    w.set_attr("/h5md/author", "name", std::string("selfcharge"));
    w.create_group("/h5md/creator");
    w.set_attr("/h5md/creator", "name", std::string("selfcharge dem"));
    w.set_attr("/h5md/creator", "version", std::string(project_version()));
    w.create_group("/particles/all/box");
    w.set_attr("/particles/all/box", "dimension", std::int64_t{3});
    // H5MD wants a string *array* here; io::H5Writer has scalar strings only.
    w.set_attr("/particles/all/box", "boundary",
               std::vector<std::string>{"periodic", "periodic", "none"});
    const std::vector<double> edges{c.box.lx_m, c.box.ly_m, std::max(bed_height(g), 0.0)};
    w.write("/particles/all/box/edges", std::span<const double>(edges), {3},
            {"m", "box lengths (z: bed height, not periodic)"});
    w.write("/particles/all/position/step", std::span<const std::int64_t>(frames_.step), {nf},
            {"1", "step"});
    w.write("/particles/all/position/time", std::span<const double>(frames_.t_s), {nf}, {"s", "time"});
    w.write("/particles/all/position/value", std::span<const double>(frames_.position_m), {nf, n, 3},
            {"m", "grain centre (x, y wrapped into the periodic box)"});
    auto element = [&](const std::string& name, const std::vector<double>& v, std::size_t comps,
                       const char* units, const char* long_name) {
      const std::string base = "/particles/all/" + name;
      w.create_group(base);
      w.hard_link("/particles/all/position/step", base + "/step");
      w.hard_link("/particles/all/position/time", base + "/time");
      w.write(base + "/value", std::span<const double>(v), {nf, n, comps}, {units, long_name});
    };
    element("velocity", frames_.velocity_m_s, 3, "m/s", "grain velocity");
    element("angular_velocity", frames_.angular_velocity_rad_s, 3, "rad/s", "grain angular velocity");
    element("orientation", frames_.orientation, 4, "1", "unit quaternion w x y z, body to space");
    w.write("/particles/all/radius", std::span<const double>(g.radius_m), {n}, {"m", "grain radius"});
    w.write("/particles/all/mass", std::span<const double>(g.mass_kg), {n}, {"kg", "grain mass"});
    std::vector<double> ch;
    for (const auto& q : g.charges_C) ch.insert(ch.end(), q.begin(), q.end());
    w.write("/particles/all/domain_charges", std::span<const double>(ch), {n, 6},
            {"C", "charge domains +x -x +y -y +z -z (body frame), final state"});
    w.close();
  }
  write_text_atomic(dir / "dem.xdmf", xdmf_text("dem.h5", frames_, n));

  // Plots (a missing gnuplot only warns).
  std::vector<double> ke_t, ke, bed, com, dz;
  for (std::size_t k = 0; k < series_.size(); ++k) {
    const double e = series_.kinetic_J[k] + series_.rotational_J[k];
    if (e > 0) {  // log axis: leave out the exact zero of a bed dropped from rest
      ke_t.push_back(series_.t_s[k]);
      ke.push_back(e);
    }
    bed.push_back(series_.bed_height_m[k] * 1e3);
    com.push_back(series_.com_height_m[k] * 1e3);
    dz.push_back(series_.delta_z_m[k] * 1e3);
  }
  char settle_line[160];
  std::snprintf(settle_line, sizeof settle_line,
                "set arrow from %.9g, graph 0 to %.9g, graph 1 nohead dt 2 lc rgb 'gray'\n",
                settle_end_s_, settle_end_s_);
  io::render_png(io::datablock("ke", {ke_t, ke}) + settle_line +
                     "set logscale y\nset xlabel 't (s)'\nset ylabel 'kinetic energy (J)'\n"
                     "set title 'DEM: kinetic energy (dashed: end of settling)'\n"
                     "plot $ke using 1:2 with lines title 'translational + rotational'\n",
                 dir / "kinetic_energy.png");
  io::render_png(io::datablock("h", {series_.t_s, bed, com, dz}) + settle_line +
                     "set xlabel 't (s)'\nset ylabel 'height (mm)'\n"
                     "set title 'DEM: bed height (dashed: end of settling)'\n"
                     "plot $h using 1:2 with lines title 'bed height (95% of tops)', "
                     "$h using 1:3 with lines title 'centre of mass z_c', "
                     "$h using 1:4 with lines title 'Δz = <|z_c - z_i|>'\n",
                 dir / "bed_height.png");
  io::write_json(dir / "summary.json", summary());
}

nlohmann::ordered_json DemRun::summary() const {
  using J = nlohmann::ordered_json;
  const Simulation& s = *sim_;
  const GrainState& g = s.state();
  const DemConfig& c = s.config();
  const std::size_t n = g.size();
  double qbar = 0;
  for (const auto& q : g.charges_C) {
    double net = 0;
    for (double v : q) net += v;
    qbar += std::abs(net);
  }
  qbar = n ? qbar / static_cast<double>(n) : 0.0;
  J j;
  j["rate_log10_per_s"] = nullptr;
  j["rate_ln_per_s"] = nullptr;
  j["fit_window_s"] = nullptr;
  j["q_bar_final_C"] = qbar;
  j["steps"] = s.step();
  j["wall_s"] = wall_s_;
  j["particle_steps_per_s"] =
      wall_s_ > 0 ? static_cast<double>(n) * static_cast<double>(s.step()) / wall_s_ : 0.0;
  j["notes"] =
      "mechanics only: the charge model (induction, neutralisation) comes with the charging issue (this is the mechanics issue), so "
      "charges stay as given and there is no charging rate to fit; rate_log10_per_s, "
      "rate_ln_per_s and fit_window_s are null rather than a number that would mean nothing. "
      "q_bar_final_C is (1/N) sum_i |sum_k q_ik| of the carried charges. particle_steps_per_s "
      "counts steps over all wall time of this run, including resumed segments.";
  j["grains"] = n;
  j["threads"] = omp_get_max_threads();
  j["dt_s"] = s.dt_s();
  j["shortest_collision_s"] = s.min_contact_duration_s();
  j["steps_per_shortest_collision"] = s.min_contact_duration_s() / s.dt_s();
  j["restitution"] = c.contact.restitution();
  j["kick_speed_m_s"] = s.kick_speed_m_s();
  j["kick_mode"] = c.run.kick ? to_string(c.run.kick_mode) : "off";
  j["box"] = {{"reading", to_string(c.box.reading)}, {"lx_m", c.box.lx_m}, {"ly_m", c.box.ly_m},
              {"bottom_wall", c.box.bottom_wall}};
  j["settle"] = {{"enabled", c.run.settle},
                 {"end_s", settle_end_s_},
                 {"end_step", settle_end_step_},
                 {"reason", settle_reason_},
                 {"max_speed_m_s", settle_max_speed_},
                 {"packing_fraction", packing_settled_}};
  j["agitation_s"] = s.time_s() - settle_end_s_;
  j["collisions"] = s.total_contacts();
  j["wall_collisions"] = s.total_wall_contacts();
  j["final"] = {{"kinetic_energy_J", s.kinetic_energy()},
                {"rotational_energy_J", s.rotational_energy()},
                {"bed_height_m", bed_height(g)},
                {"com_height_m", centre_of_mass_height(g)},
                {"delta_z_m", mean_abs_height_spread(g)}};
  j["charging"] = {{"chi_e", c.charging.chi_e}, {"eta", c.charging.eta}, {"implemented", false}};
  if (n <= 10) {
    J grains = J::array();
    for (std::size_t i = 0; i < n; ++i) {
      auto v3 = [](const Vec3& v) { return J::array({v.x, v.y, v.z}); };
      J q = J::array();
      for (double v : g.charges_C[i]) q.push_back(v);
      grains.push_back({{"position_m", v3(g.position_m[i])},
                        {"velocity_m_s", v3(g.velocity_m_s[i])},
                        {"angular_velocity_rad_s", v3(g.angular_velocity_rad_s[i])},
                        {"charges_C", q}});
    }
    j["final_grains"] = grains;
  }
  return j;
}

}  // namespace selfcharge::dem
