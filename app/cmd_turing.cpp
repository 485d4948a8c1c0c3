// `selfcharge turing --out DIR` (docs/contract.md): flags -> TuringOptions ->
// pipeline::run_turing.
#include <sstream>

#include "cli_util.hpp"
#include "command.hpp"
#include "selfcharge/pipeline/turing.hpp"

namespace selfcharge::app {
namespace {

struct TuringArgs {
  pipeline::TuringOptions o;
  OutOptions out;
  std::string z_boundary = "cell";
  std::string solver = "exact";
  std::string map_A = "0:0.001:11";
  std::string map_AmB = "-0.001:0:11";
  double map_t_end = 0;  // 0: --t-end
  std::string dx = "auto";
  std::string scan_A = "auto";
};

const FlagNames kFlags = {
    {"A", "--A"}, {"B", "--B"}, {"Dp", "--Dp"}, {"Dc", "--Dc"}, {"nx", "--nx"}, {"ny", "--ny"},
    {"nz", "--nz"}, {"dx", "--dx"}, {"z_boundary", "--z-boundary"}, {"solver", "--solver"},
    {"dt", "--dt"}, {"allow_unstable", "--allow-unstable"}, {"t_end", "--t-end"}, {"n_out", "--n-out"},
    {"amplitude", "--amplitude"}, {"seed", "--seed"}, {"tolerance_log10", "--fit-tol"},
    {"min_change_log10", "--fit-min-change"}, {"transient.A", "--transient-A"},
    {"transient.B", "--transient-B"}, {"transient.t_end", "--transient-t-end"}, {"map_A", "--map-A"},
    {"map_AmB", "--map-AmB"}, {"map_fit", "--map-fit"},
    {"cells_per_wavelength", "--cells-per-wavelength"}, {"transient_energy_ratio", "--transient-ratio"},
    {"agreement_z", "--agreement-z"}, {"scan_A", "--scan-A"}};

// "lo:hi:n" -> (lo, hi, n).
void parse_range(const std::string& name, const std::string& s, double* lo, double* hi, int* n) {
  std::istringstream is(s);
  char c1 = 0, c2 = 0;
  if (!(is >> *lo >> c1 >> *hi >> c2 >> *n) || c1 != ':' || c2 != ':' || !is.eof())
    throw InputError("{" + name + "} must be LO:HI:N (got '" + s + "')");
}

void run(TuringArgs& a) {
  pipeline::TuringOptions& o = a.o;
  o.output = {a.out.out, a.out.force};
  o.grid.z_boundary = turing::z_boundary_from_string(a.z_boundary);
  o.solver = pipeline::turing_solver_from_string(a.solver);
  if (a.dx == "auto") {
    o.grid.dx = 0;  // resolved from the parameters (TuringOptions::grid)
  } else {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(a.dx, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != a.dx.size() || !(v > 0)) throw InputError("{dx} must be 'auto' or a number > 0 (got '" + a.dx + "')");
    o.grid.dx = v;
  }
  if (a.scan_A == "off") o.scan_n = 0;
  else if (a.scan_A != "auto") parse_range("scan_A", a.scan_A, &o.scan_A_min, &o.scan_A_max, &o.scan_n);
  if (o.map) {
    auto& mo = o.map_options;
    parse_range("map_A", a.map_A, &mo.A_min, &mo.A_max, &mo.n_A);
    parse_range("map_AmB", a.map_AmB, &mo.AmB_min, &mo.AmB_max, &mo.n_AmB);
    mo.run = o.run;
    mo.run.snapshot_times.clear();
    if (a.map_t_end != 0) mo.run.t_end = a.map_t_end;
    mo.seed = o.seed;
  }
  pipeline::run_turing(o, context());
}

const RegisterCommand reg{"turing", 40, [](CLI::App& app) {
  auto a = std::make_shared<TuringArgs>();
  auto& o = a->o;
  auto* sub = app.add_subcommand(
      "turing",
      "linear reaction-diffusion (Turing) model of the paper, Eq. 4: exact spectral solver or the paper's "
      "Euler scheme, growth rate, dispersion relation, non-normal transient, rate map");
  add_out_options(sub, a->out);
  sub->add_option("--A", o.parameters.A, "polarisation growth rate A [1/time] (default: Fig. 5b)")->capture_default_str();
  sub->add_option("--B", o.parameters.B, "neutralisation rate B [1/time] (default: Fig. 5b, A - B = -0.0001)")->capture_default_str();
  sub->add_option("--Dp", o.parameters.Dp, "diffusivity of P [length^2/time]")->capture_default_str();
  sub->add_option("--Dc", o.parameters.Dc, "diffusivity of C [length^2/time]")->capture_default_str();
  sub->add_option("--nx", o.grid.nx, "cells in x (periodic)")->capture_default_str();
  sub->add_option("--ny", o.grid.ny, "cells in y (periodic)")->capture_default_str();
  sub->add_option("--nz", o.grid.nz, "cells in z (no-flux bottom and top)")->capture_default_str();
  sub->add_option("--dx", a->dx,
                  "grid spacing [length] or 'auto': --cells-per-wavelength cells across the fastest-growing "
                  "wavelength (the paper gives none)")->capture_default_str();
  sub->add_option("--cells-per-wavelength", o.cells_per_wavelength, "cells per fastest wavelength with --dx auto")
      ->capture_default_str();
  sub->add_option("--transient-ratio", o.transient_energy_ratio,
                  "the rate fit starts when the decaying modes hold at most this share of mean|C|^2")->capture_default_str();
  sub->add_option("--agreement-z", o.agreement_z,
                  "fitted and dispersion rates agree within this many standard errors")->capture_default_str();
  sub->add_option("--scan-A", a->scan_A,
                  "wavelength against A (wavelength.png): LO:HI:N, 'auto' (0.4 A to 2 A, 7 runs) or 'off'")
      ->capture_default_str();
  sub->add_option("--z-boundary", a->z_boundary,
                  "reading of the paper's 'free' top/bottom: cell (ghost cell mirrors the boundary cell) "
                  "or node (mirror across the boundary node)")->capture_default_str();
  sub->add_option("--solver", a->solver, "exact (FFT/DCT + 2x2 matrix exponentials) or euler (the paper's)")->capture_default_str();
  sub->add_option("--dt", o.euler.dt, "Euler time step (the paper's 0.5)")->capture_default_str();
  sub->add_flag("--allow-unstable", o.euler.allow_unstable, "run Euler beyond its stability limit");
  sub->add_option("--t-end", o.run.t_end, "end time [model time units]")->capture_default_str();
  sub->add_option("--n-out", o.run.n_out, "output intervals of the time series")->capture_default_str();
  sub->add_option("--snapshots", o.run.snapshot_times, "times of P, C snapshots (comma-separated; default: final)")
      ->delimiter(',');
  sub->add_option("--seed", o.seed, "seed of the initial P, C")->capture_default_str();
  sub->add_option("--amplitude", o.amplitude, "initial P, C uniform in [-amplitude, amplitude]")->capture_default_str();
  sub->add_option("--fit-tol", o.rate_fit.tolerance_log10, "linear-region tolerance, RMS decades of log10 mean|C|")->capture_default_str();
  sub->add_option("--fit-min-change", o.rate_fit.min_change_log10,
                  "least change of log10 mean|C| over the fitted region (excludes plateaus)")->capture_default_str();
  sub->add_option("--transient-A", o.transient.A, "A of the diffusion-free transient (Fig. 5a)")->capture_default_str();
  sub->add_option("--transient-B", o.transient.B, "B of the diffusion-free transient (Fig. 5a)")->capture_default_str();
  sub->add_option("--transient-t-end", o.transient.t_end, "end time of the transient")->capture_default_str();
  sub->add_flag("--map", o.map, "also write the rate map over (A, A - B): rate_map.h5, rate_map.png (Fig. 6c)");
  sub->add_option("--map-A", a->map_A, "A axis of the map LO:HI:N")->capture_default_str();
  sub->add_option("--map-AmB", a->map_AmB, "A - B axis of the map LO:HI:N")->capture_default_str();
  sub->add_flag("--map-fit", o.map_options.fit_runs, "also run the exact solver at every map point and fit its rate");
  sub->add_option("--map-t-end", a->map_t_end, "t-end of the map runs (default: --t-end)");
  sub->callback([a] { with_flag_names(kFlags, [&] { run(*a); }); });
}};

}  // namespace
}  // namespace selfcharge::app
