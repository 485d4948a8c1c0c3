// selfcharge._selfcharge: the pipeline functions the CLI calls (run_analyze,
// fit_exp_decay, run_turing, run_dem, run_sweep, run_compare), bound with
// pybind11 (docs/python.md). Each function takes a dict of the CLI's options
// under their Python names (--window-s -> window_s) and maps it onto the
// Options struct as app/cmd_*.cpp maps the flags; the keyword arguments, their
// defaults and the typed results are the pure-Python layer's (selfcharge/).
//
// Every job runs with the GIL released, one at a time per process (Debian's
// HDF5 is not thread-safe, and the interrupt flag of core/interrupt.hpp is
// process-wide). Called from the main thread, a job takes SIGINT the CLI's
// way (core/interrupt.hpp: the signal is recorded, the job stops at its next
// check, a DEM run at a checkpoint) and the module raises KeyboardInterrupt.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"
#include "selfcharge/core/interrupt.hpp"
#include "selfcharge/core/progress.hpp"
#include "selfcharge/fit/exp_decay.hpp"
#include "selfcharge/pipeline/analyze.hpp"
#include "selfcharge/pipeline/compare.hpp"
#include "selfcharge/pipeline/dem.hpp"
#include "selfcharge/pipeline/fit_json.hpp"
#include "selfcharge/pipeline/sweep.hpp"
#include "selfcharge/pipeline/turing.hpp"

namespace py = pybind11;
using namespace selfcharge;

namespace {

// Library field name -> keyword argument (the CLI's flag table, app/cmd_*.cpp,
// with each flag written as its keyword: --window-s -> window_s).
using Names = std::map<std::string, std::string, std::less<>>;

const Names kCommon = {{"out_dir", "out"}, {"force", "force"}};

const Names kAnalyzeNames = {
    {"input", "input"}, {"window_s", "window_s"}, {"t0_s", "t0_s"}, {"fps", "fps"},
    {"combine", "combine"}, {"roi", "roi"}, {"plate_row", "plate_row"}, {"px_per_mm", "px_per_mm"},
    {"level", "level"}, {"noise_k", "noise_k"}, {"allow_truncated", "allow_truncated"}, {"loss", "loss"},
    {"loss_scale", "loss_scale"}, {"bootstrap", "bootstrap"}, {"replicates", "bootstrap_replicates"},
    {"block_length", "block_length"}, {"seed", "seed"}, {"SuperpositionOptions.window_s", "window_s"},
    {"SuperpositionOptions.t0_s", "t0_s"}, {"SuperpositionOptions.fps", "fps"},
    {"SuperpositionOptions.combine", "combine"}, {"SuperpositionOptions.rotate_deg", "rotate"},
    {"SuperpositionOptions.flip", "flip"}, {"SuperpositionOptions.roi_x", "roi"},
    {"SuperpositionOptions.allow_truncated", "allow_truncated"}, {"rotate_deg", "rotate"}, {"flip", "flip"},
    {"SuperpositionOptions.video_reader", "video_reader"},
    {"SuperpositionOptions.decode_threads", "decode_threads"}, {"SuperpositionOptions.luma", "luma"},
    {"compress_cube", "compress_cube"}};

const Names kFitNames = {{"replicates", "bootstrap_replicates"}, {"block_length", "block_length"},
                         {"seed", "seed"}, {"loss", "loss"}, {"scale", "loss_scale"}};

const Names kTuringNames = {
    {"A", "A"}, {"B", "B"}, {"Dp", "Dp"}, {"Dc", "Dc"}, {"nx", "nx"}, {"ny", "ny"}, {"nz", "nz"}, {"dx", "dx"},
    {"z_boundary", "z_boundary"}, {"solver", "solver"}, {"dt", "dt"}, {"allow_unstable", "allow_unstable"},
    {"t_end", "t_end"}, {"n_out", "n_out"}, {"amplitude", "amplitude"}, {"seed", "seed"},
    {"tolerance_log10", "fit_tol"}, {"min_change_log10", "fit_min_change"}, {"transient.A", "transient_A"},
    {"transient.B", "transient_B"}, {"transient.t_end", "transient_t_end"}, {"map_A", "map_A"},
    {"map_AmB", "map_AmB"}, {"map_fit", "map_fit"}, {"cells_per_wavelength", "cells_per_wavelength"},
    {"transient_energy_ratio", "transient_ratio"}, {"agreement_z", "agreement_z"}, {"scan_A", "scan_A"}};

const Names kDemNames = {{"config", "config"}, {"resume", "resume"}, {"threads", "threads"},
                         {"max_steps", "max_steps"}};

const Names kSweepNames = {{"config", "config"},         {"shard", "shard"},
                           {"max_points", "max_points"}, {"point_max_steps", "point_max_steps"},
                           {"merge_only", "merge_only"}, {"threads", "threads"},
                           {"points_from", "points_from"}, {"simulator", "simulator"}};

const Names kCompareNames = {{"measured", "measured"},
                             {"sim", "sim"},
                             {"exponent_n", "exponent_n"},
                             {"turing_time_scale_s", "turing_time_scale_s"},
                             {"time_scale_source", "time_scale_source"},
                             {"z", "z"},
                             {"calibrate_on", "calibrate_on"},
                             {"calibrate_correspondence", "calibrate_correspondence"},
                             {"time_scale_from", "turing_time_scale_from"}};

PyObject* g_input_error = nullptr;  // selfcharge.SelfchargeInputError (a ValueError)

std::string render(const InputError& e, const Names& names) {
  return render_option_marks(e.marked(), [&](std::string_view name) {
    if (auto it = names.find(name); it != names.end()) return it->second;
    if (auto it = kCommon.find(name); it != kCommon.end()) return it->second;
    return std::string(name);
  });
}

[[noreturn]] void raise(PyObject* type, const std::string& msg) {
  PyErr_SetString(type, msg.c_str());
  throw py::error_already_set();
}

// ------------------------------------------------------------ options

// d[key] as T when present and not None.
template <class T>
bool get(const py::dict& d, const char* key, T& dst) {
  if (!d.contains(key)) return false;
  py::object v = d[key];
  if (v.is_none()) return false;
  try {
    dst = v.cast<T>();
  } catch (const py::cast_error&) {
    raise(PyExc_TypeError, std::string(key) + ": cannot take " +
                               py::str(py::type::of(v).attr("__name__")).cast<std::string>());
  }
  return true;
}

std::string get_str(const py::dict& d, const char* key, std::string def) {
  if (d.contains(key) && !d[key].is_none()) return py::str(d[key]).cast<std::string>();
  return def;
}

void require_positive(const std::string& name, double v) {
  if (!std::isfinite(v) || !(v > 0)) throw InputError(name + " must be > 0 (got " + format_number(v) + ")");
}

pipeline::OutputOptions output_of(const py::dict& d) {
  pipeline::OutputOptions o;
  o.out_dir = get_str(d, "out", "");
  get(d, "force", o.force);
  return o;
}

pipeline::JobContext context_of(const py::dict& d, const char* call) {
  pipeline::JobContext c;
  get(d, "quiet", c.quiet);
  c.command_line = std::string("python: selfcharge.") + call + "(...)";
  return c;
}

// ------------------------------------------------------------ running a job

std::mutex g_job_mutex;            // one job at a time per process
std::atomic<int> g_jobs_running{0};  // jobs inside their GIL-free part (tests)

extern "C" void on_sigint(int) { raise_interrupt(SIGINT); }

bool on_main_thread() {
  py::module_ threading = py::module_::import("threading");
  return threading.attr("current_thread")().is(threading.attr("main_thread")());
}

// The optional progress callback, called as callback(done, total, label, unit)
// at most every 0.1 s and at each Progress's end, with the GIL. An exception
// it raises stops the job (as SIGINT does) and is re-raised afterwards.
class ProgressBridge {
 public:
  explicit ProgressBridge(py::object cb) : cb_(std::move(cb)) {
    hook_ = [this](const std::string& label, std::uint64_t done, std::uint64_t total, const std::string& unit) {
      call(label, done, total, unit);
    };
  }
  const Progress::Hook* hook() const { return cb_.is_none() ? nullptr : &hook_; }
  // Re-raises what the callback raised, if anything (with the GIL).
  void rethrow() {
    if (error_) {
      error_->restore();
      error_.reset();
      throw py::error_already_set();
    }
  }
  bool failed() const { return error_.has_value(); }

 private:
  void call(const std::string& label, std::uint64_t done, std::uint64_t total, const std::string& unit) {
    if (error_) return;
    const auto now = std::chrono::steady_clock::now();
    const bool end = total > 0 && done >= total;
    auto& last = last_[label];
    if (!end && last.time_since_epoch().count() != 0 && now - last < std::chrono::milliseconds(100)) return;
    last = now;
    py::gil_scoped_acquire gil;
    try {
      cb_(done, total, label, unit);
    } catch (py::error_already_set& e) {
      error_.emplace(std::move(e));
      raise_interrupt(SIGINT);  // stop the job at its next check
    }
  }
  py::object cb_;
  Progress::Hook hook_;
  std::map<std::string, std::chrono::steady_clock::time_point> last_;
  std::optional<py::error_already_set> error_;
};

// Runs `job` with the GIL released and translates what it throws:
// InputError -> SelfchargeInputError (message with keyword names),
// RuntimeError -> RuntimeError, interrupted by SIGINT -> KeyboardInterrupt.
template <class F>
auto run_job(const Names& names, py::object progress, bool serialize, F&& job) -> decltype(job()) {
  using R = decltype(job());
  ProgressBridge bridge(std::move(progress));
  const bool main_thread = on_main_thread();
  std::optional<R> result;
  std::exception_ptr error;
  bool interrupted = false;
  {
    py::gil_scoped_release nogil;
    std::unique_lock<std::mutex> lock(g_job_mutex, std::defer_lock);
    if (serialize) lock.lock();
    struct sigaction ours {}, theirs {};
    if (main_thread) {
      ours.sa_handler = on_sigint;
      sigemptyset(&ours.sa_mask);
      sigaction(SIGINT, &ours, &theirs);
    }
    clear_interrupt();
    const Progress::Hook* saved = Progress::thread_hook();
    Progress::thread_hook() = bridge.hook();
    ++g_jobs_running;
    try {
      result.emplace(job());
    } catch (...) {
      error = std::current_exception();
    }
    --g_jobs_running;
    Progress::thread_hook() = saved;
    interrupted = interrupt_signal() == SIGINT;
    clear_interrupt();
    if (main_thread) sigaction(SIGINT, &theirs, nullptr);
  }
  bridge.rethrow();  // the callback's own exception comes first
  if (error) {
    try {
      std::rethrow_exception(error);
    } catch (const InputError& e) {
      raise(g_input_error, render(e, names));
    } catch (const RuntimeError& e) {
      raise(interrupted ? PyExc_KeyboardInterrupt : PyExc_RuntimeError, e.what());
    } catch (const py::error_already_set&) {
      throw;
    } catch (const std::exception& e) {
      raise(PyExc_RuntimeError, e.what());
    }
  }
  // A SIGINT after the job's last check: Python raises KeyboardInterrupt soon.
  if (interrupted) PyErr_SetInterrupt();
  return std::move(*result);
}

// Option mapping errors (before the job starts) translated the same way.
template <class F>
auto mapping(const Names& names, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InputError& e) {
    raise(g_input_error, render(e, names));
  }
}

// ------------------------------------------------------------ conversions

py::array_t<double> array(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

py::array_t<double> matrix(const std::vector<std::vector<double>>& rows, std::size_t cols) {
  py::array_t<double> a({static_cast<py::ssize_t>(rows.size()), static_cast<py::ssize_t>(cols)});
  double* p = a.mutable_data();
  for (const auto& r : rows) {
    if (r.size() != cols) throw RuntimeError("ragged row profiles");
    p = std::copy(r.begin(), r.end(), p);
  }
  return a;
}

std::vector<double> vector_of(const py::object& o) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a = py::array_t<double>::ensure(o);
  if (!a) raise(PyExc_TypeError, "expected a 1-d sequence of numbers");
  if (a.ndim() != 1) raise(g_input_error, "expected a 1-d array (got " + std::to_string(a.ndim()) + " dimensions)");
  return std::vector<double>(a.data(), a.data() + a.size());
}

// "a,b,c" or a sequence -> "a,b,c" (the CLI's text).
std::string joined(const py::object& o) {
  if (py::isinstance<py::str>(o)) return o.cast<std::string>();
  std::ostringstream s;
  bool first = true;
  for (auto v : o) {
    s << (first ? "" : ",") << py::str(v).cast<std::string>();
    first = false;
  }
  return s.str();
}

// "lo:hi:n" -> (lo, hi, n), as cmd_turing.cpp.
void parse_range(const std::string& name, const std::string& s, double* lo, double* hi, int* n) {
  std::istringstream is(s);
  char c1 = 0, c2 = 0;
  if (!(is >> *lo >> c1 >> *hi >> c2 >> *n) || c1 != ':' || c2 != ':' || !is.eof())
    throw InputError("{" + name + "} must be LO:HI:N (got '" + s + "')");
}
std::string range_text(const py::object& o) {
  if (py::isinstance<py::str>(o)) return o.cast<std::string>();
  std::ostringstream s;
  bool first = true;
  for (auto v : o) {
    s << (first ? "" : ":") << py::str(v).cast<std::string>();
    first = false;
  }
  return s.str();
}

// ------------------------------------------------------------ the jobs

py::dict py_analyze(const std::string& input, const py::dict& d, py::object progress) {
  pipeline::AnalyzeOptions o = mapping(kAnalyzeNames, [&] {
    pipeline::AnalyzeOptions o;
    o.fit.bootstrap.replicates = 400;  // the CLI's default
    o.input = input;
    o.output = output_of(d);
    double fps = 0;
    if (get(d, "fps", fps)) {
      require_positive("{fps}", fps);
      o.superposition.fps = fps;
    }
    get(d, "window_s", o.superposition.window_s);
    get(d, "rotate", o.superposition.rotate_deg);
    o.superposition.flip = imaging::parse_flip(get_str(d, "flip", "none"));
    bool no_sensitivity = false;
    get(d, "no_level_sensitivity", no_sensitivity);
    o.level_sensitivity = !no_sensitivity;
    o.superposition.video_reader = imaging::parse_video_reader(get_str(d, "video_reader", "auto"));
    get(d, "decode_threads", o.superposition.decode_threads);
    o.superposition.luma = imaging::parse_luma_mapping(get_str(d, "luma", "expand"));
    get(d, "compress_cube", o.compress_cube);
    o.superposition.combine = imaging::parse_combine(get_str(d, "combine", "mean"));
    const std::string t0 = get_str(d, "t0_s", "0");
    if (t0 == "auto") {
      o.t0_auto = true;
      o.superposition.t0_s = 0;
    } else {
      std::istringstream is(t0);
      double v = 0;
      if (!(is >> v) || !is.eof() || !std::isfinite(v))
        throw InputError("{t0_s} must be 'auto' or a time in s (got '" + t0 + "')");
      o.superposition.t0_s = v;
    }
    if (d.contains("roi") && !d["roi"].is_none()) o.roi = imaging::parse_roi(joined(d["roi"]));
    get(d, "plate_row", o.plate_row);
    get(d, "px_per_mm", o.px_per_mm);
    const std::string level = get_str(d, "level", "auto");
    if (level != "auto") {
      std::istringstream is(level);
      double v = 0;
      if (!(is >> v) || !is.eof() || !std::isfinite(v))
        throw InputError("{level} must be 'auto' or a gray value (got '" + level + "')");
      o.level = v;
    }
    get(d, "noise_k", o.level_options.noise_k);
    get(d, "allow_truncated", o.superposition.allow_truncated);
    o.fit.loss.kind = fit::loss_from_string(get_str(d, "loss", "squared"));
    get(d, "loss_scale", o.fit.loss.scale);
    get(d, "bootstrap", o.fit.bootstrap.enabled);
    get(d, "bootstrap_replicates", o.fit.bootstrap.replicates);
    get(d, "block_length", o.fit.bootstrap.block_length);
    get(d, "seed", o.fit.bootstrap.seed);
    return o;
  });
  const pipeline::JobContext ctx = context_of(d, "analyze");
  pipeline::AnalyzeResult r =
      run_job(kAnalyzeNames, std::move(progress), true, [&] { return pipeline::run_analyze(o, ctx); });
  py::dict out;
  out["summary"] = r.summary.dump();
  out["fit"] = pipeline::fit_to_json(r.fit).dump();
  out["fit_residuals"] = array(r.fit.residuals);
  out["t"] = array(r.t_s);
  out["h"] = array(r.h);
  out["h_err"] = array(r.h_stderr);
  out["profiles"] = matrix(r.profiles, r.profile_height.size());
  out["profile_height"] = array(r.profile_height);
  out["unit"] = r.unit;
  out["frames"] = r.frames;
  out["superpositions"] = r.superpositions;
  out["plate_row"] = r.plate_row;
  out["level"] = r.level.value;
  out["level_mode"] = r.level.mode;
  out["fit_from"] = r.fit_from;
  out["notes"] = r.notes;
  return out;
}

// The fit of `selfcharge fit` (app/cmd_fit.cpp) on arrays instead of a CSV.
py::dict py_fit(const py::object& t_in, const py::object& h_in, const py::object& herr_in, const py::dict& d,
             py::object progress) {
  std::vector<double> t, h, herr;
  fit::ExpDecayOptions o = mapping(kFitNames, [&] {
    t = vector_of(t_in);
    h = vector_of(h_in);
    if (!herr_in.is_none()) herr = vector_of(herr_in);
    double a_start = 0;
    get(d, "a_start", a_start);
    if (!std::isfinite(a_start) || a_start < 0)
      throw InputError("a_start must be a finite rate >= 0 (got " + std::to_string(a_start) + ")");
    double loss_scale = 1.0;
    get(d, "loss_scale", loss_scale);
    require_positive("loss_scale", loss_scale);
    bool allow_duplicate_t = false;
    get(d, "allow_duplicate_t", allow_duplicate_t);
    // Two points at one time: refused unless asked for (cmd_fit.cpp's rule).
    if (!allow_duplicate_t) {
      std::vector<std::size_t> order(t.size());
      for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return t[a] < t[b]; });
      for (std::size_t k = 1; k < order.size(); ++k)
        if (t[order[k]] == t[order[k - 1]])
          throw InputError("t = " + std::to_string(t[order[k]]) + " appears at indices " +
                           std::to_string(order[k - 1]) + " and " + std::to_string(order[k]) +
                           "; remove the repeat, or pass allow_duplicate_t=True if they are replicates");
    }
    fit::ExpDecayOptions o;
    bool no_weights = false;
    get(d, "no_weights", no_weights);
    o.use_weights = !no_weights;
    o.loss.kind = fit::loss_from_string(get_str(d, "loss", "squared"));
    o.loss.scale = loss_scale;
    const std::string polish = get_str(d, "polish", "ceres");
    if (polish == "ceres") o.polish = fit::Polish::kCeres;
    else if (polish == "tiny-solver") o.polish = fit::Polish::kTinySolver;
    else if (polish == "gauss-newton") o.polish = fit::Polish::kGaussNewton;
    else throw InputError("polish must be ceres, tiny-solver or gauss-newton (got '" + polish + "')");
    get(d, "bootstrap", o.bootstrap.enabled);
    get(d, "bootstrap_replicates", o.bootstrap.replicates);
    get(d, "block_length", o.bootstrap.block_length);
    get(d, "seed", o.bootstrap.seed);
    if (a_start > 0) o.initial = std::array<double, 3>{a_start, 0.0, 0.0};
    return o;
  });
  fit::ExpDecayResult r = run_job(kFitNames, std::move(progress), false,
                                  [&] { return fit::fit_exp_decay(t, h, herr, o); });
  py::dict out;
  out["fit"] = pipeline::fit_to_json(r).dump();
  out["residuals"] = array(r.residuals);
  out["report"] = r.BriefReport();
  return out;
}

py::dict py_turing(const py::dict& d, py::object progress) {
  pipeline::TuringOptions o = mapping(kTuringNames, [&] {
    pipeline::TuringOptions o;
    o.output = output_of(d);
    get(d, "A", o.parameters.A);
    get(d, "B", o.parameters.B);
    get(d, "Dp", o.parameters.Dp);
    get(d, "Dc", o.parameters.Dc);
    get(d, "nx", o.grid.nx);
    get(d, "ny", o.grid.ny);
    get(d, "nz", o.grid.nz);
    const std::string dx = get_str(d, "dx", "auto");
    if (dx == "auto") {
      o.grid.dx = 0;  // resolved from the parameters (TuringOptions::grid)
    } else {
      std::size_t used = 0;
      double v = 0;
      try {
        v = std::stod(dx, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != dx.size() || !(v > 0)) throw InputError("{dx} must be 'auto' or a number > 0 (got '" + dx + "')");
      o.grid.dx = v;
    }
    get(d, "cells_per_wavelength", o.cells_per_wavelength);
    get(d, "transient_ratio", o.transient_energy_ratio);
    get(d, "agreement_z", o.agreement_z);
    const std::string scan_A = d.contains("scan_A") ? range_text(d["scan_A"]) : "auto";
    if (scan_A == "off") o.scan_n = 0;
    else if (scan_A != "auto") parse_range("scan_A", scan_A, &o.scan_A_min, &o.scan_A_max, &o.scan_n);
    o.grid.z_boundary = turing::z_boundary_from_string(get_str(d, "z_boundary", "cell"));
    o.solver = pipeline::turing_solver_from_string(get_str(d, "solver", "exact"));
    get(d, "dt", o.euler.dt);
    get(d, "allow_unstable", o.euler.allow_unstable);
    get(d, "t_end", o.run.t_end);
    get(d, "n_out", o.run.n_out);
    get(d, "snapshots", o.run.snapshot_times);
    get(d, "seed", o.seed);
    get(d, "amplitude", o.amplitude);
    get(d, "fit_tol", o.rate_fit.tolerance_log10);
    get(d, "fit_min_change", o.rate_fit.min_change_log10);
    get(d, "transient_A", o.transient.A);
    get(d, "transient_B", o.transient.B);
    get(d, "transient_t_end", o.transient.t_end);
    get(d, "map", o.map);
    get(d, "map_fit", o.map_options.fit_runs);
    if (o.map) {
      auto& mo = o.map_options;
      const std::string map_A = d.contains("map_A") ? range_text(d["map_A"]) : "0:0.001:11";
      const std::string map_AmB = d.contains("map_AmB") ? range_text(d["map_AmB"]) : "-0.001:0:11";
      parse_range("map_A", map_A, &mo.A_min, &mo.A_max, &mo.n_A);
      parse_range("map_AmB", map_AmB, &mo.AmB_min, &mo.AmB_max, &mo.n_AmB);
      mo.run = o.run;
      mo.run.snapshot_times.clear();
      double map_t_end = 0;
      get(d, "map_t_end", map_t_end);
      if (map_t_end != 0) mo.run.t_end = map_t_end;
      mo.seed = o.seed;
    }
    return o;
  });
  const pipeline::JobContext ctx = context_of(d, "turing");
  pipeline::TuringResult r =
      run_job(kTuringNames, std::move(progress), true, [&] { return pipeline::run_turing(o, ctx); });
  py::dict out;
  out["summary"] = r.summary.dump();
  out["rate_fit_log10_per_unit"] = r.rate.found ? py::object(py::float_(r.rate.rate_log10)) : py::object(py::none());
  out["rate_dispersion_ln_per_unit"] = r.rate_dispersion_ln;
  out["onset"] = r.onset;
  return out;
}

py::dict py_dem(const py::object& config, const py::dict& d, py::object progress) {
  // A path, or the TOML text of a config given as a dict (the Python layer writes it).
  std::optional<dem::DemConfig> parsed;
  pipeline::DemOptions o = mapping(kDemNames, [&] {
    pipeline::DemOptions o;
    o.output = output_of(d);
    get(d, "resume", o.resume);
    get(d, "threads", o.threads);
    get(d, "max_steps", o.max_steps);
    std::string text;
    if (get(d, "config_text", text)) parsed = dem::parse_dem_config(text, "config dict");
    else o.config = py::str(config).cast<std::string>();
    return o;
  });
  const pipeline::JobContext ctx = context_of(d, "dem");
  pipeline::DemResult r = run_job(kDemNames, std::move(progress), true, [&] {
    if (parsed) {
      std::string err;
      if (!o.IsValid(&err)) throw InputError(err);
      return pipeline::run_dem(*parsed, o, ctx);
    }
    return pipeline::run_dem(o, ctx);
  });
  py::dict out;
  out["finished"] = r.finished;
  out["step"] = r.step;
  out["time_s"] = r.time_s;
  out["summary"] = r.summary.is_null() ? std::string("null") : r.summary.dump();
  return out;
}

py::dict py_sweep(const std::string& simulator, const std::string& config, const py::dict& d, py::object progress) {
  pipeline::SweepOptions o = mapping(kSweepNames, [&] {
    pipeline::SweepOptions o;
    o.simulator = pipeline::sweep_simulator_from_string(simulator);
    o.config = config;
    o.output = output_of(d);
    const std::string shard = get_str(d, "shard", "0/1");
    std::istringstream is(shard);
    char slash = 0;
    if (!(is >> o.shard_index >> slash >> o.shard_count) || slash != '/' || !is.eof())
      throw InputError("{shard} must be I/N with 0 <= I < N (got '" + shard + "')");
    get(d, "max_points", o.max_points);
    get(d, "point_max_steps", o.point_max_steps);
    get(d, "merge_only", o.merge_only);
    get(d, "threads", o.threads);
    o.points_from = get_str(d, "points_from", "");
    return o;
  });
  const pipeline::JobContext ctx = context_of(d, "sweep");
  pipeline::SweepResult r =
      run_job(kSweepNames, std::move(progress), true, [&] { return pipeline::run_sweep(o, ctx); });
  py::dict out;
  out["points"] = r.points;
  out["points_done"] = r.points_done;
  out["computed"] = r.computed;
  out["skipped"] = r.skipped;
  out["rank"] = r.rank;
  out["ranks"] = r.ranks;
  out["merged"] = r.merged;
  out["summary"] = r.summary.is_null() ? std::string("null") : r.summary.dump();
  return out;
}

py::dict py_compare(const std::vector<std::pair<std::string, std::string>>& measured,
                 const std::vector<std::string>& maps, const py::dict& d, py::object progress) {
  pipeline::CompareOptions o = mapping(kCompareNames, [&] {
    pipeline::CompareOptions o;
    for (const auto& [label, path] : measured) o.measured.push_back({label, path});
    for (const auto& m : maps) o.maps.emplace_back(m);
    o.output = output_of(d);
    get(d, "exponent_n", o.conventions.exponent_n);
    double ts = 0;
    if (get(d, "turing_time_scale_s", ts) && ts != 0) o.conventions.turing_time_scale_s = ts;
    get(d, "time_scale_source", o.time_scale_source);
    get(d, "z", o.conventions.z);
    std::vector<std::string> calibrate_on;
    get(d, "calibrate_on", calibrate_on);
    for (const std::string& c : calibrate_on) o.calibrate_on.emplace_back(c);
    o.correspondence = compare::correspondence_mode_from_string(get_str(d, "calibrate_correspondence", "paper"));
    o.time_scale_from = get_str(d, "turing_time_scale_from", "");
    return o;
  });
  const pipeline::JobContext ctx = context_of(d, "compare");
  pipeline::CompareResult r =
      run_job(kCompareNames, std::move(progress), true, [&] { return pipeline::run_compare(o, ctx); });
  py::dict out;
  out["summary"] = r.summary.dump();
  return out;
}

}  // namespace

PYBIND11_MODULE(_selfcharge, m) {
  m.doc() = "selfcharge's pipeline functions (use the package `selfcharge`, docs/python.md)";
  static py::exception<InputError> input_error(m, "SelfchargeInputError", PyExc_ValueError);
  g_input_error = input_error.ptr();
  py::arg p("progress");
  m.def("analyze", &py_analyze, py::arg("input"), py::arg("options"), p = py::none());
  m.def("fit", &py_fit, py::arg("t"), py::arg("h"), py::arg("h_err"), py::arg("options"), p = py::none());
  m.def("turing", &py_turing, py::arg("options"), p = py::none());
  m.def("dem", &py_dem, py::arg("config"), py::arg("options"), p = py::none());
  m.def("sweep", &py_sweep, py::arg("simulator"), py::arg("config"), py::arg("options"), p = py::none());
  m.def("compare", &py_compare, py::arg("measured"), py::arg("maps"), py::arg("options"), p = py::none());
  m.def("version", [] { return pipeline::version_text(); });
  m.def("_jobs_running", [] { return g_jobs_running.load(); },
        "jobs inside their GIL-free part now (the GIL-release test watches it from another thread)");
  m.def("interrupt", [] { raise_interrupt(SIGINT); },
        "stop the running job as SIGINT would (from another thread; the job raises KeyboardInterrupt)");
}
