#pragma once
// Two solvers of the same discretised system (model.hpp):
//
//  * Euler: the paper's explicit finite differences, u ← u + dt (L u + R u),
//    7-point Laplacian, periodic x/y, the chosen no-flux rule in z.
//  * Exact: the real FFT (halfcomplex R2HC) in x and y and the DCT that
//    matches the z rule turn that same matrix into independent 2 × 2 systems
//    (dispersion.hpp); their exponential (expm2) gives the solution of the
//    semi-discrete ODE at any t with no time step. The dense-expm test in
//    tests/turing proves both solvers discretise the identical operator.
//
// Both are single-threaded with a fixed summation order: results do not
// depend on the machine's thread count.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "selfcharge/turing/model.hpp"

namespace selfcharge::turing {

struct Series {
  std::vector<double> t;           // model time units
  std::vector<double> mean_abs_P;  // (1/N) Σ |P_i|
  std::vector<double> mean_abs_C;  // (1/N) Σ |C_i|, the paper's C̄ (Fig. 6)
  std::vector<double> conserved;   // mean of B·P + A·C (constant in exact arithmetic)
};

struct Snapshot {
  double t = 0;
  Fields fields;
};

struct RunOptions {
  // End of the run, model time units. Default 1e5: the fastest mode of the
  // default (Fig. 5b) parameters grows by ~6 decades by then.
  double t_end = 1e5;
  // Number of output intervals of the time series (n_out + 1 points).
  int n_out = 200;
  // Times of P, C snapshots; empty means the final time only. Euler takes
  // the nearest step.
  std::vector<double> snapshot_times;
  bool quiet = false;  // no Progress lines on stderr

  bool IsValid(std::string* error) const;
};

struct EulerOptions {
  double dt = 0.5;  // the paper's time step
  // Run even when dt exceeds euler_dt_limit() (the paper's own dt does, for
  // B − A > 4); otherwise that is an InputError naming the limit.
  bool allow_unstable = false;
  bool IsValid(std::string* error) const;
};

struct RunResult {
  std::string solver;  // "exact" or "euler"
  Series series;
  std::vector<Snapshot> snapshots;
  double dt = 0;           // Euler step (0 for exact)
  std::uint64_t steps = 0;  // Euler steps taken
  double dt_limit = 0;     // euler_dt_limit() of the parameters
  bool euler_stable = true;
  // Euler only: the solution stopped being finite (beyond the limit with
  // allow_unstable); the series ends at the last finite output.
  bool diverged = false;
  double wall_s = 0;
};

// Output times of an Euler run with step dt: multiples of the step, about
// t_end/n_out apart, ending exactly at the last step round(t_end/dt)·dt.
// With dt = 0: k·t_end/n_out, k = 0..n_out.
std::vector<double> output_times(double t_end, int n_out, double dt);

// The exact solution operator for one initial condition. Construction costs
// two 3-D transforms; at(t) one 2 × 2 exponential per distinct κ² and two
// inverse transforms. at() uses the instance's scratch buffers: one instance
// per thread.
class SpectralSolver {
 public:
  SpectralSolver(const Parameters& p, const Grid& g, const Fields& initial);
  ~SpectralSolver();
  SpectralSolver(const SpectralSolver&) = delete;
  SpectralSolver& operator=(const SpectralSolver&) = delete;
  // Solution at t ≥ 0.
  void at(double t, Fields& out) const;
  Fields at(double t) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Exact solver at `times` (ascending, ≥ 0); snapshots at opt.snapshot_times
// (opt.t_end and opt.n_out are not used: times decide).
RunResult run_exact(const Parameters& p, const Grid& g, const Fields& initial,
                    const std::vector<double>& times, const RunOptions& opt);
// Convenience: times = output_times(opt.t_end, opt.n_out, 0).
RunResult run_exact(const Parameters& p, const Grid& g, const Fields& initial,
                    const RunOptions& opt);

// Throws InputError naming the stability limit when eo.dt exceeds
// euler_dt_limit(p, g) and !eo.allow_unstable (also on an invalid dt).
void check_euler_step(const Parameters& p, const Grid& g, const EulerOptions& eo);

// The paper's Euler scheme. Throws InputError when dt > dt_limit and
// !allow_unstable, with the limit in the message.
RunResult run_euler(const Parameters& p, const Grid& g, const Fields& initial,
                    const EulerOptions& eo, const RunOptions& opt);

// One explicit Euler step out = in + dt (L in + R in) (tests extract the
// operator from it). `in` and `out` must be different objects.
void euler_step(const Parameters& p, const Grid& g, double dt, const Fields& in, Fields& out);

}  // namespace selfcharge::turing
