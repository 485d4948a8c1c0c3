// Discrete dispersion relation: the 2 × 2 pieces against Eigen, the κ² list
// against the dense Laplacian's spectrum, fitted growth rates of the exact
// solver against the fastest mode, and the onset boundary on both sides.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "dense_operator.hpp"
#include "selfcharge/pipeline/turing.hpp"
#include "selfcharge/turing/dispersion.hpp"
#include "selfcharge/turing/solvers.hpp"

namespace selfcharge::turing {
namespace {

using Mat2L = Eigen::Matrix<long double, 2, 2>;

TEST(TuringDispersionExpm2, MatchesLongDoublePadeInEveryRegime) {
  struct M {
    const char* name;
    double a, b, c, d;
  };
  const M cases[] = {
      {"real distinct", 0.3, 0.5, -0.8, -1.2},
      {"complex pair", 0.1, 1.0, -2.0, 0.05},
      {"double root, Jordan block", -0.4, 0.0, 1.3, -0.4},
      {"near double root", -0.4, 1e-9, 1.3, -0.4},
      {"paper k=0 (A=2.25,B=6.25)", 2.25, 2.25, -6.25, -6.25},
      {"stiff", -50.0, 3.0, 2.0, 0.2},
  };
  double worst = 0;
  for (const M& m : cases) {
    Mat2L J;
    J << m.a, m.b, m.c, m.d;
    for (double t : {0.0, 1e-6, 0.1, 1.0, 7.5}) {
      const Mat2L E = (static_cast<long double>(t) * J).exp();
      const Mat2Value e = expm2(make_mat2(m.a, m.b, m.c, m.d), t);
      const long double scale = E.cwiseAbs().maxCoeff();
      const double err = static_cast<double>(std::max({std::fabs(e.a - E(0, 0)), std::fabs(e.b - E(0, 1)),
                                                       std::fabs(e.c - E(1, 0)), std::fabs(e.d - E(1, 1))}) /
                                             scale);
      worst = std::max(worst, err);
      EXPECT_LE(err, 5e-14) << m.name << " t=" << t;
    }
  }
  std::printf("[ measured ] expm2 max relative error vs long-double Pade: %.3g\n", worst);
}

TEST(TuringDispersionExpm2, DoesNotOverflowWhereTheCoshFormWould) {
  // λ = −2000 and ≈ 1: e^{μt} cosh(st) at t = 1 is 0 · ∞, the result ~e.
  const double a = -2000, b = 1, c = 1, d = 1;
  Mat2L J;
  J << a, b, c, d;
  const Mat2L E = J.exp();
  const Mat2Value e = expm2(make_mat2(a, b, c, d), 1.0);
  EXPECT_TRUE(std::isfinite(e.a) && std::isfinite(e.b) && std::isfinite(e.c) && std::isfinite(e.d));
  EXPECT_NEAR(e.d, static_cast<double>(E(1, 1)), 1e-13 * static_cast<double>(E(1, 1)));
  EXPECT_NEAR(e.b, static_cast<double>(E(0, 1)), 1e-11 * std::fabs(static_cast<double>(E(0, 1))));
}

TEST(TuringDispersionEigen, SlowRootIsAccurateNextToAFastOne) {
  // Turing root ~1e−4 next to ~−4: compared with long-double eigenvalues.
  const Parameters p{2.25, 6.25, 1e-5, 4e-5};
  for (double k2 : {0.0, 0.01, 1.0, 11.9}) {
    const Mat2 m = mode_matrix(p, k2);
    Mat2L J;
    J << m.a, m.b, m.c, m.d;
    Eigen::EigenSolver<Mat2L> es(J);
    long double hi = std::max(es.eigenvalues()(0).real(), es.eigenvalues()(1).real());
    const Eigen2 e = eigenvalues(m);
    // The long-double reference sees entries rounded to double; its own
    // error is ~1e−19 · 6, far below the tolerance.
    EXPECT_NEAR(e.lambda1.real(), static_cast<double>(hi), 1e-15) << k2;
  }
}

TEST(TuringDispersionKappa, GridModesAreTheSpectrumOfTheDenseLaplacian) {
  for (ZBoundary zb : {ZBoundary::kCellMirror, ZBoundary::kNodeMirror}) {
    Grid g;
    g.nx = 5;
    g.ny = 4;
    g.nz = 3;
    g.dx = 0.6;
    g.z_boundary = zb;
    const Eigen::MatrixXd L = test::laplacian(g).cast<double>();
    Eigen::EigenSolver<Eigen::MatrixXd> es(L, false);
    std::vector<double> dense, ours;
    for (const auto& l : es.eigenvalues()) {
      EXPECT_NEAR(l.imag(), 0.0, 1e-10);
      dense.push_back(-l.real());
    }
    for (int mx = 0; mx < g.nx; ++mx)
      for (int my = 0; my < g.ny; ++my)
        for (int mz = 0; mz < g.nz; ++mz) ours.push_back(kappa2(g, mx, my, mz));
    std::sort(dense.begin(), dense.end());
    std::sort(ours.begin(), ours.end());
    ASSERT_EQ(dense.size(), ours.size());
    for (std::size_t i = 0; i < ours.size(); ++i) EXPECT_NEAR(ours[i], dense[i], 1e-10) << to_string(zb);
  }
}

TEST(TuringDispersionRate, FittedRateOfTheExactSolverMatchesTheFastestMode) {
  // Coarse grid so the fastest κ² class (0.2761) is well ahead of the next
  // (0.2246); after ~20 e-folds of their difference one mode shape remains
  // and C̄ grows exactly like e^{λ t}.
  const Parameters p{0.5, 0.75, 0.05, 1.0};
  Grid g;
  g.nx = 4;
  g.ny = 4;
  g.nz = 2;
  const Dispersion d = dispersion(p, g);
  ASSERT_GT(d.rate_nontrivial - d.rate_next, 0.1 * d.rate_nontrivial);
  EXPECT_NEAR(d.kappa2, 2.0, 1e-12);
  const Fields init = random_initial_fields(g, 4);
  RunOptions ro;
  ro.t_end = 400;
  ro.n_out = 400;
  ro.quiet = true;
  const fit::GrowthRate f = pipeline::fit_series_rate(run_exact(p, g, init, ro).series, {});
  ASSERT_TRUE(f.found);
  const double rel = std::fabs(f.rate_ln - d.rate) / d.rate;
  std::printf("[ measured ] fitted %.8f vs dispersion %.8f per time unit (rel %.2e), window [%g, %g]\n",
              f.rate_ln, d.rate, rel, f.t_begin, f.t_end);
  EXPECT_LE(rel, 1e-4);
}

TEST(TuringDispersionRate, PaperGridHomogeneousGrowthIsAMinusB) {
  // A > B, equal diffusivities: J(κ²) = J(0) − D κ² I, so the fastest mode
  // is k = 0 at A − B and every other mode is D κ² slower.
  const Parameters p{1.0, 0.5, 0.5, 0.5};
  const Grid g;  // 20 × 20 × 10
  const Dispersion d = dispersion(p, g);
  EXPECT_DOUBLE_EQ(d.rate, 0.5);
  EXPECT_EQ(d.kappa2, 0.0);
  EXPECT_TRUE(d.onset_paper);
  const Fields init = random_initial_fields(g, 9);
  RunOptions ro;
  ro.t_end = 400;
  ro.n_out = 400;
  ro.quiet = true;
  const fit::GrowthRate f = pipeline::fit_series_rate(run_exact(p, g, init, ro).series, {});
  ASSERT_TRUE(f.found);
  EXPECT_NEAR(f.rate_ln, 0.5, 5e-4);
  EXPECT_NEAR(f.rate_log10 * std::log(10.0), f.rate_ln, 1e-12);
}

// Onset: A·Dc − B·Dp > 0 (B > A). Diffusivities large enough, and a box
// large enough (smallest κ² ≈ 0.04), that growth on the discrete grid is
// decided by the continuum criterion A > B·Dp/Dc = 0.25 here.
struct OnsetCase {
  Parameters p;
  Grid g;
};
OnsetCase onset_case(double A) {
  OnsetCase c;
  c.p = Parameters{A, 1.0, 0.01, 0.04};
  c.g.nx = 32;
  c.g.ny = 4;
  c.g.nz = 2;
  return c;
}

TEST(TuringDispersionOnset, GrowsJustAboveTheBoundary) {
  const OnsetCase c = onset_case(0.26);
  EXPECT_TRUE(onset_predicate(c.p));
  const Dispersion d = dispersion(c.p, c.g);
  EXPECT_TRUE(d.onset_discrete);
  EXPECT_GT(d.rate, 0);
  // The exact run grows by the dispersion rate (no time step: t = 1e6 costs nothing).
  const Fields init = random_initial_fields(c.g, 8);
  RunOptions ro;
  ro.t_end = 1e6;
  ro.n_out = 200;
  ro.quiet = true;
  const RunResult r = run_exact(c.p, c.g, init, ro);
  const double growth = std::log(r.series.mean_abs_C.back() / r.series.mean_abs_C[150]);
  EXPECT_NEAR(growth / (r.series.t.back() - r.series.t[150]), d.rate, 0.02 * d.rate);
}

TEST(TuringDispersionOnset, DoesNotGrowJustBelowTheBoundary) {
  const OnsetCase c = onset_case(0.24);
  EXPECT_FALSE(onset_predicate(c.p));
  const Dispersion d = dispersion(c.p, c.g);
  EXPECT_FALSE(d.onset_discrete);
  EXPECT_LT(d.rate_nontrivial, 0);
  EXPECT_EQ(d.rate, 0.0);  // only the conserved mode is left
  const Fields init = random_initial_fields(c.g, 8);
  RunOptions ro;
  ro.t_end = 1e6;
  ro.n_out = 200;
  ro.quiet = true;
  const RunResult r = run_exact(c.p, c.g, init, ro);
  // C̄ settles on the plateau of the conserved mean and never grows past it.
  for (std::size_t i = 101; i < r.series.t.size(); ++i)
    EXPECT_LE(r.series.mean_abs_C[i], r.series.mean_abs_C[i - 1] * (1 + 1e-12));
  const fit::GrowthRate f = pipeline::fit_series_rate(r.series, {});
  EXPECT_TRUE(!f.found || f.rate_log10 < 0);
}

TEST(TuringDispersionOnset, FiniteGridShiftsTheBoundary) {
  // Just above the continuum boundary the unstable band κ² < (A Dc − B Dp)/(Dp Dc)
  // is narrower than the smallest κ² of a small box: no growth on that grid.
  Parameters p{0.2505, 1.0, 0.01, 0.04};
  Grid g;
  g.nx = 4;
  g.ny = 4;
  g.nz = 2;
  EXPECT_TRUE(onset_predicate(p));
  EXPECT_FALSE(dispersion(p, g).onset_discrete);
  // Homogeneous growth needs no band: A > B grows on any grid.
  p.A = 1.01;
  EXPECT_TRUE(dispersion(p, g).onset_discrete);
}

}  // namespace
}  // namespace selfcharge::turing
