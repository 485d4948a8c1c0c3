// The dem job's stream (output.hpp): the time series, the H5MD frames and the
// frame observables written into DIR/.dem.h5.partial as the run produces
// them, and the checkpoint with them.
#include <cmath>
#include <filesystem>

#include "h5_layout.hpp"
#include "output.hpp"
#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/io/h5.hpp"

namespace selfcharge::pipeline {

using dem::GrainState;
using dem::Sample;
using dem::Simulation;

using analysis::FrameObservables;

namespace {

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
    {"retouches", nullptr, &Sample::retouches, "1",
     "cumulative touches of pairs not yet re-armed by the first-touch rule (no neutralisation)"},
    {"gravitational_energy_J", &Sample::gravitational_J, nullptr, "J", "gravitational energy -sum_i m_i g.x_i"},
    {"elastic_energy_J", &Sample::elastic_J, nullptr, "J",
     "elastic energy recoverable from the contacts (normal and tangential springs)"},
    {"electrostatic_energy_J", &Sample::electrostatic_J, nullptr, "J",
     "electrostatic energy of the forces applied at the step (0 without the charge model)"},
    {"total_energy_J", &Sample::total_J, nullptr, "J",
     "kinetic + rotational + gravitational + elastic + electrostatic energy"},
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

// Per-frame observables (analysis/bed_frame.hpp): scalars over frames, per-slice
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

std::vector<double> frame_values(const dem::DemRun& run, std::size_t field) {
  const GrainState& g = run.sim().state();
  if (field == 5) return analysis::grain_polarisation_Cm(run);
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

}  // namespace

DemOutput::DemOutput(const std::filesystem::path& dir, const dem::DemConfig& cfg, std::size_t n,
                     const StreamCounts* resume)
    : dir_(dir), cfg_(cfg), n_(n), slices_(analysis::observable_slices(cfg)) {
  const auto tmp = dir_ / kStreamName;
  if (!resume) {
    h5_ = std::make_unique<io::H5Writer>(dir_ / "dem.h5", io::H5Writer::Stream{tmp, false});
    create_stream();
    return;
  }
  // The stream restarts from its copy at the checkpoint (the stream itself
  // may have been killed mid-write); runs checkpointed before that copy
  // existed resume from the stream, as they always did.
  const auto snap = dir_ / kStreamAtCheckpointName;
  if (std::filesystem::exists(snap)) {
    std::error_code ec;
    std::filesystem::copy_file(snap, tmp, std::filesystem::copy_options::overwrite_existing, ec);
    if (ec)
      throw RuntimeError("cannot restore the output stream from " + snap.string() + ": " + ec.message());
  } else if (!std::filesystem::exists(tmp))
    throw InputError(dir_.string() + " has a checkpoint but no partial output " + kStreamName +
                     "; start the run again without {resume}");
  {
    // The rows the checkpoint covers are the run's history; later ones are
    // dropped (the continuation writes them again, bit-identical).
    io::H5Reader r(tmp);
    std::vector<std::vector<double>> cols;
    for (const auto& f : kSeries) {
      const std::string path = std::string("/timeseries/") + f.name;
      if (!r.exists(path))
        throw InputError("the partial output " + tmp.string() + " has no " + path +
                         " (written by an older selfcharge); finish the run with that version, or start it "
                         "again without {resume}");
      cols.push_back(r.read(path).data);
    }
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
  FrameObservables o = analysis::frame_observables(run, slices_);
  for (const auto& f : kObsScalars)
    h5_->append(std::string("/observables/") + f.name, std::span<const double>(&(o.*(f.d)), 1));
  for (const auto& f : kObsProfiles)
    h5_->append(std::string("/observables/") + f.name, std::span<const double>(o.*(f.v)));
  frame_obs_.push_back(std::move(o));
}

void DemOutput::copy_stream_at_checkpoint() {
  // A temporary renamed into place: a kill during the copy leaves the
  // previous copy, which matches the previous checkpoint (and the temporary,
  // which the next start in DIR removes).
  AtomicFile copy(dir_ / kStreamAtCheckpointName);
  std::error_code ec;
  std::filesystem::copy_file(dir_ / kStreamName, copy.tmp_path(), std::filesystem::copy_options::overwrite_existing,
                             ec);
  if (ec)
    throw RuntimeError("cannot copy the output stream for the checkpoint in " + dir_.string() + ": " +
                       ec.message());
  copy.commit();
}

void DemOutput::on_checkpoint(const dem::DemRun& run) {
  // The stream first: a checkpoint never covers rows that are not on disk.
  flush_samples();
  h5_->flush();
  copy_stream_at_checkpoint();
  write_checkpoint(dir_ / "checkpoint.h5", cfg_, run.checkpoint_state(),
                   {samples_.size(), frame_t_s_.size()});
}

}  // namespace selfcharge::pipeline
