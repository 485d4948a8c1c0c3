// Variable projection with one nonlinear parameter; see varpro.hpp for the method.
#include "selfcharge/fit/varpro.hpp"

#include <ceres/ceres.h>
#include <ceres/tiny_solver.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "selfcharge/core/error.hpp"

namespace selfcharge::fit {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

void ExpDecayBasis::Basis(std::span<const double> x, double theta, double* phi,
                          double* dphi) const {
  const std::size_t n = x.size();
  // Uniformly spaced x (the usual case: one superposition every window):
  // e^{−θx_i} = e^{−θx_0} r^i with r = e^{−θΔ}, two exp calls instead of n.
  // The product accumulates ≤ n ulps of relative error, far below what the
  // search and the covariance resolve; the check costs n subtractions.
  bool uniform = n >= 3;
  const double dx = n >= 2 ? (x[n - 1] - x[0]) / static_cast<double>(n - 1) : 0.0;
  const double tol = 1e-12 * (std::fabs(x[0]) + std::fabs(x[n - 1]));
  for (std::size_t i = 1; uniform && i < n; ++i)
    uniform = std::fabs(x[i] - (x[0] + dx * static_cast<double>(i))) <= tol;
  if (uniform) {
    const double r = std::exp(-theta * dx);
    double e = std::exp(-theta * x[0]);
    for (std::size_t i = 0; i < n; ++i, e *= r) {
      phi[i] = 1.0;
      phi[n + i] = e;
      if (dphi) {
        dphi[i] = 0.0;
        dphi[n + i] = -x[i] * e;
      }
    }
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double e = std::exp(-theta * x[i]);
    phi[i] = 1.0;
    phi[n + i] = e;
    if (dphi) {
      dphi[i] = 0.0;
      dphi[n + i] = -x[i] * e;
    }
  }
}

void ExpRiseBasis::Basis(std::span<const double> x, double theta, double* phi,
                         double* dphi) const {
  for (std::size_t i = 0; i < x.size(); ++i) {
    // 1 − e^{−θx} as −expm1(−θx): no cancellation for small θx.
    phi[i] = -std::expm1(-theta * x[i]);
    if (dphi) dphi[i] = x[i] * std::exp(-theta * x[i]);
  }
}

const char* to_string(Loss loss) {
  switch (loss) {
    case Loss::kSquared: return "squared";
    case Loss::kHuber: return "huber";
    case Loss::kCauchy: return "cauchy";
  }
  return "?";
}

const char* to_string(Polish polish) {
  switch (polish) {
    case Polish::kCeres: return "ceres";
    case Polish::kGaussNewton: return "gauss-newton";
    case Polish::kTinySolver: return "tiny-solver";
  }
  return "?";
}

bool LossOptions::IsValid(std::string* error) const {
  if (kind != Loss::kSquared && !(std::isfinite(scale) && scale > 0)) {
    if (error) *error = "loss scale must be finite and > 0";
    return false;
  }
  return true;
}

bool SeparableFitOptions::IsValid(std::string* error) const {
  if (!(theta_grid_min > 0 && theta_grid_max > theta_grid_min && std::isfinite(theta_grid_max))) {
    if (error) *error = "theta grid must satisfy 0 < min < max < inf";
    return false;
  }
  if (grid_points_per_decade < 1) {
    if (error) *error = "grid_points_per_decade must be >= 1";
    return false;
  }
  if (!(brent_tolerance > 0 && brent_tolerance < 0.1)) {
    if (error) *error = "brent_tolerance must be in (0, 0.1)";
    return false;
  }
  if (max_iterations < 1) {
    if (error) *error = "max_iterations must be >= 1";
    return false;
  }
  if (theta_start && !std::isfinite(*theta_start)) {
    if (error) *error = "theta_start must be finite";
    return false;
  }
  return loss.IsValid(error);
}

namespace {

// ρ(s) and ρ'(s) of the loss (Ceres' convention, s = r²).
inline void loss_eval(const LossOptions& l, double s, double* rho, double* drho) {
  switch (l.kind) {
    case Loss::kSquared:
      *rho = s;
      *drho = 1.0;
      return;
    case Loss::kHuber: {
      const double b = l.scale * l.scale;
      if (s <= b) {
        *rho = s;
        *drho = 1.0;
      } else {
        const double r = std::sqrt(s);
        *rho = 2.0 * l.scale * r - b;
        *drho = l.scale / r;
      }
      return;
    }
    case Loss::kCauchy: {
      const double b = l.scale * l.scale;
      *rho = b * std::log1p(s / b);
      *drho = 1.0 / (1.0 + s / b);
      return;
    }
  }
}

// Workspace for the projected objective: the basis, the weighted design and a
// small Gram–Schmidt solve. K is 1–3 in practice, so classical Gram–Schmidt
// applied twice ("twice is enough", Giraud et al., Numer. Math. 101, 87 (2005))
// is as accurate as Householder QR here and several times faster than a
// general dynamic QR for a 30 × 2 matrix.
struct Workspace {
  const SeparableModel& model;
  std::span<const double> x, y, w;
  LossOptions loss;
  int n, K;
  std::vector<double> phi, dphi, a, q, r, c, u, rhs, resid, qtb;
  std::vector<char> keep;
  bool constant_first;
  bool sums_ready = false;
  double so0 = 0, my0 = 0, syy0 = 0;  // Σω, ȳ, Σω(y − ȳ)² (fixed data sums)
  int evaluations = 0;
  // Fused search path: φ = {1, e^{−θx}} on uniformly spaced x (checked once here).
  bool fused = false;
  double fused_dx = 0;
  std::vector<double> fused_ow, fused_oyc;
  double fused_sdy0 = 0;

  Workspace(const SeparableModel& m, std::span<const double> xx, std::span<const double> yy,
            std::span<const double> ww, const LossOptions& l)
      : model(m), x(xx), y(yy), w(ww), loss(l), n(static_cast<int>(xx.size())),
        K(m.num_linear()), phi(std::size_t(n) * K), dphi(std::size_t(n) * K),
        a(std::size_t(n) * K), q(std::size_t(n) * K), r(std::size_t(K) * K), c(K), u(n),
        rhs(n), resid(n), qtb(K), keep(K), constant_first(m.first_basis_is_constant()) {
    if (dynamic_cast<const ExpDecayBasis*>(&m) != nullptr && n >= 3) {
      fused_dx = (x[n - 1] - x[0]) / (n - 1);
      const double tol = 1e-12 * (std::fabs(x[0]) + std::fabs(x[n - 1]));
      fused = true;
      for (int i = 1; fused && i < n; ++i)
        fused = std::fabs(x[i] - (x[0] + fused_dx * i)) <= tol;
    }
  }

  double weight(int i) const { return w.empty() ? 1.0 : w[i]; }

  // Least squares min ||sqrt(u)·(wy − wΦ c)|| for the current phi; fills c and
  // resid (= wy − wΦc, unscaled by u). Columns that are numerically dependent
  // on earlier ones get c = 0 (a basic solution; the projection is unchanged).
  void solve_linear(bool use_u) {
    if (K == 1) return solve_one_column(use_u);
    if (K == 2 && constant_first) return solve_intercept_and_column(use_u);
    solve_gram_schmidt(use_u);
  }

  // ω_i = u_i w_i²: the weight of point i in the linear problem.
  double omega(int i, bool use_u) const {
    const double wi = weight(i);
    return (use_u ? u[i] : 1.0) * wi * wi;
  }

  // K = 1: c = Σω φ y / Σ ω φ² (one column, closed form).
  void solve_one_column(bool use_u) {
    double sab = 0, saa = 0;
    for (int i = 0; i < n; ++i) {
      const double o = omega(i, use_u);
      sab += o * phi[i] * y[i];
      saa += o * phi[i] * phi[i];
    }
    c[0] = saa > 0 ? sab / saa : 0.0;
    for (int i = 0; i < n; ++i) resid[i] = weight(i) * (y[i] - c[0] * phi[i]);
  }

  // K = 2 with φ_0 ≡ 1: the intercept is eliminated by (weighted) centring,
  // c_1 = Σω(φ−φ̄)(y−ȳ) / Σω(φ−φ̄)², c_0 = ȳ − c_1 φ̄. The deviations are
  // formed explicitly (two passes), so the φ_1 → const limit (a → 0) loses no
  // more than the data themselves resolve; below 1e-13 of φ's scale the
  // column counts as dependent and c_1 = 0, as in the general path.
  void solve_intercept_and_column(bool use_u) {
    const std::size_t N = std::size_t(n);
    const double* e = &phi[N];
    double so = 0, se = 0, sy = 0, see0 = 0;
    for (int i = 0; i < n; ++i) {
      const double o = omega(i, use_u);
      so += o;
      se += o * e[i];
      sy += o * y[i];
      see0 += o * e[i] * e[i];
    }
    const double me = se / so, my = sy / so;
    double see = 0, sey = 0;
    for (int i = 0; i < n; ++i) {
      const double o = omega(i, use_u), de = e[i] - me;
      see += o * de * de;
      sey += o * de * (y[i] - my);
    }
    c[1] = see > 1e-26 * see0 && see > 0 ? sey / see : 0.0;
    c[0] = my - c[1] * me;
    for (int i = 0; i < n; ++i) resid[i] = weight(i) * (y[i] - c[0] - c[1] * e[i]);
  }

  // Σω, ȳ and Σω(y − ȳ)² of the data (squared-loss weights), computed once:
  // they do not depend on θ, and both fast paths of the search use them.
  void data_sums() {
    if (sums_ready) return;
    so0 = 0;
    double sy = 0;
    for (int i = 0; i < n; ++i) {
      const double o = omega(i, false);
      so0 += o;
      sy += o * y[i];
    }
    my0 = sy / so0;
    syy0 = 0;
    for (int i = 0; i < n; ++i) syy0 += omega(i, false) * (y[i] - my0) * (y[i] - my0);
    sums_ready = true;
  }

  // The search's fast path (squared loss, φ = {1, φ_1}): RSS = S_yy − S_ey²/S_ee
  // from centred sums, without forming residuals; S_yy and ȳ are fixed for
  // the data and computed once. The subtraction costs digits only where the
  // fit is extremely good (RSS/S_yy = 1 − r²), ~1e-12 relative at r² = 0.9999,
  // ample for bracketing and Brent; the polish evaluates residuals directly.
  double intercept_rss() {
    data_sums();
    const double* e = &phi[std::size_t(n)];
    double se = 0, see0 = 0;
    if (w.empty()) {
      for (int i = 0; i < n; ++i) {
        se += e[i];
        see0 += e[i] * e[i];
      }
    } else {
      for (int i = 0; i < n; ++i) {
        const double o = w[i] * w[i];
        se += o * e[i];
        see0 += o * e[i] * e[i];
      }
    }
    const double me = se / so0;
    double see = 0, sey = 0;
    if (w.empty()) {
      for (int i = 0; i < n; ++i) {
        const double de = e[i] - me;
        see += de * de;
        sey += de * (y[i] - my0);
      }
    } else {
      for (int i = 0; i < n; ++i) {
        const double o = w[i] * w[i], de = e[i] - me;
        see += o * de * de;
        sey += o * de * (y[i] - my0);
      }
    }
    const bool dependent = !(see > 1e-26 * see0 && see > 0);
    c[1] = dependent ? 0.0 : sey / see;
    c[0] = my0 - c[1] * me;
    return std::max(0.0, syy0 - (dependent ? 0.0 : c[1] * sey));
  }

  // intercept_rss() for ExpDecayBasis on uniform x in one pass without
  // storing φ: e_i = e_0 r^i, and the centring uses the deviations
  // d_i = e_i − e_0, whose sums Σd² − (Σd)²/Σω lose at most a factor 4 (the
  // ratio mean²/variance of a ramp), not the digits e_i − ē would lose to
  // e_i ≈ 1 at small θ: the same accuracy as the two-pass form at half the
  // work (the search is most of the fit's time, bench/fit).
  double fused_rss(double theta) {
    data_sums();
    if (fused_ow.empty()) {
      // Per-point ω and ω(y − ȳ), fixed for the data.
      fused_ow.resize(std::size_t(n));
      fused_oyc.resize(std::size_t(n));
      fused_sdy0 = 0;
      for (int i = 0; i < n; ++i) {
        fused_ow[std::size_t(i)] = omega(i, false);
        fused_oyc[std::size_t(i)] = fused_ow[std::size_t(i)] * (y[i] - my0);
        fused_sdy0 += fused_oyc[std::size_t(i)];
      }
    }
    const double ratio = std::exp(-theta * fused_dx), e0 = std::exp(-theta * x[0]);
    // Two interleaved chains (even and odd i, step ratio²): the running
    // product and the sums are latency-bound, two chains halve that.
    const double r2 = ratio * ratio;
    double ea = e0, eb = e0 * ratio;
    double sd[2] = {0, 0}, sdd[2] = {0, 0}, sdy[2] = {0, 0}, see0[2] = {0, 0};
    auto add = [&](int k, std::size_t i, double e) {
      const double o = fused_ow[i], d = e - e0;
      sd[k] += o * d;
      sdd[k] += o * d * d;
      sdy[k] += fused_oyc[i] * d;
      see0[k] += o * e * e;
    };
    std::size_t i = 0;
    const std::size_t N = std::size_t(n);
    for (; i + 1 < N; i += 2, ea *= r2, eb *= r2) {
      add(0, i, ea);
      add(1, i + 1, eb);
    }
    if (i < N) add(0, i, ea);
    const double sdt = sd[0] + sd[1], md = sdt / so0;
    const double see = (sdd[0] + sdd[1]) - sdt * md, sey = (sdy[0] + sdy[1]) - md * fused_sdy0;
    const bool dependent = !(see > 1e-26 * (see0[0] + see0[1]) && see > 0);
    c[1] = dependent ? 0.0 : sey / see;
    c[0] = my0 - c[1] * (e0 + md);
    return std::max(0.0, syy0 - (dependent ? 0.0 : c[1] * sey));
  }

  void solve_gram_schmidt(bool use_u) {
    const std::size_t N = std::size_t(n);
    for (int k = 0; k < K; ++k)
      for (int i = 0; i < n; ++i) {
        const double s = use_u ? std::sqrt(u[i]) : 1.0;
        a[k * N + i] = s * weight(i) * phi[k * N + i];
      }
    for (int i = 0; i < n; ++i) rhs[i] = (use_u ? std::sqrt(u[i]) : 1.0) * weight(i) * y[i];
    std::fill(r.begin(), r.end(), 0.0);
    std::fill(keep.begin(), keep.end(), char{1});
    for (int k = 0; k < K; ++k) {
      double* qk = &q[k * N];
      const double* ak = &a[k * N];
      double norm0 = 0;
      for (int i = 0; i < n; ++i) {
        qk[i] = ak[i];
        norm0 += ak[i] * ak[i];
      }
      norm0 = std::sqrt(norm0);
      for (int pass = 0; pass < 2; ++pass)
        for (int j = 0; j < k; ++j) {
          if (!keep[j]) continue;
          const double* qj = &q[j * N];
          double d = 0;
          for (int i = 0; i < n; ++i) d += qj[i] * qk[i];
          for (int i = 0; i < n; ++i) qk[i] -= d * qj[i];
          r[j * K + k] += d;
        }
      double nk = 0;
      for (int i = 0; i < n; ++i) nk += qk[i] * qk[i];
      nk = std::sqrt(nk);
      if (!(nk > 1e-13 * norm0) || norm0 == 0) {
        keep[k] = 0;
        r[k * K + k] = 0;
        continue;
      }
      for (int i = 0; i < n; ++i) qk[i] /= nk;
      r[k * K + k] = nk;
    }
    // c = R^{-1} Qᵀ rhs (dropped columns: c = 0, their R entries ignored).
    for (int k = 0; k < K; ++k) {
      qtb[k] = 0;
      if (!keep[k]) continue;
      double d = 0;
      for (int i = 0; i < n; ++i) d += q[k * N + i] * rhs[i];
      qtb[k] = d;
    }
    for (int k = K - 1; k >= 0; --k) {
      if (!keep[k]) {
        c[k] = 0;
        continue;
      }
      double s = qtb[k];
      for (int j = k + 1; j < K; ++j)
        if (keep[j]) s -= r[k * K + j] * c[j];
      c[k] = s / r[k * K + k];
    }
    for (int i = 0; i < n; ++i) {
      double m = 0;
      for (int k = 0; k < K; ++k) m += phi[k * N + i] * c[k];
      resid[i] = weight(i) * (y[i] - m);
    }
  }

  double objective_from_resid() {
    double f = 0, rho = 0, drho = 0;
    for (int i = 0; i < n; ++i) {
      loss_eval(loss, resid[i] * resid[i], &rho, &drho);
      f += rho;
    }
    return f;
  }

  // f(θ) of varpro.hpp.
  double objective(double theta) {
    ++evaluations;
    if (!std::isfinite(theta)) return std::numeric_limits<double>::infinity();
    if (fused && loss.kind == Loss::kSquared) {
      const double f = fused_rss(theta);
      return std::isfinite(f) ? f : std::numeric_limits<double>::infinity();
    }
    model.Basis(x, theta, phi.data(), nullptr);
    if (loss.kind == Loss::kSquared && K == 2 && constant_first) {
      const double f = intercept_rss();
      return std::isfinite(f) ? f : std::numeric_limits<double>::infinity();
    }
    solve_linear(false);
    double f = objective_from_resid();
    if (loss.kind == Loss::kSquared) return std::isfinite(f) ? f : std::numeric_limits<double>::infinity();
    // IRLS (Holland & Welsch, Commun. Stat. A6, 813 (1977)): weights ρ'(r²);
    // each step does not increase Σρ for these concave-in-s losses.
    for (int it = 0; it < 30; ++it) {
      double rho = 0, drho = 0;
      for (int i = 0; i < n; ++i) {
        loss_eval(loss, resid[i] * resid[i], &rho, &drho);
        u[i] = drho;
      }
      solve_linear(true);
      const double fn = objective_from_resid();
      const bool done = std::fabs(f - fn) <= 1e-13 * std::fmax(f, 1e-300);
      f = fn;
      if (done) break;
    }
    return std::isfinite(f) ? f : std::numeric_limits<double>::infinity();
  }
};

// Brent's localmin on [lo, hi] (Brent 1973, ch. 5; NR3 §10.3). Returns the
// abscissa; fx receives f there.
template <class F>
double brent_minimize(F&& f, double lo, double hi, double tol, double* fx_out) {
  constexpr double kGold = 0.3819660112501051;
  double a = lo, b = hi;
  double x = a + kGold * (b - a), w = x, v = x;
  double fx = f(x), fw = fx, fv = fx;
  double d = 0, e = 0;
  for (int it = 0; it < 100; ++it) {
    const double xm = 0.5 * (a + b);
    const double tol1 = tol * std::fabs(x) + 1e-12, tol2 = 2 * tol1;
    if (std::fabs(x - xm) <= tol2 - 0.5 * (b - a)) break;
    bool golden = true;
    if (std::fabs(e) > tol1) {
      double r = (x - w) * (fx - fv);
      double q = (x - v) * (fx - fw);
      double p = (x - v) * q - (x - w) * r;
      q = 2 * (q - r);
      if (q > 0) p = -p;
      q = std::fabs(q);
      const double etemp = e;
      e = d;
      if (!(std::fabs(p) >= std::fabs(0.5 * q * etemp) || p <= q * (a - x) || p >= q * (b - x))) {
        d = p / q;
        const double uu = x + d;
        if (uu - a < tol2 || b - uu < tol2) d = xm - x >= 0 ? tol1 : -tol1;
        golden = false;
      }
    }
    if (golden) {
      e = (x >= xm) ? a - x : b - x;
      d = kGold * e;
    }
    const double uu = std::fabs(d) >= tol1 ? x + d : x + (d >= 0 ? tol1 : -tol1);
    const double fu = f(uu);
    if (fu <= fx) {
      if (uu >= x)
        a = x;
      else
        b = x;
      v = w; fv = fw;
      w = x; fw = fx;
      x = uu; fx = fu;
    } else {
      if (uu < x)
        a = uu;
      else
        b = uu;
      if (fu <= fw || w == x) {
        v = w; fv = fw;
        w = uu; fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = uu; fv = fu;
      }
    }
  }
  *fx_out = fx;
  return x;
}

// Ceres cost: residuals w_i (Σ c_k φ_k(x_i; θ) − y_i), blocks θ (1) and c (K).
class SeparableCost final : public ceres::CostFunction {
 public:
  explicit SeparableCost(Workspace& ws) : ws_(ws) {
    set_num_residuals(ws.n);
    mutable_parameter_block_sizes()->push_back(1);
    mutable_parameter_block_sizes()->push_back(ws.K);
  }
  bool Evaluate(double const* const* params, double* residuals, double** jac) const override {
    const double theta = params[0][0];
    const double* c = params[1];
    const int n = ws_.n, K = ws_.K;
    const std::size_t N = std::size_t(n);
    const bool need_d = jac && jac[0];
    ws_.model.Basis(ws_.x, theta, ws_.phi.data(), need_d ? ws_.dphi.data() : nullptr);
    for (int i = 0; i < n; ++i) {
      const double wi = ws_.weight(i);
      double m = 0, dm = 0;
      for (int k = 0; k < K; ++k) {
        m += c[k] * ws_.phi[k * N + i];
        if (need_d) dm += c[k] * ws_.dphi[k * N + i];
      }
      residuals[i] = wi * (m - ws_.y[i]);
      if (!std::isfinite(residuals[i])) return false;
      if (need_d) jac[0][i] = wi * dm;
      if (jac && jac[1])
        for (int k = 0; k < K; ++k) jac[1][i * K + k] = wi * ws_.phi[k * N + i];
    }
    return true;
  }

 private:
  Workspace& ws_;
};

// One point's residual, for robust losses: Ceres applies a LossFunction to
// the squared norm of a whole residual block, so a per-point loss needs one
// block per point.
class SeparablePointCost final : public ceres::CostFunction {
 public:
  SeparablePointCost(const Workspace& ws, int i) : ws_(ws), i_(i), phi_(ws.K), dphi_(ws.K) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(1);
    mutable_parameter_block_sizes()->push_back(ws.K);
  }
  bool Evaluate(double const* const* params, double* residuals, double** jac) const override {
    const double theta = params[0][0];
    const double* c = params[1];
    const bool need_d = jac && jac[0];
    ws_.model.Basis(ws_.x.subspan(static_cast<std::size_t>(i_), 1), theta, phi_.data(),
                    need_d ? dphi_.data() : nullptr);
    const double wi = ws_.weight(i_);
    double m = 0, dm = 0;
    for (int k = 0; k < ws_.K; ++k) {
      m += c[k] * phi_[k];
      if (need_d) dm += c[k] * dphi_[k];
    }
    residuals[0] = wi * (m - ws_.y[i_]);
    if (!std::isfinite(residuals[0])) return false;
    if (need_d) jac[0][0] = wi * dm;
    if (jac && jac[1])
      for (int k = 0; k < ws_.K; ++k) jac[1][k] = wi * phi_[k];
    return true;
  }

 private:
  const Workspace& ws_;
  int i_;
  mutable std::vector<double> phi_, dphi_;
};

// Residuals r = w(model − y) and Jacobian (n × (K+1)) at p = (θ, c).
void residual_jacobian(Workspace& ws, const Eigen::VectorXd& p, Eigen::VectorXd& r,
                       Eigen::MatrixXd* J) {
  const int n = ws.n, K = ws.K;
  const std::size_t N = std::size_t(n);
  ws.model.Basis(ws.x, p[0], ws.phi.data(), J ? ws.dphi.data() : nullptr);
  r.resize(n);
  if (J) J->resize(n, K + 1);
  for (int i = 0; i < n; ++i) {
    const double wi = ws.weight(i);
    double m = 0, dm = 0;
    for (int k = 0; k < K; ++k) {
      m += p[1 + k] * ws.phi[k * N + i];
      if (J) dm += p[1 + k] * ws.dphi[k * N + i];
    }
    r[i] = wi * (m - ws.y[i]);
    if (J) {
      (*J)(i, 0) = wi * dm;
      for (int k = 0; k < K; ++k) (*J)(i, 1 + k) = wi * ws.phi[k * N + i];
    }
  }
}

// Robust IRLS row weights sqrt(ρ'(r²)) applied to r and J (no second-order
// correction): the Gauss–Newton model of a robust loss.
void robust_rows(const LossOptions& loss, Eigen::VectorXd& r, Eigen::MatrixXd* J) {
  if (loss.kind == Loss::kSquared) return;
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    double rho = 0, drho = 0;
    loss_eval(loss, r[i] * r[i], &rho, &drho);
    const double s = std::sqrt(drho);
    r[i] *= s;
    if (J) J->row(i) *= s;
  }
}

double cost_of(const LossOptions& loss, const Eigen::VectorXd& r) {
  double f = 0, rho = 0, drho = 0;
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    loss_eval(loss, r[i] * r[i], &rho, &drho);
    f += rho;
  }
  return 0.5 * f;
}

// (JᵀJ)^{-1} from the QR factor of the column-equilibrated J·D^{-1}: the
// condition number enters once, not squared as in the normal equations.
// Returns false when J is numerically rank-deficient.
template <class QR, class D>
bool covariance_from_qr(const QR& qr, const D& d, Eigen::MatrixXd* cov) {
  const Eigen::Index p = d.size();
  if (qr.rank() < p) return false;
  const Eigen::MatrixXd R = qr.matrixR().topLeftCorner(p, p).template triangularView<Eigen::Upper>();
  const Eigen::MatrixXd Rinv =
      R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd cp = Rinv * Rinv.transpose();
  const auto& P = qr.colsPermutation();
  const Eigen::MatrixXd cs = P * cp * P.transpose();
  *cov = d.cwiseInverse().asDiagonal() * cs * d.cwiseInverse().asDiagonal();
  return cov->allFinite();
}

}  // namespace

struct ProjectedObjective::Impl {
  Workspace ws;
};

ProjectedObjective::ProjectedObjective(const SeparableModel& model, std::span<const double> x,
                                       std::span<const double> y,
                                       std::span<const double> weights, const LossOptions& loss)
    : impl_(std::make_unique<Impl>(Impl{Workspace(model, x, y, weights, loss)})) {}
ProjectedObjective::~ProjectedObjective() = default;
double ProjectedObjective::operator()(double theta) { return impl_->ws.objective(theta); }
const std::vector<double>& ProjectedObjective::linear() const { return impl_->ws.c; }

double projected_objective(const SeparableModel& model, std::span<const double> x,
                           std::span<const double> y, std::span<const double> weights,
                           double theta, const LossOptions& loss, std::vector<double>* linear) {
  Workspace ws(model, x, y, weights, loss);
  const double f = ws.objective(theta);
  if (linear) *linear = ws.c;
  return f;
}

namespace {

// Stage 1 of fit_separable(): the global search. A log-spaced grid over
// u = log θ brackets the minimum of the projected objective; Brent refines
// the best bracket and any other grid minimum within 10% of it (two basins
// of nearly equal depth: refine both). Returns the best θ (≥ the lower bound).
double global_search(Workspace& ws, const SeparableFitOptions& options, SeparableFitResult& res) {
  const double u0 = std::log(options.theta_grid_min), u1 = std::log(options.theta_grid_max);
  const double decades = (u1 - u0) / std::log(10.0);
  const int m = std::max(3, static_cast<int>(std::ceil(decades * options.grid_points_per_decade)) + 1);
  std::vector<double> gu(m), gf(m);
  for (int j = 0; j < m; ++j) {
    gu[j] = u0 + (u1 - u0) * j / (m - 1);
    gf[j] = ws.objective(std::exp(gu[j]));
  }
  if (options.theta_start && *options.theta_start > 0) {
    const double us = std::log(*options.theta_start);
    auto it = std::lower_bound(gu.begin(), gu.end(), us);
    const auto pos = it - gu.begin();
    gu.insert(it, us);
    gf.insert(gf.begin() + pos, ws.objective(*options.theta_start));
  }
  const int mm = static_cast<int>(gu.size());
  const int jbest = static_cast<int>(std::min_element(gf.begin(), gf.end()) - gf.begin());
  std::vector<int> cand{jbest};
  for (int j = 0; j < mm; ++j) {
    if (j == jbest) continue;
    const bool left = j == 0 || gf[j] < gf[j - 1];
    const bool right = j == mm - 1 || gf[j] <= gf[j + 1];
    if (left && right && gf[j] <= 1.1 * gf[jbest] && cand.size() < 3) cand.push_back(j);
  }
  double best_u = gu[jbest], best_f = gf[jbest];
  int best_j = jbest;
  for (int j : cand) {
    const double lo = gu[std::max(0, j - 1)], hi = gu[std::min(mm - 1, j + 1)];
    double fu;
    const double uu = brent_minimize([&](double v) { return ws.objective(std::exp(v)); }, lo, hi,
                                     options.brent_tolerance, &fu);
    if (fu <= best_f) {  // Brent never ends above its bracket's best point, except by rounding
      best_u = uu;
      best_f = fu;
      best_j = j;
    }
  }
  const double grid_step = (u1 - u0) / (m - 1);
  res.theta_at_grid_min = best_j == 0 && best_u - gu.front() < 0.05 * grid_step;
  res.theta_at_grid_max = best_j == mm - 1 && gu.back() - best_u < 0.05 * grid_step;
  res.objective_evaluations = ws.evaluations;
  return std::max(std::exp(best_u), options.theta_lower_bound);
}

// Stage 2a: Ceres LM on all K+1 parameters (DENSE_QR) and ceres::Covariance.
void polish_ceres(Workspace& ws, const SeparableFitOptions& options, double& theta,
                  std::vector<double>& c, SeparableFitResult& res, Eigen::MatrixXd& cov_unscaled,
                  bool& cov_ok) {
  const int K = ws.K;
  const std::size_t n = std::size_t(ws.n);
  double th = theta;
  SeparableCost cost(ws);
  ceres::Problem::Options popt;
  popt.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  ceres::HuberLoss huber(options.loss.scale);
  ceres::CauchyLoss cauchy(options.loss.scale);
  ceres::LossFunction* lf = options.loss.kind == Loss::kHuber    ? &huber
                            : options.loss.kind == Loss::kCauchy ? static_cast<ceres::LossFunction*>(&cauchy)
                                                                 : nullptr;
  std::vector<std::unique_ptr<SeparablePointCost>> point_costs;
  if (lf) {
    for (std::size_t i = 0; i < n; ++i) {
      point_costs.push_back(std::make_unique<SeparablePointCost>(ws, static_cast<int>(i)));
      problem.AddResidualBlock(point_costs.back().get(), lf, &th, c.data());
    }
  } else {
    problem.AddResidualBlock(&cost, nullptr, &th, c.data());
  }
  problem.SetParameterLowerBound(&th, 0, options.theta_lower_bound);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.max_num_iterations = options.max_iterations;
  // The start is at the VarPro optimum. A relative step of 1e-11 of ‖x‖
  // ends LM after ~3 iterations with ≥ 8 NIST digits; tighter parameter
  // tolerances only add rejected steps (the cost no longer decreases beyond
  // rounding), ~7 µs each in Ceres.
  so.function_tolerance = 1e-15;
  so.parameter_tolerance = 1e-11;
  so.gradient_tolerance = 1e-20;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  res.converged = summary.termination_type == ceres::CONVERGENCE;
  res.iterations = static_cast<int>(summary.iterations.size());
  res.message = summary.message;
  theta = th;
  if (!options.compute_covariance) return;
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks{
      {&th, &th}, {&th, c.data()}, {c.data(), c.data()}};
  if (!covariance.Compute(blocks, &problem)) return;
  cov_unscaled.resize(K + 1, K + 1);
  double tt;
  std::vector<double> tc(K), cc(std::size_t(K) * K);
  covariance.GetCovarianceBlock(&th, &th, &tt);
  covariance.GetCovarianceBlock(&th, c.data(), tc.data());
  covariance.GetCovarianceBlock(c.data(), c.data(), cc.data());
  cov_unscaled(0, 0) = tt;
  for (int k = 0; k < K; ++k) {
    cov_unscaled(0, 1 + k) = cov_unscaled(1 + k, 0) = tc[k];
    for (int l = 0; l < K; ++l) cov_unscaled(1 + k, 1 + l) = cc[k * K + l];
  }
  cov_ok = true;
}

// Stage 2b: Gauss–Newton with step halving on the column-equilibrated
// Jacobian. The projected minimum is already the optimum to ~brent_tolerance,
// so this takes one or two steps; the QR factor of the last iteration (at a
// point that the final step moves by < 1e-10 relative) gives the covariance.
void polish_gauss_newton(Workspace& ws, const SeparableFitOptions& options, double& theta,
                         std::vector<double>& c, SeparableFitResult& res,
                         Eigen::MatrixXd& cov_unscaled, bool& cov_ok) {
  const int K = ws.K;
  const Eigen::Index n = ws.n;
  Eigen::VectorXd p(K + 1), r, rt, d, pt;
  p[0] = theta;
  for (int k = 0; k < K; ++k) p[1 + k] = c[k];
  Eigen::MatrixXd J;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(n, K + 1);
  residual_jacobian(ws, p, r, nullptr);
  double f = cost_of(options.loss, r);
  res.converged = false;
  res.message = "gauss-newton: iteration limit";
  bool have_qr = false;
  int it = 0;
  for (; it < options.max_iterations; ++it) {
    residual_jacobian(ws, p, r, &J);
    robust_rows(options.loss, r, &J);
    d = J.colwise().norm().transpose();
    for (Eigen::Index j = 0; j < d.size(); ++j)
      if (!(d[j] > 0) || !std::isfinite(d[j])) d[j] = 1;
    J = J * d.cwiseInverse().asDiagonal();
    qr.setThreshold(1e-12);
    qr.compute(J);
    have_qr = true;
    const Eigen::VectorXd step = -(qr.solve(r)).cwiseQuotient(d);
    if ((step.cwiseAbs().array() <= 1e-10 * (p.cwiseAbs().array() + 1e-300)).all()) {
      pt = p + step;
      pt[0] = std::max(pt[0], options.theta_lower_bound);
      residual_jacobian(ws, pt, rt, nullptr);
      if (cost_of(options.loss, rt) <= f) p = pt;
      res.converged = true;
      res.message = "gauss-newton: converged (step < 1e-10 relative)";
      ++it;
      break;
    }
    double lambda = 1.0, ft = f;
    bool improved = false;
    for (int h = 0; h < 30; ++h) {
      pt = p + lambda * step;
      pt[0] = std::max(pt[0], options.theta_lower_bound);
      residual_jacobian(ws, pt, rt, nullptr);
      ft = cost_of(options.loss, rt);
      if (std::isfinite(ft) && ft <= f) {
        improved = true;
        break;
      }
      lambda *= 0.5;
    }
    if (!improved) {
      // No decrease along the Gauss–Newton direction even for tiny steps:
      // the cost is at its minimum to rounding.
      res.converged = true;
      res.message = "gauss-newton: converged (no further decrease)";
      ++it;
      break;
    }
    const double df = f - ft;
    p = pt;
    f = ft;
    if (df <= 1e-15 * f) {
      // The cost no longer changes: the remaining steps are rounding.
      res.converged = true;
      res.message = "gauss-newton: converged (cost change < 1e-15 relative)";
      ++it;
      break;
    }
  }
  res.iterations = it;
  theta = p[0];
  for (int k = 0; k < K; ++k) c[k] = p[1 + k];
  if (options.compute_covariance && have_qr) cov_ok = covariance_from_qr(qr, d, &cov_unscaled);
}

// TinySolver functor: P = K + 1 parameters (θ, c) fixed at compile time,
// residuals w_i (Σ c_k φ_ik − y_i) of dynamic length; Jacobian column-major.
template <int P>
struct TinySeparable {
  using Scalar = double;
  enum { NUM_RESIDUALS = Eigen::Dynamic, NUM_PARAMETERS = P };
  Workspace* ws;
  int NumResiduals() const { return ws->n; }
  bool operator()(const double* p, double* r, double* J) const {
    const int n = ws->n;
    const std::size_t N = std::size_t(n);
    ws->model.Basis(ws->x, p[0], ws->phi.data(), J ? ws->dphi.data() : nullptr);
    for (int i = 0; i < n; ++i) {
      const double wi = ws->weight(i);
      double m = 0, dm = 0;
      for (int k = 0; k < P - 1; ++k) {
        m += p[1 + k] * ws->phi[k * N + i];
        if (J) dm += p[1 + k] * ws->dphi[k * N + i];
      }
      r[i] = wi * (m - ws->y[i]);
      if (!std::isfinite(r[i])) return false;
      if (J) {
        J[i] = wi * dm;
        for (int k = 0; k < P - 1; ++k) J[(1 + k) * N + i] = wi * ws->phi[k * N + i];
      }
    }
    return true;
  }
};

// Stage 2c: ceres::TinySolver (LM on the normal equations, everything sized
// at compile time, no problem set-up). From the VarPro optimum it needs one
// or two steps; the covariance comes from the Householder QR of the
// column-equilibrated Jacobian at the solution, as in the Gauss–Newton path
// (the normal equations would square its condition number). Squared loss,
// K ≤ 2 only; returns false when it does not apply or does not converge
// inside the bound θ ≥ lower bound (the caller then runs Ceres).
// TinySolver::Solve() reads its cost before checking that the first
// evaluation succeeded (GCC sees it may be uninitialised); the start here is
// the finite VarPro optimum, so that first evaluation cannot fail.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
template <int P>
bool polish_tiny(Workspace& ws, const SeparableFitOptions& options, double start_cost,
                 double& theta, std::vector<double>& c, SeparableFitResult& res,
                 Eigen::MatrixXd& cov_unscaled, bool& cov_ok) {
  TinySeparable<P> fn{&ws};
  ceres::TinySolver<TinySeparable<P>> solver;
  solver.options.max_num_iterations = options.max_iterations;
  // Same stopping rules as the Ceres path: relative step 1e-11, and a cost
  // change below 1e-15 of the cost (TinySolver's tolerance is absolute).
  solver.options.parameter_tolerance = 1e-11;
  solver.options.function_tolerance = 1e-15 * std::max(start_cost, 1e-300);
  solver.options.gradient_tolerance = 1e-20;
  solver.options.cost_threshold = 0;
  Eigen::Matrix<double, P, 1> p;
  p[0] = theta;
  for (int k = 0; k < P - 1; ++k) p[1 + k] = c[std::size_t(k)];
  const auto& summary = solver.Solve(fn, &p);
  using TS = ceres::TinySolver<TinySeparable<P>>;
  const bool ok = summary.status == TS::GRADIENT_TOO_SMALL ||
                  summary.status == TS::RELATIVE_STEP_SIZE_TOO_SMALL ||
                  summary.status == TS::COST_TOO_SMALL || summary.status == TS::COST_CHANGE_TOO_SMALL;
  if (!ok || !(p[0] >= options.theta_lower_bound) || !p.allFinite()) return false;
  res.converged = true;
  res.iterations = summary.iterations;
  res.message = "tiny-solver: converged";
  theta = p[0];
  for (int k = 0; k < P - 1; ++k) c[std::size_t(k)] = p[1 + k];
  if (!options.compute_covariance) return true;
  Eigen::Matrix<double, Eigen::Dynamic, P> J(ws.n, P);
  Eigen::VectorXd r(ws.n);
  fn(p.data(), r.data(), J.data());
  Eigen::Matrix<double, P, 1> d = J.colwise().norm().transpose();
  for (Eigen::Index j = 0; j < d.size(); ++j)
    if (!(d[j] > 0) || !std::isfinite(d[j])) d[j] = 1;
  J = J * d.cwiseInverse().asDiagonal();
  Eigen::ColPivHouseholderQR<Eigen::Matrix<double, Eigen::Dynamic, P>> qr(J.rows(), P);
  qr.setThreshold(1e-12);
  qr.compute(J);
  cov_ok = covariance_from_qr(qr, Eigen::VectorXd(d), &cov_unscaled);
  return true;
}
#pragma GCC diagnostic pop

// Stage 3: residuals, RSS, cost, s² and the scaled covariance at the solution.
void finish_statistics(Workspace& ws, const SeparableFitOptions& options, double theta,
                       const std::vector<double>& c, const Eigen::MatrixXd& cov_unscaled,
                       bool cov_ok, SeparableFitResult& res) {
  const int K = ws.K;
  const std::size_t n = std::size_t(ws.n);
  res.theta = theta;
  res.linear = c;
  Eigen::VectorXd p(K + 1), r;
  p[0] = theta;
  for (int k = 0; k < K; ++k) p[1 + k] = c[std::size_t(k)];
  residual_jacobian(ws, p, r, nullptr);
  res.rss = r.squaredNorm();
  res.cost = cost_of(options.loss, r);
  res.s2 = res.dof > 0 ? 2.0 * res.cost / res.dof : kNaN;
  res.residuals.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    res.residuals[i] = -r[static_cast<Eigen::Index>(i)] / ws.weight(static_cast<int>(i));
  const std::size_t P = std::size_t(K) + 1;
  res.covariance.assign(P * P, kNaN);
  if (cov_ok)
    for (std::size_t a = 0; a < P; ++a)
      for (std::size_t b = 0; b < P; ++b)
        res.covariance[a * P + b] =
            cov_unscaled(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) * res.s2;
  if (!res.converged)
    res.status = SeparableStatus::kNoConvergence;
  else if (options.compute_covariance && !cov_ok)
    res.status = SeparableStatus::kRankDeficient;
  else
    res.status = SeparableStatus::kConverged;
}

void check_separable_inputs(const SeparableModel& model, std::span<const double> x,
                            std::span<const double> y, std::span<const double> weights,
                            const SeparableFitOptions& options) {
  std::string err;
  if (!options.IsValid(&err)) throw InputError("SeparableFitOptions: " + err);
  const int K = model.num_linear();
  const std::size_t n = x.size();
  if (y.size() != n || (!weights.empty() && weights.size() != n))
    throw InputError("separable fit: x, y (and weights) differ in length");
  if (K < 1 || n < std::size_t(K) + 2)
    throw InputError("separable fit: need at least " + std::to_string(K + 2) + " points (got " +
                     std::to_string(n) + ")");
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]) ||
        (!weights.empty() && !(std::isfinite(weights[i]) && weights[i] > 0)))
      throw InputError("separable fit: point " + std::to_string(i) +
                       " is not finite (or its weight is not > 0)");
}

}  // namespace

SeparableFitResult fit_separable(const SeparableModel& model, std::span<const double> x,
                                 std::span<const double> y, std::span<const double> weights,
                                 const SeparableFitOptions& options) {
  check_separable_inputs(model, x, y, weights, options);
  Workspace ws(model, x, y, weights, options.loss);
  SeparableFitResult res;
  res.dof = static_cast<int>(x.size()) - ws.K - 1;
  double theta = global_search(ws, options, res);
  const double start_cost = 0.5 * ws.objective(theta);
  std::vector<double> c = ws.c;
  Eigen::MatrixXd cov_unscaled;
  bool cov_ok = false;
  bool done = false;
  if (options.polish == Polish::kTinySolver && options.loss.kind == Loss::kSquared) {
    if (ws.K == 2)
      done = polish_tiny<3>(ws, options, start_cost, theta, c, res, cov_unscaled, cov_ok);
    else if (ws.K == 1)
      done = polish_tiny<2>(ws, options, start_cost, theta, c, res, cov_unscaled, cov_ok);
  }
  if (done) res.polish_used = Polish::kTinySolver;
  if (!done && options.polish == Polish::kGaussNewton) {
    polish_gauss_newton(ws, options, theta, c, res, cov_unscaled, cov_ok);
    res.polish_used = Polish::kGaussNewton;
    done = true;
  }
  if (!done) {
    c = ws.c;
    polish_ceres(ws, options, theta, c, res, cov_unscaled, cov_ok);
    res.polish_used = Polish::kCeres;
  }
  finish_statistics(ws, options, theta, c, cov_unscaled, cov_ok, res);
  return res;
}

}  // namespace selfcharge::fit
