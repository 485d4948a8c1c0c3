// fit_exp_decay against exact models (the analytic solution is the truth).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "selfcharge/core/error.hpp"
#include "selfcharge/fit/exp_decay.hpp"

namespace selfcharge::fit {
namespace {

std::vector<double> linspace(double a, double b, int n) {
  std::vector<double> v(n);
  for (int i = 0; i < n; ++i) v[i] = a + (b - a) * i / (n - 1);
  return v;
}

std::vector<double> exact(const std::vector<double>& t, double a, double h0, double h1) {
  std::vector<double> h(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) h[i] = h0 + h1 * std::exp(-a * t[i]);
  return h;
}

TEST(VarProFit, ExactModelRecoversAllParameters) {
  for (Polish polish : {Polish::kCeres, Polish::kGaussNewton, Polish::kTinySolver}) {
    const auto t = linspace(0, 6, 30);
    const auto h = exact(t, 1.31, 20.0, 35.0);
    ExpDecayOptions o;
    o.polish = polish;
    const auto r = fit_exp_decay(t, h, {}, o);
    EXPECT_TRUE(r.converged);
    EXPECT_NEAR(r.a_per_s, 1.31, 1e-8 * 1.31);
    EXPECT_NEAR(r.h0, 20.0, 1e-8 * 20);
    EXPECT_NEAR(r.h1, 35.0, 1e-8 * 35);
    EXPECT_LT(r.rss, 1e-14);  // residuals below 1e-9 of the amplitude
    EXPECT_NEAR(r.r2, 1.0, 1e-12);
    EXPECT_EQ(r.dof, 27);
    EXPECT_EQ(r.residuals.size(), t.size());
    EXPECT_NEAR(r.model(2.5), 20.0 + 35.0 * std::exp(-1.31 * 2.5), 1e-8);
  }
}

TEST(VarProFit, UnsortedInputGivesResidualsInInputOrder) {
  std::vector<double> t{3, 0, 2, 1, 5, 4, 6};
  auto h = exact(t, 0.7, 1.0, 4.0);
  h[4] += 0.01;  // one marked point: its residual must stay at index 4
  const auto r = fit_exp_decay(t, h);
  std::size_t imax = 0;
  for (std::size_t i = 1; i < r.residuals.size(); ++i)
    if (std::fabs(r.residuals[i]) > std::fabs(r.residuals[imax])) imax = i;
  EXPECT_EQ(imax, 4u);
}

TEST(VarProFit, BadInputIsAnInputError) {
  const auto t = linspace(0, 5, 10);
  auto h = exact(t, 1.0, 1.0, 1.0);
  EXPECT_THROW(fit_exp_decay(std::vector<double>{0, 1, 2}, std::vector<double>{3, 2, 1}), InputError);
  EXPECT_THROW(fit_exp_decay(t, std::vector<double>(9, 1.0)), InputError);
  EXPECT_THROW(fit_exp_decay(t, std::vector<double>(10, 2.5)), InputError);  // constant
  auto hn = h;
  hn[3] = std::nan("");
  EXPECT_THROW(fit_exp_decay(t, hn), InputError);
  auto hi = h;
  hi[7] = INFINITY;
  EXPECT_THROW(fit_exp_decay(t, hi), InputError);
  auto tn = t;
  tn[0] = -INFINITY;
  EXPECT_THROW(fit_exp_decay(tn, h), InputError);
  EXPECT_THROW(fit_exp_decay(t, h, std::vector<double>(10, 0.0)), InputError);  // zero stderr
}

std::vector<double> noisy(const std::vector<double>& t, double sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  auto h = exact(t, 1.31, 20.0, 35.0);
  for (auto& v : h) v += noise(rng);
  return h;
}

TEST(VarProFit, CeresAndGaussNewtonCovariancesAgree) {
  // Two independent computations of (JᵀJ)^{-1}: ceres::Covariance (DENSE_SVD
  // of JᵀJ) and the QR factor of the equilibrated J.
  const auto t = linspace(0, 6, 30);
  const auto h = noisy(t, 0.5, 11);
  for (Loss loss : {Loss::kSquared, Loss::kHuber}) {
    ExpDecayOptions oc, og;
    oc.loss.kind = og.loss.kind = loss;
    oc.loss.scale = og.loss.scale = 0.6;
    og.polish = Polish::kGaussNewton;
    const auto rc = fit_exp_decay(t, h, {}, oc), rg = fit_exp_decay(t, h, {}, og);
    SCOPED_TRACE(to_string(loss));
    EXPECT_NEAR(rc.a_per_s, rg.a_per_s, 1e-9 * rc.a_per_s);
    for (int k = 0; k < 9; ++k)
      EXPECT_NEAR(rc.covariance[k], rg.covariance[k], 1e-6 * std::fabs(rc.covariance[k]) + 1e-15)
          << k;
  }
}

TEST(VarProFit, TinySolverMatchesTheCeresReferenceIncludingIntervals) {
  // The default polish (TinySolver + QR covariance) against the Ceres LM +
  // ceres::Covariance reference on noisy data, several rates: the same
  // minimum, covariance and profile interval to the digits they are quoted to.
  for (double a : {0.3, 1.31, 4.0}) {
    const auto t = linspace(0, 6, 30);
    auto h = exact(t, a, 20.0, 35.0);
    std::mt19937 rng(static_cast<unsigned>(a * 100));
    std::normal_distribution<double> N(0.0, 0.5);
    for (double& v : h) v += N(rng);
    ExpDecayOptions oc, ot;
    oc.polish = Polish::kCeres;
    ASSERT_EQ(ot.polish, Polish::kTinySolver);  // the default
    const auto rc = fit_exp_decay(t, h, {}, oc), rt = fit_exp_decay(t, h, {}, ot);
    SCOPED_TRACE(a);
    EXPECT_EQ(rt.polish, "tiny-solver");
    EXPECT_TRUE(rt.converged);
    EXPECT_NEAR(rt.a_per_s, rc.a_per_s, 1e-8 * rc.a_per_s);
    for (int k = 0; k < 9; ++k)
      EXPECT_NEAR(rt.covariance[k], rc.covariance[k], 1e-6 * std::fabs(rc.covariance[k]) + 1e-15) << k;
    EXPECT_NEAR(rt.a_ci95_profile[0], rc.a_ci95_profile[0], 1e-7 * rc.a_per_s);
    EXPECT_NEAR(rt.a_ci95_profile[1], rc.a_ci95_profile[1], 1e-7 * rc.a_per_s);
  }
}

TEST(VarProFit, TinySolverFallsBackToCeresForRobustLoss) {
  const auto t = linspace(0, 6, 30);
  auto h = exact(t, 1.31, 20.0, 35.0);
  h[7] += 10;  // one outlier
  ExpDecayOptions o;
  o.loss.kind = Loss::kHuber;
  o.loss.scale = 1.0;
  const auto r = fit_exp_decay(t, h, {}, o);
  ExpDecayOptions oc = o;
  oc.polish = Polish::kCeres;
  const auto rc = fit_exp_decay(t, h, {}, oc);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.polish, "ceres");
  // TinySolver has no loss functions: the Ceres path ran (from a Brent point
  // 1e-6 rather than 1e-8 close, hence not bit for bit).
  EXPECT_NEAR(r.a_per_s, rc.a_per_s, 1e-8 * rc.a_per_s);
  EXPECT_NEAR(r.a_stderr, rc.a_stderr, 1e-6 * rc.a_stderr);
}

TEST(VarProFit, StandardErrorMatchesFiniteDifferenceHessian) {
  // s² (JᵀJ)^{-1} against the inverse of a finite-difference Hessian of
  // RSS/2 computed from the model formula alone (small-residual data, where
  // the Gauss–Newton Hessian JᵀJ and the full Hessian agree closely).
  const auto t = linspace(0, 6, 30);
  const auto h = noisy(t, 0.01, 12);
  const auto r = fit_exp_decay(t, h);
  auto rss = [&](double a, double h0, double h1) {
    double s = 0;
    for (std::size_t i = 0; i < t.size(); ++i) s += std::pow(h[i] - h0 - h1 * std::exp(-a * t[i]), 2);
    return s;
  };
  const double p[3] = {r.a_per_s, r.h0, r.h1};
  const double step[3] = {1e-4 * p[0], 1e-4 * std::fabs(p[1]), 1e-4 * std::fabs(p[2])};
  double H[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      auto f = [&](int si, int sj) {
        double q[3] = {p[0], p[1], p[2]};
        q[i] += si * step[i];
        q[j] += sj * step[j];
        return rss(q[0], q[1], q[2]);
      };
      H[i][j] = (f(1, 1) - f(1, -1) - f(-1, 1) + f(-1, -1)) / (4 * step[i] * step[j]) / 2;
    }
  // Inverse of the 3×3 by cofactors; covariance = s² H^{-1}.
  const double det = H[0][0] * (H[1][1] * H[2][2] - H[1][2] * H[2][1]) -
                     H[0][1] * (H[1][0] * H[2][2] - H[1][2] * H[2][0]) +
                     H[0][2] * (H[1][0] * H[2][1] - H[1][1] * H[2][0]);
  const double inv00 = (H[1][1] * H[2][2] - H[1][2] * H[2][1]) / det;
  const double s2 = r.rss / r.dof;
  EXPECT_NEAR(r.a_stderr, std::sqrt(s2 * inv00), 1e-3 * r.a_stderr);
}

TEST(VarProFit, BootstrapIsDeterministicGivenTheSeed) {
  const auto t = linspace(0, 12, 60);
  const auto h = noisy(t, 0.5, 13);
  ExpDecayOptions o;
  o.bootstrap.enabled = true;
  o.bootstrap.seed = 42;
  const auto r1 = fit_exp_decay(t, h, {}, o), r2 = fit_exp_decay(t, h, {}, o);
  o.bootstrap.seed = 43;
  const auto r3 = fit_exp_decay(t, h, {}, o);
  EXPECT_TRUE(r1.bootstrap);
  EXPECT_EQ(r1.a_stderr_bootstrap, r2.a_stderr_bootstrap);
  EXPECT_EQ(r1.a_ci95_bootstrap, r2.a_ci95_bootstrap);
  EXPECT_NE(r1.a_stderr_bootstrap, r3.a_stderr_bootstrap);
  // With independent noise the bootstrap and the covariance agree to the
  // bootstrap's own sampling error (~1/sqrt(2·400) ≈ 4%; allow 20%).
  EXPECT_NEAR(r1.a_stderr_bootstrap / r1.a_stderr, 1.0, 0.2);
  EXPECT_EQ(r1.a_ci95_method, "block_bootstrap");
}

TEST(VarProFit, ModelStderrIsTheDeltaMethodBand) {
  // At t = t_ref the model is h0 + h1_ref, so its variance is
  // var(h0) + var(h1_ref) + 2 cov(h0, h1_ref).
  const auto t = linspace(0, 6, 30);
  const auto h = noisy(t, 0.5, 14);
  const auto r = fit_exp_decay(t, h);
  const auto& C = r.covariance_ref;
  EXPECT_NEAR(r.model_stderr(0.0), std::sqrt(C[4] + C[8] + 2 * C[5]), 1e-12);
  // Far out the band is that of h0 alone.
  EXPECT_NEAR(r.model_stderr(1e3), r.h0_stderr, 1e-9);
}

TEST(VarProFit, AtLeastErrorsScaleNeverShrinksTheGivenErrors) {
  // Weighted data whose stated errors (1.0) are 10x the actual scatter (0.1):
  // chi2/dof ~ 0.01. The residual scale gives stderr from the scatter; the
  // PDG scale keeps the stated errors: its covariance is the residual one
  // divided by s^2 exactly, and its stderr is that of (J^T W J)^-1 alone.
  const auto t = linspace(0, 6, 30);
  auto h = exact(t, 1.31, 20.0, 35.0);
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0.0, 0.1);
  for (double& v : h) v += N(rng);
  const std::vector<double> e(t.size(), 1.0);
  ExpDecayOptions o;
  const auto rr = fit_exp_decay(t, h, e, o);
  o.covariance_scale = CovarianceScale::kAtLeastErrors;
  const auto rp = fit_exp_decay(t, h, e, o);
  const double s2 = rr.s * rr.s;
  ASSERT_LT(s2, 0.1);
  EXPECT_EQ(rp.covariance_scale, "at_least_errors");
  EXPECT_DOUBLE_EQ(rp.covariance_factor, 1.0);
  EXPECT_NEAR(rp.a_per_s, rr.a_per_s, 1e-12);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(rp.covariance[k], rr.covariance[k] / s2, 1e-9 * std::fabs(rr.covariance[k] / s2) + 1e-15);
  // Errors understated (scatter 0.1, stated 0.01): both scales inflate alike.
  const std::vector<double> small(t.size(), 0.01);
  o.covariance_scale = CovarianceScale::kResidual;
  const auto ur = fit_exp_decay(t, h, small, o);
  o.covariance_scale = CovarianceScale::kAtLeastErrors;
  const auto up = fit_exp_decay(t, h, small, o);
  EXPECT_NEAR(up.a_stderr, ur.a_stderr, 1e-12 * ur.a_stderr);
}

}  // namespace
}  // namespace selfcharge::fit
