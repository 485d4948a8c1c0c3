#include "selfcharge/turing/solvers.hpp"

#include <fftw3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <sstream>

#include "selfcharge/core/constants.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"
#include "selfcharge/core/progress.hpp"
#include "selfcharge/turing/dispersion.hpp"

namespace selfcharge::turing {

namespace {
bool fail(std::string* error, const std::string& msg) {
  if (error) *error = msg;
  return false;
}
std::string num(double v) {
  std::ostringstream os;
  os.precision(8);
  os << v;
  return os.str();
}
void require_valid(const Parameters& p, const Grid& g) {
  std::string e;
  if (!p.IsValid(&e)) throw InputError(e);
  if (!g.IsValid(&e)) throw InputError(e);
}
void require_fields(const Grid& g, const Fields& f) {
  if (f.P.size() != g.cells() || f.C.size() != g.cells())
    throw InputError("initial fields have " + std::to_string(f.P.size()) + "/" +
                     std::to_string(f.C.size()) + " values, the grid has " +
                     std::to_string(g.cells()) + " cells");
}
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

bool RunOptions::IsValid(std::string* error) const {
  if (!std::isfinite(t_end) || !(t_end > 0))
    return fail(error, "{t_end} must be a finite number > 0 (got " + num(t_end) + ")");
  if (n_out < 1) return fail(error, "{n_out} must be >= 1 (got " + std::to_string(n_out) + ")");
  if (n_out > 10000000) return fail(error, "{n_out} must be <= 1e7 (got " + std::to_string(n_out) + ")");
  for (double t : snapshot_times)
    if (!std::isfinite(t) || t < 0 || t > t_end * (1 + 1e-12))
      return fail(error, "snapshot time " + num(t) + " is outside [0, t_end=" + num(t_end) + "]");
  return true;
}

bool EulerOptions::IsValid(std::string* error) const {
  if (!std::isfinite(dt) || !(dt > 0))
    return fail(error, "{dt} must be a finite number > 0 (got " + num(dt) + ")");
  return true;
}


std::vector<double> output_times(double t_end, int n_out, double dt) {
  std::vector<double> t;
  if (dt == 0) {
    for (int k = 0; k <= n_out; ++k) t.push_back(t_end * k / n_out);
    return t;
  }
  const long long nsteps = std::max(1LL, std::llround(t_end / dt));
  const long long every = std::max(1LL, std::llround(static_cast<double>(nsteps) / n_out));
  for (long long s = 0; s <= nsteps; s += every) t.push_back(static_cast<double>(s) * dt);
  if ((nsteps % every) != 0) t.push_back(static_cast<double>(nsteps) * dt);
  return t;
}

// ---------------------------------------------------------------------------
// Spectral solver
// ---------------------------------------------------------------------------

namespace {
// FFTW's planner is not thread-safe (FFTW manual §5.4); executing plans is.
std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

struct FftwBuffer {
  double* p = nullptr;
  explicit FftwBuffer(std::size_t n) : p(static_cast<double*>(fftw_malloc(sizeof(double) * n))) {
    if (!p) throw RuntimeError("out of memory allocating an FFT buffer of " + std::to_string(n) + " doubles");
  }
  ~FftwBuffer() { fftw_free(p); }
  FftwBuffer(const FftwBuffer&) = delete;
  FftwBuffer& operator=(const FftwBuffer&) = delete;
};
}  // namespace

struct SpectralSolver::Impl {
  Parameters p;
  Grid g;
  std::size_t n = 0;
  double scale = 1;  // 1 / (forward·backward normalisation)
  std::vector<double> P0, C0;   // transformed initial fields
  std::vector<int> mode_class;  // position -> distinct-κ² class
  std::vector<Mat2> class_matrix;
  FftwBuffer in, out;
  fftw_plan fwd = nullptr, bwd = nullptr;
  mutable std::vector<Mat2Value> class_exp;
  mutable std::vector<double> work_p, work_c;

  Impl(const Parameters& pp, const Grid& gg) : p(pp), g(gg), n(gg.cells()), in(n), out(n) {}
  ~Impl() {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    if (fwd) fftw_destroy_plan(fwd);
    if (bwd) fftw_destroy_plan(bwd);
  }
};

SpectralSolver::SpectralSolver(const Parameters& p, const Grid& g, const Fields& initial) {
  require_valid(p, g);
  require_fields(g, initial);
  impl_ = std::make_unique<Impl>(p, g);
  Impl& s = *impl_;
  // x, y: real DFT in halfcomplex order. It is the separable product of 1-D
  // R2HC transforms, whose cos and sin rows at frequency k are both
  // eigenvectors of the periodic second difference with eigenvalue
  // −4 sin²(πk/n); their tensor products with the z eigenvectors are
  // eigenvectors of the 3-D 7-point Laplacian, so every array position is
  // one real mode. z: DCT-II for the cell mirror, DCT-I for the node mirror.
  const bool cell = g.z_boundary == ZBoundary::kCellMirror;
  const int dims[3] = {g.nx, g.ny, g.nz};
  const fftw_r2r_kind fk[3] = {FFTW_R2HC, FFTW_R2HC, cell ? FFTW_REDFT10 : FFTW_REDFT00};
  const fftw_r2r_kind bk[3] = {FFTW_HC2R, FFTW_HC2R, cell ? FFTW_REDFT01 : FFTW_REDFT00};
  {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    // FFTW_ESTIMATE: no timing-dependent plan choice, so runs are repeatable.
    s.fwd = fftw_plan_r2r(3, dims, s.in.p, s.out.p, fk, FFTW_ESTIMATE);
    s.bwd = fftw_plan_r2r(3, dims, s.in.p, s.out.p, bk, FFTW_ESTIMATE);
  }
  if (!s.fwd || !s.bwd) throw RuntimeError("FFTW could not plan the 3-D transform");
  const double zlen = cell ? 2.0 * g.nz : 2.0 * (g.nz - 1);
  s.scale = 1.0 / (static_cast<double>(g.nx) * g.ny * zlen);

  auto forward = [&](const std::vector<double>& u, std::vector<double>& uh) {
    std::copy(u.begin(), u.end(), s.in.p);
    fftw_execute_r2r(s.fwd, s.in.p, s.out.p);
    uh.assign(s.out.p, s.out.p + s.n);
  };
  forward(initial.P, s.P0);
  forward(initial.C, s.C0);

  const int cx = g.nx / 2 + 1, cy = g.ny / 2 + 1;
  s.class_matrix.resize(static_cast<std::size_t>(cx) * cy * g.nz);
  for (int mx = 0; mx < cx; ++mx)
    for (int my = 0; my < cy; ++my)
      for (int mz = 0; mz < g.nz; ++mz)
        s.class_matrix[(static_cast<std::size_t>(mx) * cy + my) * g.nz + mz] =
            mode_matrix(p, kappa2(g, mx, my, mz));
  s.mode_class.resize(s.n);
  for (int ix = 0; ix < g.nx; ++ix)
    for (int iy = 0; iy < g.ny; ++iy)
      for (int iz = 0; iz < g.nz; ++iz) {
        const int mx = std::min(ix, g.nx - ix), my = std::min(iy, g.ny - iy);
        s.mode_class[g.index(ix, iy, iz)] = (mx * cy + my) * g.nz + iz;
      }
  s.class_exp.resize(s.class_matrix.size());
  s.work_p.resize(s.n);
  s.work_c.resize(s.n);
}

SpectralSolver::~SpectralSolver() = default;

void SpectralSolver::at(double t, Fields& f) const {
  if (!std::isfinite(t) || t < 0) throw InputError("solution time must be finite and >= 0 (got " + num(t) + ")");
  const Impl& s = *impl_;
  for (std::size_t k = 0; k < s.class_matrix.size(); ++k) s.class_exp[k] = expm2(s.class_matrix[k], t);
  for (std::size_t i = 0; i < s.n; ++i) {
    const Mat2Value& e = s.class_exp[static_cast<std::size_t>(s.mode_class[i])];
    s.work_p[i] = e.a * s.P0[i] + e.b * s.C0[i];
    s.work_c[i] = e.c * s.P0[i] + e.d * s.C0[i];
  }
  f.P.resize(s.n);
  f.C.resize(s.n);
  auto backward = [&](const std::vector<double>& uh, std::vector<double>& u) {
    std::copy(uh.begin(), uh.end(), s.in.p);
    fftw_execute_r2r(s.bwd, s.in.p, s.out.p);
    for (std::size_t i = 0; i < s.n; ++i) u[i] = s.out.p[i] * s.scale;
  };
  backward(s.work_p, f.P);
  backward(s.work_c, f.C);
}

Fields SpectralSolver::at(double t) const {
  Fields f;
  at(t, f);
  return f;
}

namespace {
void record(const Parameters& p, const Grid& g, double t, const Fields& f, Series& s) {
  s.t.push_back(t);
  s.mean_abs_P.push_back(mean_abs(f.P));
  s.mean_abs_C.push_back(mean_abs(f.C));
  s.conserved.push_back(conserved_mean(p, g, f));
}
}  // namespace

RunResult run_exact(const Parameters& p, const Grid& g, const Fields& initial,
                    const std::vector<double>& times, const RunOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < times.size(); ++i)
    if (!std::isfinite(times[i]) || times[i] < 0 || (i && times[i] < times[i - 1]))
      throw InputError("output times must be finite, >= 0 and ascending");
  RunResult r;
  r.solver = "exact";
  r.dt_limit = euler_dt_limit(p, g);
  SpectralSolver solver(p, g, initial);
  Progress prog("turing exact", times.size(), "outputs", opt.quiet);
  Fields f;
  for (std::size_t i = 0; i < times.size(); ++i) {
    solver.at(times[i], f);
    record(p, g, times[i], f, r.series);
    prog.update(i + 1);
  }
  std::vector<double> snaps = opt.snapshot_times;
  if (snaps.empty() && !times.empty()) snaps.push_back(times.back());
  for (double ts : snaps) r.snapshots.push_back({ts, solver.at(ts)});
  prog.finish();
  r.wall_s = seconds_since(t0);
  return r;
}

RunResult run_exact(const Parameters& p, const Grid& g, const Fields& initial,
                    const RunOptions& opt) {
  std::string e;
  if (!opt.IsValid(&e)) throw InputError(e);
  return run_exact(p, g, initial, output_times(opt.t_end, opt.n_out, 0), opt);
}

// ---------------------------------------------------------------------------
// Euler
// ---------------------------------------------------------------------------

void euler_step(const Parameters& p, const Grid& g, double dt, const Fields& in, Fields& out) {
  const int nx = g.nx, ny = g.ny, nz = g.nz;
  const double inv_dx2 = 1.0 / (g.dx * g.dx);
  const double dp = dt * p.Dp * inv_dx2, dc = dt * p.Dc * inv_dx2;
  const double ra = dt * p.A, rb = dt * p.B;
  const bool cell = g.z_boundary == ZBoundary::kCellMirror;
  out.P.resize(in.P.size());
  out.C.resize(in.C.size());
  // Ghost z neighbours of the first and last layer (model.hpp, ZBoundary).
  const int below0 = cell ? 0 : std::min(1, nz - 1);
  const int above_last = cell ? nz - 1 : std::max(nz - 2, 0);
  const double* __restrict P = in.P.data();
  const double* __restrict C = in.C.data();
  for (int ix = 0; ix < nx; ++ix) {
    const int xm = ix == 0 ? nx - 1 : ix - 1, xp = ix == nx - 1 ? 0 : ix + 1;
    for (int iy = 0; iy < ny; ++iy) {
      const int ym = iy == 0 ? ny - 1 : iy - 1, yp = iy == ny - 1 ? 0 : iy + 1;
      const std::size_t c0 = g.index(ix, iy, 0);
      // Columns of the cell and of its four horizontal neighbours (z contiguous).
      const double* __restrict p0 = P + c0;
      const double* __restrict c0p = C + c0;
      const double* __restrict pxm = P + g.index(xm, iy, 0);
      const double* __restrict pxp = P + g.index(xp, iy, 0);
      const double* __restrict pym = P + g.index(ix, ym, 0);
      const double* __restrict pyp = P + g.index(ix, yp, 0);
      const double* __restrict cxm = C + g.index(xm, iy, 0);
      const double* __restrict cxp = C + g.index(xp, iy, 0);
      const double* __restrict cym = C + g.index(ix, ym, 0);
      const double* __restrict cyp = C + g.index(ix, yp, 0);
      double* __restrict Pn = out.P.data() + c0;
      double* __restrict Cn = out.C.data() + c0;
      // Explicit Euler of Eq. (4): u + dt (D ∇²_h u + reaction), the 7-point
      // ∇²_h u = Σ_neighbours (u_nb − u) / dx²; zm, zp are the z neighbours
      // (ghosts at the ends, model.hpp ZBoundary).
      auto update = [&](int iz, int zm, int zp) {
        const double pc = p0[iz], cc = c0p[iz];
        const double lp = pxm[iz] + pxp[iz] + pym[iz] + pyp[iz] + p0[zm] + p0[zp] - 6.0 * pc;
        const double lc = cxm[iz] + cxp[iz] + cym[iz] + cyp[iz] + c0p[zm] + c0p[zp] - 6.0 * cc;
        const double sum = pc + cc;
        Pn[iz] = pc + dp * lp + ra * sum;
        Cn[iz] = cc + dc * lc - rb * sum;
      };
      if (nz == 1) {
        update(0, 0, 0);
        continue;
      }
      update(0, below0, 1);
      for (int iz = 1; iz < nz - 1; ++iz) {
        const double pc = p0[iz], cc = c0p[iz];
        const double lp = pxm[iz] + pxp[iz] + pym[iz] + pyp[iz] + p0[iz - 1] + p0[iz + 1] - 6.0 * pc;
        const double lc = cxm[iz] + cxp[iz] + cym[iz] + cyp[iz] + c0p[iz - 1] + c0p[iz + 1] - 6.0 * cc;
        const double sum = pc + cc;
        Pn[iz] = pc + dp * lp + ra * sum;
        Cn[iz] = cc + dc * lc - rb * sum;
      }
      update(nz - 1, nz - 2, above_last);
    }
  }
}

void check_euler_step(const Parameters& p, const Grid& g, const EulerOptions& eo) {
  std::string e;
  if (!eo.IsValid(&e)) throw InputError(e);
  const double limit = euler_dt_limit(p, g);
  if (eo.dt > limit && !eo.allow_unstable)
    throw InputError("{dt} " + num(eo.dt) + " exceeds the explicit-Euler stability limit " + num(limit) +
                     " of these parameters (reaction and diffusion together: the largest dt with "
                     "|1 + dt*lambda| <= 1 for every decaying mode); use a smaller {dt}, "
                     "{solver} exact, or {allow_unstable}");
}

RunResult run_euler(const Parameters& p, const Grid& g, const Fields& initial,
                    const EulerOptions& eo, const RunOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  require_valid(p, g);
  require_fields(g, initial);
  std::string e;
  if (!eo.IsValid(&e)) throw InputError(e);
  if (!opt.IsValid(&e)) throw InputError(e);
  RunResult r;
  r.solver = "euler";
  r.dt = eo.dt;
  r.dt_limit = euler_dt_limit(p, g);
  r.euler_stable = eo.dt <= r.dt_limit;
  check_euler_step(p, g, eo);
  const double steps_d = std::round(opt.t_end / eo.dt);
  if (steps_d > 1e11)
    throw InputError("{t_end} / {dt} = " + num(steps_d) + " Euler steps is too many (limit 1e11); use {solver} exact");
  const long long nsteps = std::max(1LL, static_cast<long long>(steps_d));
  const long long every = std::max(1LL, std::llround(static_cast<double>(nsteps) / opt.n_out));

  // Snapshot steps: nearest step to each requested time (final step by default).
  std::vector<long long> snap_steps;
  for (double ts : opt.snapshot_times) snap_steps.push_back(std::min(nsteps, std::llround(ts / eo.dt)));
  if (snap_steps.empty()) snap_steps.push_back(nsteps);

  Fields cur = initial, next;
  Progress prog("turing euler", static_cast<std::uint64_t>(nsteps), "steps", opt.quiet);
  auto observe = [&](long long step) {
    const double t = static_cast<double>(step) * eo.dt;
    if (step % every == 0 || step == nsteps) {
      record(p, g, t, cur, r.series);
      if (!std::isfinite(r.series.mean_abs_C.back()) || !std::isfinite(r.series.mean_abs_P.back())) {
        for (auto* v : {&r.series.t, &r.series.mean_abs_P, &r.series.mean_abs_C, &r.series.conserved})
          v->pop_back();
        r.diverged = true;
        return;
      }
    }
    for (long long ss : snap_steps)
      if (ss == step) r.snapshots.push_back({t, cur});
  };
  observe(0);
  for (long long step = 1; step <= nsteps && !r.diverged; ++step) {
    euler_step(p, g, eo.dt, cur, next);
    std::swap(cur, next);
    r.steps = static_cast<std::uint64_t>(step);
    observe(step);
    if ((step & 1023) == 0) prog.update(static_cast<std::uint64_t>(step));
  }
  prog.update(r.steps);
  prog.finish();
  r.wall_s = seconds_since(t0);
  return r;
}

}  // namespace selfcharge::turing
