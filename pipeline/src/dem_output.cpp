// Writers of the dem job (dem_output.hpp).
#include "dem_output.hpp"

#include <cmath>
#include <cstdio>

#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/io/h5.hpp"
#include "selfcharge/io/plot.hpp"
#include "dem_charging.hpp"

namespace selfcharge::pipeline {

using dem::GrainState;
using dem::PairContact;
using dem::Sample;
using dem::Simulation;
using dem::Vec3;
using dem::kWall;

namespace {

constexpr const char* kCheckpointFormat = "selfcharge-dem-checkpoint-2";
constexpr const char* kStreamName = ".dem.h5.partial";

// The time series: one appendable dataset per Sample field.
struct SeriesField {
  const char* name;
  double Sample::*d = nullptr;
  std::int64_t Sample::*i = nullptr;
  const char* units;
  const char* long_name;
};
const SeriesField kSeries[] = {
    {"time_s", &Sample::t_s, nullptr, "s", "simulated time"},
    {"step", nullptr, &Sample::step, "1", "step number"},
    {"phase", nullptr, &Sample::phase, "1", "0 settling (no kicks), 1 agitation"},
    {"kinetic_energy_J", &Sample::kinetic_J, nullptr, "J", "translational kinetic energy"},
    {"rotational_energy_J", &Sample::rotational_J, nullptr, "J", "rotational kinetic energy"},
    {"com_height_m", &Sample::com_height_m, nullptr, "m", "centre-of-mass height z_c"},
    {"bed_height_m", &Sample::bed_height_m, nullptr, "m",
     "bed height: 95% quantile of grain tops z_i + R_i"},
    {"delta_z_m", &Sample::delta_z_m, nullptr, "m", "mean |z_c - z_i|"},
    {"max_overlap_rel", &Sample::max_overlap_rel, nullptr, "1", "largest overlap / smaller radius"},
    {"overlap_p999_rel", &Sample::overlap_p999_rel, nullptr, "1",
     "99.9th percentile of overlap / smaller radius over the contacts now"},
    {"max_speed_m_s", &Sample::max_speed_m_s, nullptr, "m/s", "largest grain speed"},
    {"contacts", nullptr, &Sample::contacts, "1", "grain-grain contacts now"},
    {"wall_contacts", nullptr, &Sample::wall_contacts, "1", "grains touching the wall now"},
    {"collisions", nullptr, &Sample::collisions, "1",
     "cumulative grain-grain collisions (first touches)"},
    {"wall_collisions", nullptr, &Sample::wall_collisions, "1",
     "cumulative grain-wall collisions (first touches)"},
    {"q_bar_C", &Sample::q_bar_C, nullptr, "C", "mean grain charge (1/N) sum_i |sum_k q_ik| (paper Eq. 3)"},
    {"total_charge_C", &Sample::total_charge_C, nullptr, "C", "total charge sum_ik q_ik (conserved)"},
    {"first_touches", nullptr, &Sample::first_touches, "1", "cumulative neutralisation events"},
};

// The H5MD time-dependent elements (/particles/all/<name>/{step,time,value}).
struct FrameField {
  const char* name;
  std::size_t comps;
  const char* units;
  const char* long_name;
};
const FrameField kFrames[] = {
    {"position", 3, "m", "grain centre (x, y wrapped into the periodic box)"},
    {"velocity", 3, "m/s", "grain velocity"},
    {"angular_velocity", 3, "rad/s", "grain angular velocity"},
    {"orientation", 4, "1", "unit quaternion w x y z, body to space"},
    {"charge", 0, "C", "net charge of each grain (sum of its six domains)"},  // H5MD's 'charge'
    {"polarisation", 3, "C m", "grain dipole: permanent domain charges sum_k q_k R_d a_k plus the induced dipole"},
};

// Per-frame observables (dem_charging.hpp): scalars over frames, per-slice
// profiles over frames x slices, in /observables.
struct ObsScalar {
  const char* name;
  double FrameObservables::*d;
  const char* units;
  const char* long_name;
};
const ObsScalar kObsScalars[] = {
    {"q_bar_C", &FrameObservables::q_bar_C, "C", "mean grain charge at the frame"},
    {"polarisation_Cm", &FrameObservables::polarisation_Cm, "C m", "|sum_i p_i| (permanent + induced)"},
    {"p99_top_m", &FrameObservables::p99_top_m, "m", "99th percentile of grain tops z_i + R_i"},
    {"dense_top_m", &FrameObservables::dense_top_m, "m",
     "top of the highest one-diameter slice, contiguous from the floor, with solid fraction >= 0.3"},
};
struct ObsProfile {
  const char* name;
  std::vector<double> FrameObservables::*v;
  const char* units;
  const char* long_name;
};
const ObsProfile kObsProfiles[] = {
    {"abs_charge_C", &FrameObservables::abs_q_C, "C", "sum of |net grain charge| per one-diameter slice (paper Fig. 3a, c)"},
    {"grains", &FrameObservables::grains, "1", "grains per slice"},
    {"mass_kg", &FrameObservables::mass_kg, "kg", "grain mass per slice"},
    {"nearest_sum_m", &FrameObservables::nearest_m, "m", "sum of nearest-neighbour distances per slice"},
    {"solid_fraction", &FrameObservables::solid_fraction, "1", "solid fraction per slice"},
    {"granular_temperature_m2_s2", &FrameObservables::temperature_m2_s2, "m^2/s^2",
     "granular temperature <|v - <v>|^2>/3 per slice"},
    {"contacts", &FrameObservables::contacts, "1", "touching grain pairs per slice (by midpoint)"},
};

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
std::vector<double> frame_values(const dem::DemRun& run, std::size_t field) {
  const GrainState& g = run.sim().state();
  if (field == 5) return grain_polarisation_Cm(run);
  switch (field) {
    case 0: return flat3(g.position_m);
    case 1: return flat3(g.velocity_m_s);
    case 2: return flat3(g.angular_velocity_rad_s);
    case 3: {
      std::vector<double> q;
      q.reserve(4 * g.size());
      for (const auto& o : g.orientation) q.insert(q.end(), {o.w, o.x, o.y, o.z});
      return q;
    }
    default: {
      std::vector<double> q;
      q.reserve(g.size());
      for (const auto& c : g.charges_C) q.push_back(c[0] + c[1] + c[2] + c[3] + c[4] + c[5]);
      return q;
    }
  }
}

// XDMF (plain XML) for ParaView: one temporal collection of Polyvertex
// grids, one per H5MD frame. Each frame selects its slice of the 3-D H5MD
// datasets. ParaView 5.11's two reader families each read only one way of
// saying so (checked with pvbatch on the same data; the other shows no
// points):
// - `Xdmf3Syntax`: the HDF path subset syntax of the Xdmf3 readers,
//   "file.h5:/path|start:stride:count:dims" (each a list over the
//   dimensions) -> dem.xdmf, for "Xdmf3 Reader S/T";
// - `HyperSlab`: a HyperSlab DataItem (XDMF 2: a 3 × rank XML item of
//   start, stride, count, then the whole HDF dataset) -> dem_xdmf2.xmf, for
//   the legacy "XDMF Reader" (and VisIt's).
// Then a Glyph filter: Sphere, Scale Array = radius_m, Scale Factor 2
// (ParaView's sphere glyph has radius 0.5). See docs/dem.md.
enum class XdmfSlices { Xdmf3Syntax, HyperSlab };
std::string xdmf_text(const std::string& h5name, const std::vector<double>& frame_t_s, std::size_t n,
                      XdmfSlices form) {
  const std::size_t nf = frame_t_s.size();
  const std::string nn = std::to_string(n), nfs = std::to_string(nf);
  std::string x =
      "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
      "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n <Domain>\n"
      "  <Grid Name=\"grains\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  // Frame k of a [frames][n][comps] dataset (comps = 0: [frames][n]).
  auto slice = [&](std::size_t k, std::size_t comps, const std::string& ds) {
    const std::string ks = std::to_string(k);
    if (form == XdmfSlices::HyperSlab) {
      const std::string cc = std::to_string(comps);
      const std::string one = comps == 0 ? nn : nn + " " + cc;  // the slice's dimensions
      const std::string rank = comps == 0 ? "2" : "3";
      const std::string sel = comps == 0 ? ks + " 0 1 1 1 " + nn : ks + " 0 0 1 1 1 1 " + nn + " " + cc;
      return "      <DataItem ItemType=\"HyperSlab\" Dimensions=\"" + one + "\" Type=\"HyperSlab\">\n" +
             "        <DataItem Dimensions=\"3 " + rank + "\" Format=\"XML\">" + sel + "</DataItem>\n" +
             "        <DataItem Dimensions=\"" + nfs + " " + one +
             "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + h5name + ":" + ds + "</DataItem>\n" +
             "      </DataItem>\n";
    }
    if (comps == 0)
      return "      <DataItem Dimensions=\"" + nn + "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" +
             h5name + ":" + ds + "|" + ks + " 0:1 1:1 " + nn + ":" + nfs + " " + nn + "</DataItem>\n";
    const std::string cc = std::to_string(comps);
    return "      <DataItem Dimensions=\"" + nn + " " + cc +
           "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + h5name + ":" + ds + "|" + ks +
           " 0 0:1 1 1:1 " + nn + " " + cc + ":" + nfs + " " + nn + " " + cc + "</DataItem>\n";
  };
  auto attribute = [&](const char* name, const char* type, const std::string& item) {
    return std::string("    <Attribute Name=\"") + name + "\" AttributeType=\"" + type +
           "\" Center=\"Node\">\n" + item + "    </Attribute>\n";
  };
  char tbuf[64];
  for (std::size_t k = 0; k < nf; ++k) {
    std::snprintf(tbuf, sizeof tbuf, "%.9g", frame_t_s[k]);
    x += "   <Grid Name=\"frame" + std::to_string(k) + "\" GridType=\"Uniform\">\n";
    x += "    <Time Value=\"" + std::string(tbuf) + "\"/>\n";
    x += "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" + nn +
         "\" NodesPerElement=\"1\"/>\n";
    x += "    <Geometry GeometryType=\"XYZ\">\n" + slice(k, 3, "/particles/all/position/value") +
         "    </Geometry>\n";
    x += attribute("radius_m", "Scalar",
                   "      <DataItem Dimensions=\"" + nn +
                       "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + h5name +
                       ":/particles/all/radius</DataItem>\n");
    x += attribute("velocity_m_s", "Vector", slice(k, 3, "/particles/all/velocity/value"));
    x += attribute("angular_velocity_rad_s", "Vector", slice(k, 3, "/particles/all/angular_velocity/value"));
    x += attribute("net_charge_C", "Scalar", slice(k, 0, "/particles/all/charge/value"));
    x += attribute("polarisation_Cm", "Vector", slice(k, 3, "/particles/all/polarisation/value"));
    x += "   </Grid>\n";
  }
  x += "  </Grid>\n </Domain>\n</Xdmf>\n";
  return x;
}

}  // namespace

// ---------------------------------------------------------------- checkpoint
namespace {
std::vector<double> to_double(const std::vector<std::uint64_t>& v) {
  return std::vector<double>(v.begin(), v.end());
}
std::vector<std::int64_t> to_i64(const std::vector<double>& v) {
  std::vector<std::int64_t> o(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) o[i] = static_cast<std::int64_t>(v[i]);
  return o;
}

// The charge model's continuation state (charge.hpp ChargingCheckpoint).
void write_charge_state(io::H5Writer& w, const dem::RunCheckpoint& cp) {
  w.create_group("/charging");
  w.set_attr("/charging", "enabled", static_cast<std::int64_t>(cp.charging));
  w.set_attr("/charging", "initial_total_charge_C", cp.initial_total_charge_C);
  if (!cp.charging) return;
  const dem::ElectrostaticsState& e = cp.charge_state.electrostatics;
  const std::string E = "/charging/electrostatics";
  w.create_group(E);
  w.set_attr(E, "method", e.method);
  w.set_attr(E, "cache_valid", e.cache_valid);
  w.set_attr(E, "last_refresh_step", static_cast<std::int64_t>(e.last_refresh_step));
  w.set_attr(E, "interval_steps", e.interval_steps);
  w.set_attr(E, "near_cutoff_m", e.near_cutoff_m);
  w.set_attr(E, "next_check_step", static_cast<std::int64_t>(e.next_check_step));
  w.set_attr(E, "error_after_refresh", e.error_after_refresh);
  w.set_attr(E, "error_before_refresh", e.error_before_refresh);
  w.set_attr(E, "error_max", e.error_max);
  w.set_attr(E, "error_checks", e.error_checks);
  w.set_attr(E, "refreshes", e.refreshes);
  w.write(E + "/dipole_Cm", std::span<const double>(e.dipole_Cm), {e.dipole_Cm.size()}, {"C m", "induced dipoles"});
  w.write(E + "/far", std::span<const double>(e.far), {e.far.size()}, {"1", "far-zone cache"});
  w.write(E + "/near_offset", std::span<const std::int64_t>(e.near_offset), {e.near_offset.size()}, {"1", "near-zone CSR offsets"});
  w.write(E + "/near_source", std::span<const std::int64_t>(e.near_source), {e.near_source.size()}, {"1", "near-zone sources"});
  w.set_attr(E, "near_interval_steps", e.near_interval_steps);
  w.set_attr(E, "near_valid", e.near_valid);
  w.set_attr(E, "last_near_step", static_cast<std::int64_t>(e.last_near_step));
  w.set_attr(E, "held_energy_J", e.held_energy_J);
  w.set_attr(E, "prev_valid", e.prev_valid);
  w.set_attr(E, "prev_near_step", static_cast<std::int64_t>(e.prev_near_step));
  w.set_attr(E, "held_prev_energy_J", e.held_prev_energy_J);
  w.set_attr(E, "energy_J", e.energy_J);
  w.write(E + "/held", std::span<const double>(e.held), {e.held.size()}, {"N, N m", "held near-zone forces and torques"});
  w.write(E + "/held_prev", std::span<const double>(e.held_prev), {e.held_prev.size()},
          {"N, N m", "the near evaluation before (extrapolation)"});
  w.write(E + "/held_charges_C", std::span<const double>(e.held_charges_C), {e.held_charges_C.size()},
          {"C", "domain charges of the held forces"});
  w.write(E + "/checks", std::span<const double>(e.checks), {e.checks.size() / dem::kCheckColumns, dem::kCheckColumns},
          {"1", "error measurements: step, time_s, before, after, before (fresh near), before (held), far and "
                "near interval (steps), near cutoff (m), sum |q| (C)"});
  w.write(E + "/near_fields", std::span<const double>(e.near_fields), {e.near_fields.size()},
          {"V/m, V/m^2", "E0 and total field gradient at each centre (9 per grain)"});
  w.write(E + "/far_rate", std::span<const double>(e.far_rate), {e.far_rate.size()},
          {"per s", "time derivative of the far cache (far_rate; empty when off)"});
  w.write(E + "/held_rate", std::span<const double>(e.held_rate), {e.held_rate.size()},
          {"N, N m per step", "time derivative of the held forces and torques (near_rate; empty when off)"});
  w.set_attr(E, "held_rate_energy_J", e.held_rate_energy_J);
  w.write(E + "/inner_offset", std::span<const std::int64_t>(e.inner_offset), {e.inner_offset.size()},
          {"1", "inner zone (near_inner_rel): CSR offsets over targets"});
  w.write(E + "/inner_source", std::span<const std::int64_t>(e.inner_source), {e.inner_source.size()},
          {"1", "inner zone: source grain * 25 + image code"});
  w.write(E + "/inner_geometry", std::span<const double>(e.inner_geometry), {e.inner_geometry.size()},
          {"m", "inner zone: centres and domain offsets at the last near evaluation (21 per grain)"});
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
  dem::ElectrostaticsState& e = cp.charge_state.electrostatics;
  const std::string E = "/charging/electrostatics";
  auto i64 = [&](const std::string& o, const char* k) {
    return static_cast<std::int64_t>(r.attr_double(o, k));
  };
  e.method = i64(E, "method");
  e.cache_valid = i64(E, "cache_valid");
  e.last_refresh_step = static_cast<std::uint64_t>(i64(E, "last_refresh_step"));
  e.interval_steps = i64(E, "interval_steps");
  e.near_cutoff_m = r.attr_double(E, "near_cutoff_m");
  e.next_check_step = static_cast<std::uint64_t>(i64(E, "next_check_step"));
  e.error_after_refresh = r.attr_double(E, "error_after_refresh");
  e.error_before_refresh = r.attr_double(E, "error_before_refresh");
  e.error_max = r.attr_double(E, "error_max");
  e.error_checks = i64(E, "error_checks");
  e.refreshes = i64(E, "refreshes");
  e.dipole_Cm = r.read(E + "/dipole_Cm").data;
  e.far = r.read(E + "/far").data;
  e.near_offset = to_i64(r.read(E + "/near_offset").data);
  e.near_source = to_i64(r.read(E + "/near_source").data);
  e.near_interval_steps = i64(E, "near_interval_steps");
  e.near_valid = i64(E, "near_valid");
  e.last_near_step = static_cast<std::uint64_t>(i64(E, "last_near_step"));
  e.held_energy_J = r.attr_double(E, "held_energy_J");
  e.prev_valid = i64(E, "prev_valid");
  e.prev_near_step = static_cast<std::uint64_t>(i64(E, "prev_near_step"));
  e.held_prev_energy_J = r.attr_double(E, "held_prev_energy_J");
  e.energy_J = r.attr_double(E, "energy_J");
  e.held = r.read(E + "/held").data;
  e.held_prev = r.read(E + "/held_prev").data;
  // Absent in checkpoints written before the held forces followed charge
  // changes: the first near evaluation after the resume fills it.
  if (r.exists(E + "/held_charges_C")) e.held_charges_C = r.read(E + "/held_charges_C").data;
  // Absent before the measurements were kept: the history starts at the resume.
  if (r.exists(E + "/checks")) e.checks = r.read(E + "/checks").data;
  if (r.exists(E + "/near_fields")) e.near_fields = r.read(E + "/near_fields").data;
  if (r.exists(E + "/far_rate")) e.far_rate = r.read(E + "/far_rate").data;
  if (r.exists(E + "/held_rate")) {
    e.held_rate = r.read(E + "/held_rate").data;
    e.held_rate_energy_J = r.attr_double(E, "held_rate_energy_J");
  }
  if (r.exists(E + "/inner_geometry")) {
    e.inner_offset = to_i64(r.read(E + "/inner_offset").data);
    e.inner_source = to_i64(r.read(E + "/inner_source").data);
    e.inner_geometry = r.read(E + "/inner_geometry").data;
  }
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
// The electrostatics' measurements against the direct sum, one row each,
// as columns over a time scale (opens as one xarray Dataset).
void write_error_checks(io::H5Writer& w, std::span<const double> rows) {
  constexpr std::size_t C = dem::kCheckColumns;
  const std::size_t m = rows.size() / C;
  if (m == 0) return;
  auto col = [&](std::size_t k) {
    std::vector<double> v(m);
    for (std::size_t r = 0; r < m; ++r) v[r] = rows[r * C + k];
    return v;
  };
  const std::string G = "/electrostatics_checks";
  w.create_group(G);
  struct Col {
    const char* name;
    std::size_t k;
    const char* units;
    const char* long_name;
  };
  const Col cols[] = {
      {"time_s", dem::kCheckTime, "s", "time of the measurement (at a far refresh)"},
      {"step", dem::kCheckStep, "1", "simulation step"},
      {"error_before_refresh", dem::kCheckBefore, "1", "RMS relative force error against the direct sum, stalest forces"},
      {"error_after_refresh", dem::kCheckAfter, "1",
       "RMS relative force error against the direct sum, right after the refresh"},
      {"error_before_refresh_fresh_near", dem::kCheckBeforeFreshNear, "1",
       "the same, near zone evaluated now over the stale far cache"},
      {"error_before_refresh_held", dem::kCheckBeforeHeld, "1", "the same, the held (extrapolated) near-zone forces"},
      {"far_interval_steps", dem::kCheckFarInterval, "1", "far-refresh interval after the measurement"},
      {"near_interval_steps", dem::kCheckNearInterval, "1", "near-zone interval after the measurement"},
      {"near_cutoff_m", dem::kCheckNearCutoff, "m", "near-zone radius after the measurement"},
      {"sum_abs_charge_C", dem::kCheckSumAbsCharge, "C", "sum of |domain charge| over the bed"},
  };
  for (const auto& c : cols) {
    const auto v = col(c.k);
    w.write(G + "/" + c.name, std::span<const double>(v), {m}, {c.units, c.long_name});
  }
  for (const auto& c : cols)
    if (std::string(c.name) != "time_s") w.attach_scale(G + "/" + c.name, 0, G + "/time_s");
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

// ---------------------------------------------------------------- stream
DemOutput::DemOutput(const std::filesystem::path& dir, const dem::DemConfig& cfg, std::size_t n,
                     const StreamCounts* resume)
    : dir_(dir), cfg_(cfg), n_(n), slices_(observable_slices(cfg)) {
  const auto tmp = dir_ / kStreamName;
  if (!resume) {
    h5_ = std::make_unique<io::H5Writer>(dir_ / "dem.h5", io::H5Writer::Stream{tmp, false});
    create_stream();
    return;
  }
  if (!std::filesystem::exists(tmp))
    throw InputError(dir_.string() + " has a checkpoint but no partial output " + kStreamName +
                     "; start the run again without {resume}");
  {
    // The rows the checkpoint covers are the run's history; later ones are
    // dropped (the continuation writes them again, bit-identical).
    io::H5Reader r(tmp);
    std::vector<std::vector<double>> cols;
    for (const auto& f : kSeries) cols.push_back(r.read(std::string("/timeseries/") + f.name).data);
    const auto ft = r.read("/particles/all/position/time").data;
    if (cols[0].size() < resume->samples || ft.size() < resume->frames)
      throw InputError("the partial output " + tmp.string() +
                       " is shorter than its checkpoint; start the run again without {resume}");
    samples_.resize(resume->samples);
    for (std::size_t k = 0; k < resume->samples; ++k)
      for (std::size_t c = 0; c < std::size(kSeries); ++c) {
        if (kSeries[c].d) samples_[k].*(kSeries[c].d) = cols[c][k];
        else samples_[k].*(kSeries[c].i) = static_cast<std::int64_t>(cols[c][k]);
      }
    frame_t_s_.assign(ft.begin(), ft.begin() + static_cast<std::ptrdiff_t>(resume->frames));
    frame_obs_.resize(resume->frames);
    for (const auto& f : kObsScalars) {
      const auto v = r.read(std::string("/observables/") + f.name).data;
      for (std::size_t k = 0; k < resume->frames; ++k) frame_obs_[k].*(f.d) = v[k];
    }
    for (const auto& f : kObsProfiles) {
      const auto v = r.read(std::string("/observables/") + f.name).data;
      for (std::size_t k = 0; k < resume->frames; ++k)
        (frame_obs_[k].*(f.v)).assign(v.begin() + static_cast<std::ptrdiff_t>(k * slices_),
                                      v.begin() + static_cast<std::ptrdiff_t>((k + 1) * slices_));
    }
    for (std::size_t k = 0; k < resume->frames; ++k) frame_obs_[k].t_s = frame_t_s_[k];
  }
  h5_ = std::make_unique<io::H5Writer>(dir_ / "dem.h5", io::H5Writer::Stream{tmp, true});
  for (const auto& f : kSeries) h5_->truncate_rows(std::string("/timeseries/") + f.name, resume->samples);
  h5_->truncate_rows("/particles/all/position/step", resume->frames);
  h5_->truncate_rows("/particles/all/position/time", resume->frames);
  for (const auto& f : kFrames)
    h5_->truncate_rows(std::string("/particles/all/") + f.name + "/value", resume->frames);
  h5_->truncate_rows("/observables/time_s", resume->frames);
  for (const auto& f : kObsScalars) h5_->truncate_rows(std::string("/observables/") + f.name, resume->frames);
  for (const auto& f : kObsProfiles) h5_->truncate_rows(std::string("/observables/") + f.name, resume->frames);
  samples_written_ = samples_.size();
}

DemOutput::~DemOutput() = default;

void DemOutput::create_stream() {
  io::H5Writer& w = *h5_;
  for (const auto& f : kSeries)
    w.create_appendable(std::string("/timeseries/") + f.name, {}, {f.units, f.long_name}, f.i != nullptr);
  // Dimension scales (xarray/netCDF readers): every series over time_s.
  for (const auto& f : kSeries)
    if (std::string(f.name) != "time_s")
      w.attach_scale(std::string("/timeseries/") + f.name, 0, "/timeseries/time_s");
  w.create_appendable("/observables/time_s", {}, {"s", "time of the particle frame"});
  std::vector<double> hD(slices_);
  for (std::size_t k = 0; k < slices_; ++k) hD[k] = static_cast<double>(k) + 0.5;
  w.write("/observables/height_D", std::span<const double>(hD), {slices_},
          {"mean diameters", "centre of each one-diameter slice above the floor"});
  for (const auto& f : kObsScalars) {
    w.create_appendable(std::string("/observables/") + f.name, {}, {f.units, f.long_name});
    w.attach_scale(std::string("/observables/") + f.name, 0, "/observables/time_s");
  }
  for (const auto& f : kObsProfiles) {
    w.create_appendable(std::string("/observables/") + f.name, {slices_}, {f.units, f.long_name});
    w.attach_scale(std::string("/observables/") + f.name, 0, "/observables/time_s");
    w.attach_scale(std::string("/observables/") + f.name, 1, "/observables/height_D");
  }
  w.create_appendable("/particles/all/position/step", {}, {"1", "step"}, true);
  w.create_appendable("/particles/all/position/time", {}, {"s", "time"});
  // h5netcdf refuses a variable with some dimensions labelled and some not,
  // so the H5MD values ([frame][grain][component]) stay unlabelled (open them
  // with phony_dims="sort"); step is labelled with time.
  w.attach_scale("/particles/all/position/step", 0, "/particles/all/position/time");
  for (const auto& f : kFrames) {
    const std::string base = std::string("/particles/all/") + f.name;
    w.create_appendable(base + "/value",
                        f.comps ? std::vector<std::size_t>{n_, f.comps} : std::vector<std::size_t>{n_},
                        {f.units, f.long_name});
    if (std::string(f.name) != "position") {
      w.hard_link("/particles/all/position/step", base + "/step");
      w.hard_link("/particles/all/position/time", base + "/time");
    }
  }
}

void DemOutput::flush_samples() {
  const std::size_t k0 = samples_written_, k1 = samples_.size();
  if (k1 == k0) return;
  for (const auto& f : kSeries) {
    const std::string path = std::string("/timeseries/") + f.name;
    if (f.d) {
      std::vector<double> v;
      for (std::size_t k = k0; k < k1; ++k) v.push_back(samples_[k].*(f.d));
      h5_->append(path, std::span<const double>(v));
    } else {
      std::vector<std::int64_t> v;
      for (std::size_t k = k0; k < k1; ++k) v.push_back(samples_[k].*(f.i));
      h5_->append(path, std::span<const std::int64_t>(v));
    }
  }
  samples_written_ = k1;
}

void DemOutput::on_sample(const dem::DemRun&, const Sample& row) {
  samples_.push_back(row);
  if (samples_.size() - samples_written_ >= 1024) flush_samples();
}

void DemOutput::on_frame(const dem::DemRun& run) {
  const Simulation& s = run.sim();
  const std::int64_t step = static_cast<std::int64_t>(s.step());
  const double t = s.time_s();
  h5_->append("/particles/all/position/step", std::span<const std::int64_t>(&step, 1));
  h5_->append("/particles/all/position/time", std::span<const double>(&t, 1));
  h5_->append("/observables/time_s", std::span<const double>(&t, 1));
  for (std::size_t f = 0; f < std::size(kFrames); ++f) {
    const auto v = frame_values(run, f);
    h5_->append(std::string("/particles/all/") + kFrames[f].name + "/value", std::span<const double>(v));
  }
  frame_t_s_.push_back(t);
  FrameObservables o = frame_observables(run, slices_);
  for (const auto& f : kObsScalars)
    h5_->append(std::string("/observables/") + f.name, std::span<const double>(&(o.*(f.d)), 1));
  for (const auto& f : kObsProfiles)
    h5_->append(std::string("/observables/") + f.name, std::span<const double>(o.*(f.v)));
  frame_obs_.push_back(std::move(o));
}

void DemOutput::on_checkpoint(const dem::DemRun& run) {
  // The stream first: a checkpoint never covers rows that are not on disk.
  flush_samples();
  h5_->flush();
  write_checkpoint(dir_ / "checkpoint.h5", cfg_, run.checkpoint_state(),
                   {samples_.size(), frame_t_s_.size()});
}

io::Json DemOutput::finish(const dem::DemRun& run, const JobContext& ctx) {
  const Simulation& s = run.sim();
  const GrainState& g = s.state();
  const dem::DemConfig& c = cfg_;
  const std::size_t n = n_;
  const std::filesystem::path& dir = dir_;
  flush_samples();
  io::Json summary = dem_summary(run);
  // Frame phases from the settling end (frames reloaded on resume carry no phase).
  for (auto& f : frame_obs_) f.phase = f.t_s > run.settle().end_s ? 1 : 0;
  ChargingAnalysis charging;
  if (run.charging_on()) {
    charging = analyse_charging(run, samples_, frame_obs_);
    for (auto it = charging.summary.begin(); it != charging.summary.end(); ++it)
      if (it.key() != "r_cg_series") summary[it.key()] = it.value();
    if (cfg_.grains.empty() && !charging.bed_state.is_null()) summary["bed_state"] = charging.bed_state;
    summary["notes"] =
        "rate_log10_per_s is the slope of log10 q_bar over the fit window (fit.rule), decades per "
        "second; rate_ln_per_s = rate_log10_per_s * ln 10. q_bar = (1/N) sum_i |sum_k q_ik|. "
        "particle_steps_per_s counts steps over all wall time of this run, including resumed segments.";
  }

  // Plots (a missing gnuplot only warns), from the samples in memory.
  std::vector<double> ke_t, ke, ts, bed, com, dz;
  for (std::size_t k = 0; k < samples_.size(); ++k) {
    const double e = samples_[k].kinetic_J + samples_[k].rotational_J;
    if (e > 0) {  // log axis: leave out the exact zero of a bed dropped from rest
      ke_t.push_back(samples_[k].t_s);
      ke.push_back(e);
    }
    ts.push_back(samples_[k].t_s);
    bed.push_back(samples_[k].bed_height_m * 1e3);
    com.push_back(samples_[k].com_height_m * 1e3);
    dz.push_back(samples_[k].delta_z_m * 1e3);
  }
  char settle_line[160];
  std::snprintf(settle_line, sizeof settle_line,
                "set arrow from %.9g, graph 0 to %.9g, graph 1 nohead dt 2 lc rgb 'gray'\n",
                run.settle().end_s, run.settle().end_s);
  io::render_png(io::datablock("ke", {ke_t, ke}) + settle_line +
                     "set logscale y\nset xlabel 't (s)'\nset ylabel 'kinetic energy (J)'\n"
                     "set title 'DEM: kinetic energy (dashed: end of settling)'\n"
                     "plot $ke using 1:2 with lines title 'translational + rotational'\n",
                 dir / "kinetic_energy.png");
  io::render_png(io::datablock("h", {ts, bed, com, dz}) + settle_line +
                     "set xlabel 't (s)'\nset ylabel 'height (mm)'\n"
                     "set title 'DEM: bed height (dashed: end of settling)'\n"
                     "plot $h using 1:2 with lines title 'bed height (95% of tops)', "
                     "$h using 1:3 with lines title 'centre of mass z_c', "
                     "$h using 1:4 with lines title 'Δz = <|z_c - z_i|>'\n",
                 dir / "bed_height.png");
  if (run.charging_on()) plot_charging(dir, run, samples_, frame_obs_, charging);
  // The stream becomes dem.h5 last, just before summary.json: the figures
  // (seconds of gnuplot) come first, so a kill -9 while finishing almost
  // always finds the partial stream and its checkpoint, which resume.
  {
    io::H5Writer& w = *h5_;
    w.set_attr("/", "creator", std::string("selfcharge dem"));
    w.set_attr("/", "dt_s", s.dt_s());
    w.set_attr("/", "settle_end_s", run.settle().end_s);
    w.set_attr("/", "kick_speed_m_s", s.kick_speed_m_s());
    w.set_attr("/", "box_reading", std::string(dem::to_string(c.box.reading)));
    w.set_attr("/", "command_line", ctx.command_line);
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
    w.set_attr("/particles/all/box", "boundary", std::vector<std::string>{"periodic", "periodic", "none"});
    const std::vector<double> edges{c.box.lx_m, c.box.ly_m, std::max(dem::bed_height(g), 0.0)};
    w.write("/particles/all/box/edges", std::span<const double>(edges), {3},
            {"m", "box lengths (z: bed height, not periodic)"});
    w.write("/particles/all/radius", std::span<const double>(g.radius_m), {n}, {"m", "grain radius"});
    w.write("/particles/all/mass", std::span<const double>(g.mass_kg), {n}, {"kg", "grain mass"});
    std::vector<double> ch;
    for (const auto& q : g.charges_C) ch.insert(ch.end(), q.begin(), q.end());
    w.write("/particles/all/domain_charges", std::span<const double>(ch), {n, 6},
            {"C", "charge domains +x -x +y -y +z -z (body frame), final state"});
    if (run.charging_on() && charging.summary.contains("r_cg_series")) {
      std::vector<double> rb, rl;
      for (const auto& v : charging.summary["r_cg_series"]["bed"]) rb.push_back(v.is_null() ? std::nan("") : v.get<double>());
      for (const auto& v : charging.summary["r_cg_series"]["fastest_layers"])
        rl.push_back(v.is_null() ? std::nan("") : v.get<double>());
      w.write("/observables/r_cg_bed", std::span<const double>(rb), {rb.size()},
              {"1", "R_cg = k_e q_bar^2/(r_min^2 m g) over the whole bed (Fig. 3b, d)"});
      w.write("/observables/r_cg_fastest_layers", std::span<const double>(rl), {rl.size()},
              {"1", "R_cg over the three fastest-charging slices"});
      w.attach_scale("/observables/r_cg_bed", 0, "/observables/time_s");
      w.attach_scale("/observables/r_cg_fastest_layers", 0, "/observables/time_s");
    }
    if (run.charging_on()) write_error_checks(w, run.charging().electrostatics->check_history());
    w.close();
  }
  write_text_atomic(dir / "dem.xdmf", xdmf_text("dem.h5", frame_t_s_, n, XdmfSlices::Xdmf3Syntax));
  write_text_atomic(dir / "dem_xdmf2.xmf", xdmf_text("dem.h5", frame_t_s_, n, XdmfSlices::HyperSlab));
  std::error_code ec;
  std::filesystem::remove(dir / kStreamName, ec);  // closed and renamed: nothing left
  io::write_json(dir / "summary.json", summary);
  return summary;
}

// ---------------------------------------------------------------- summary
io::Json dem_summary(const dem::DemRun& run) {
  using J = io::Json;
  const Simulation& s = run.sim();
  const GrainState& g = s.state();
  const dem::DemConfig& c = s.config();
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
  j["wall_s"] = run.wall_s();
  j["particle_steps_per_s"] =
      run.wall_s() > 0 ? static_cast<double>(n) * static_cast<double>(s.step()) / run.wall_s() : 0.0;
  j["notes"] =
      "the charge model is off (chi_e = eta = 0 and no charges given), so charges stay as given "
      "and there is no charging rate to fit; rate_log10_per_s, rate_ln_per_s and fit_window_s "
      "are null rather than a number that would mean nothing. "
      "q_bar_final_C is (1/N) sum_i |sum_k q_ik| of the carried charges. particle_steps_per_s "
      "counts steps over all wall time of this run, including resumed segments.";
  j["grains"] = n;
  j["threads"] = dem::thread_count();
  j["dt_s"] = s.dt_s();
  j["shortest_collision_s"] = s.min_contact_duration_s();
  j["steps_per_shortest_collision"] = s.min_contact_duration_s() / s.dt_s();
  j["restitution"] = c.contact.restitution();
  j["kick_speed_m_s"] = s.kick_speed_m_s();
  j["kick_mode"] = c.run.kick ? dem::to_string(c.run.kick_mode) : "off";
  j["box"] = {{"reading", dem::to_string(c.box.reading)}, {"lx_m", c.box.lx_m}, {"ly_m", c.box.ly_m},
              {"bottom_wall", c.box.bottom_wall}};
  j["settle"] = {{"enabled", c.run.settle},
                 {"end_s", run.settle().end_s},
                 {"end_step", run.settle().end_step},
                 {"reason", run.settle().reason},
                 {"max_speed_m_s", run.settle().max_speed_m_s},
                 {"packing_fraction", run.settle().packing_fraction}};
  j["agitation_s"] = s.time_s() - run.settle().end_s;
  j["collisions"] = s.total_contacts();
  j["wall_collisions"] = s.total_wall_contacts();
  j["final"] = {{"kinetic_energy_J", s.kinetic_energy()},
                {"rotational_energy_J", s.rotational_energy()},
                {"bed_height_m", dem::bed_height(g)},
                {"com_height_m", dem::centre_of_mass_height(g)},
                {"delta_z_m", dem::mean_abs_height_spread(g)}};
  j["charging"] = {{"chi_e", c.charging.chi_e},
                   {"eta", c.charging.eta},
                   {"on", run.charging_on()},
                   {"domain_radius", dem::to_string(c.charging.domain_radius)},
                   {"first_touch", dem::to_string(c.charging.first_touch)}};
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

bool dem_resumable(const std::filesystem::path& dir) {
  std::error_code ec;
  return std::filesystem::exists(dir / "checkpoint.h5", ec) && std::filesystem::exists(dir / kStreamName, ec);
}

}  // namespace selfcharge::pipeline
