#pragma once
// Separable nonlinear least squares with one nonlinear parameter, solved by
// variable projection (Golub & Pereyra, SIAM J. Numer. Anal. 10, 413 (1973);
// review: Golub & Pereyra, Inverse Problems 19, R1 (2003)):
//
//   y_i ≈ Σ_k c_k φ_k(x_i; θ),   k = 0 .. K-1,  θ the single nonlinear parameter.
//
// For fixed θ the c_k are a linear least-squares problem, so the residual sum
// of squares can be minimised over c in closed form; what remains, the
// "projected" objective f(θ) = min_c ||W(y − Φ(θ)c)||², is one-dimensional.
// A log-spaced grid over θ brackets its global minimum and Brent's method
// (Brent, "Algorithms for Minimization without Derivatives", 1973, ch. 5)
// refines it. Ceres' Levenberg–Marquardt then polishes all K+1 parameters
// together (the start is already in the global basin, so LM only has to
// converge locally) and provides the Jacobian for the covariance.
//
// h(t) = h0 + h1 e^{−a t} is K = 2 with φ = {1, e^{−θt}}; NIST's BoxBOD and
// Misra1a, y = b1 (1 − e^{−b2 x}), are K = 1 with φ = {1 − e^{−θx}}: the same code.
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace selfcharge::fit {

// The basis functions φ_k(x; θ) and their θ-derivatives.
class SeparableModel {
 public:
  virtual ~SeparableModel() = default;
  virtual int num_linear() const = 0;
  // Fills column-major n × K arrays: phi[k*n + i] = φ_k(x_i; θ) and, when
  // dphi is not null, dphi[k*n + i] = ∂φ_k/∂θ (x_i; θ). n = x.size().
  virtual void Basis(std::span<const double> x, double theta, double* phi, double* dphi) const = 0;
  // True when φ_0 ≡ 1 (an intercept): the linear solve then eliminates it by
  // centring, which for K = 2 is a closed form (the fast path of the search).
  virtual bool first_basis_is_constant() const { return false; }
};

// y = Σ c_k φ_k with φ = {1, e^{−θx}} (exponential decay to an offset).
class ExpDecayBasis final : public SeparableModel {
 public:
  int num_linear() const override { return 2; }
  void Basis(std::span<const double> x, double theta, double* phi, double* dphi) const override;
  bool first_basis_is_constant() const override { return true; }
};

// y = c_0 (1 − e^{−θx}) (NIST StRD Misra1a, BoxBOD).
class ExpRiseBasis final : public SeparableModel {
 public:
  int num_linear() const override { return 1; }
  void Basis(std::span<const double> x, double theta, double* phi, double* dphi) const override;
};

// Robust losses in Ceres' convention ρ(s), s = r² of the weighted residual r.
// Huber: ρ = s for s ≤ σ², 2σ√s − σ² beyond (Huber, Ann. Math. Stat. 35, 73 (1964)).
// Cauchy: ρ = σ² ln(1 + s/σ²). σ = `scale`, in the units of the weighted
// residual (i.e. of h when no weights are given, of standard errors otherwise).
enum class Loss { kSquared, kHuber, kCauchy };
const char* to_string(Loss loss);
// "squared" | "huber" | "cauchy"; InputError naming {loss} otherwise.
Loss loss_from_string(std::string_view name);

struct LossOptions {
  Loss kind = Loss::kSquared;
  double scale = 1.0;  // σ above; ignored for kSquared
  bool IsValid(std::string* error) const;
};

// How the VarPro minimum is polished into a full (θ, c) solution.
//  kCeres: Ceres LM on all parameters (DENSE_QR), covariance from
//          ceres::Covariance (DENSE_SVD). The reference path.
//  kGaussNewton: a few Gauss–Newton steps in Eigen from the VarPro point and
//          the covariance from the QR factor of the same Jacobian; the same
//          mathematics without Ceres' per-problem set-up cost (for the bootstrap
//          and other inner loops).
//  kTinySolver: ceres::TinySolver (Ceres' header-only LM, sizes fixed at
//          compile time, no problem set-up) with the covariance from the QR
//          factor of the Jacobian at its solution. The default: the same
//          solution as kCeres to ~1e-10 relative (bench/fit) at a fraction
//          of the cost. Squared loss and K ≤ 2 only; robust losses, K > 2,
//          or a solution that would leave θ ≥ theta_lower_bound fall back to kCeres.
enum class Polish { kCeres, kGaussNewton, kTinySolver };
const char* to_string(Polish polish);

struct SeparableFitOptions {
  // Range of the global grid over θ (log-spaced, θ > 0), and the number of
  // grid points per decade. 6 per decade resolves every basin of a single
  // exponential: f(log θ) varies on the scale of one unit of log θ.
  double theta_grid_min = 1e-6;
  double theta_grid_max = 1e6;
  int grid_points_per_decade = 6;
  // Relative tolerance of Brent's method in θ. The polish converges from any
  // point of the basin, so a loose value only costs polish iterations.
  double brent_tolerance = 1e-8;
  // Lower bound of θ in the polish (a ≥ 0 for a decay rate).
  double theta_lower_bound = 0.0;
  // An extra starting candidate (e.g. the user's guess); the global grid is
  // always searched as well, the better of the two wins.
  std::optional<double> theta_start;
  LossOptions loss;
  Polish polish = Polish::kTinySolver;
  int max_iterations = 200;
  bool compute_covariance = true;
  bool IsValid(std::string* error) const;
};

enum class SeparableStatus {
  kConverged,
  kNoConvergence,     // polish hit its iteration limit or failed
  kRankDeficient,     // Jacobian rank-deficient at the solution (covariance NaN)
};

struct SeparableFitResult {
  SeparableStatus status = SeparableStatus::kNoConvergence;
  bool converged = false;  // polish converged (rank deficiency alone still converges)
  double theta = 0;
  std::vector<double> linear;  // c_k
  // (θ, c_0, …, c_{K-1}) row-major, (K+1)², scaled by s² = RSS/(N − K − 1).
  // NaN when the Jacobian is rank-deficient.
  std::vector<double> covariance;
  double rss = 0;  // Σ w_i² r_i² (squared loss) at the solution
  double cost = 0;  // Σ ρ(w_i² r_i²) / 2, Ceres' cost (= rss/2 for squared loss)
  double s2 = 0;   // residual variance estimate used to scale the covariance
  int dof = 0;     // N − K − 1
  bool theta_at_grid_min = false;  // global minimum at the low edge of the grid
  bool theta_at_grid_max = false;  // … at the high edge
  int iterations = 0;
  int objective_evaluations = 0;   // projected-objective evaluations (grid + Brent)
  std::string message;             // polish termination, for BriefReport
  Polish polish_used = Polish::kCeres;  // the path that ran (kTinySolver may fall back to kCeres)
  std::vector<double> residuals;   // y − model (unweighted), input order
};

// Weights multiply the residuals (w_i = 1/σ_i), empty = all ones.
// Throws selfcharge::InputError unless the inputs are finite, of equal length,
// N ≥ K + 2 and the weights > 0. Non-convergence is a status, not an exception.
SeparableFitResult fit_separable(const SeparableModel& model, std::span<const double> x,
                                 std::span<const double> y, std::span<const double> weights,
                                 const SeparableFitOptions& options);

// The projected objective as a reusable functor (one workspace for many θ,
// e.g. a profile-likelihood interval). Same definition as below.
class ProjectedObjective {
 public:
  ProjectedObjective(const SeparableModel& model, std::span<const double> x,
                     std::span<const double> y, std::span<const double> weights,
                     const LossOptions& loss);
  ~ProjectedObjective();
  ProjectedObjective(const ProjectedObjective&) = delete;
  ProjectedObjective& operator=(const ProjectedObjective&) = delete;
  double operator()(double theta);
  const std::vector<double>& linear() const;  // c at the last θ

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The projected objective f(θ) = min_c Σ ρ(w_i² (y_i − Σ c_k φ_ik)²) (twice
// Ceres' cost); fills `linear` with the minimising c when not null. For a
// robust loss the inner problem is solved by iteratively reweighted least
// squares. Exposed for profile-likelihood intervals and tests.
double projected_objective(const SeparableModel& model, std::span<const double> x,
                           std::span<const double> y, std::span<const double> weights,
                           double theta, const LossOptions& loss,
                           std::vector<double>* linear = nullptr);

}  // namespace selfcharge::fit
