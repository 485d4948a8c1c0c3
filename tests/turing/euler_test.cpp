// The paper's Euler scheme: first-order convergence to the exact solution,
// its stability limit against the eigenvalues of the dense operator, and the
// conservation of B·P + A·C.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

#include "dense_operator.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/pipeline/turing.hpp"
#include "selfcharge/turing/dispersion.hpp"
#include "selfcharge/turing/solvers.hpp"

namespace selfcharge::turing {
namespace {

double max_abs_diff(const Fields& a, const Fields& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.P.size(); ++i)
    m = std::max({m, std::fabs(a.P[i] - b.P[i]), std::fabs(a.C[i] - b.C[i])});
  return m;
}

Grid small_grid() {
  Grid g;
  g.nx = 4;
  g.ny = 4;
  g.nz = 3;
  return g;
}

TEST(TuringEulerConvergence, ConvergesAtFirstOrderToTheExactSolution) {
  // Fig. 5a reaction rates with diffusion that matters: fast (−4) and slow modes.
  const Parameters p{2.25, 6.25, 0.05, 0.2};
  const Grid g = small_grid();
  const Fields init = random_initial_fields(g, 11);
  const double T = 2.0;
  const Fields exact = SpectralSolver(p, g, init).at(T);
  RunOptions ro;
  ro.t_end = T;
  ro.n_out = 1;
  ro.quiet = true;
  std::vector<double> err;
  for (double dt : {0.02, 0.01, 0.005, 0.0025}) {
    EulerOptions eo;
    eo.dt = dt;
    const RunResult r = run_euler(p, g, init, eo, ro);
    ASSERT_EQ(r.snapshots.size(), 1u);
    ASSERT_DOUBLE_EQ(r.snapshots[0].t, T);
    err.push_back(max_abs_diff(r.snapshots[0].fields, exact));
  }
  for (std::size_t k = 1; k < err.size(); ++k) {
    const double order = std::log2(err[k - 1] / err[k]);
    std::printf("[ measured ] Euler error %.3e -> %.3e, observed order %.4f\n", err[k - 1], err[k], order);
    EXPECT_NEAR(order, 1.0, 0.05);
  }
}

double dense_euler_limit(const Parameters& p, const Grid& g, Eigen::VectorXcd* ev_out) {
  const test::MatrixL ML = test::system_matrix(p, g);
  const Eigen::MatrixXd M = ML.cast<double>();
  Eigen::EigenSolver<Eigen::MatrixXd> es(M, false);
  *ev_out = es.eigenvalues();
  double lim = std::numeric_limits<double>::infinity();
  for (const auto& l : *ev_out)
    if (l.real() < -1e-10) lim = std::min(lim, -2.0 * l.real() / std::norm(l));
  return lim;
}

TEST(TuringEulerStability, LimitMatchesEigenvaluesOfTheDenseOperator) {
  const Grid g = small_grid();
  for (const Parameters& p : {Parameters{2.25, 6.25, 0.05, 0.2}, Parameters{1.0, 1.0, 0.5, 0.01},
                              Parameters{0.5, 0.8, 0.05, 0.3}}) {
    Eigen::VectorXcd ev;
    const double dense = dense_euler_limit(p, g, &ev);
    const double lim = euler_dt_limit(p, g);
    EXPECT_NEAR(lim, dense, 1e-9 * dense);
    // Just inside, no decaying eigenvalue is amplified; just outside, one is.
    auto max_decaying_factor = [&](double dt) {
      double m = 0;
      for (const auto& l : ev)
        if (l.real() < -1e-10) m = std::max(m, std::abs(1.0 + dt * l));
      return m;
    };
    EXPECT_LE(max_decaying_factor(lim * (1 - 1e-9)), 1.0 + 1e-12);
    EXPECT_GT(max_decaying_factor(lim * (1 + 1e-6)), 1.0);
  }
}

TEST(TuringEulerStability, PaperTransientParametersSitAtTheEdgeForDtHalf) {
  // Diffusion-free: eigenvalues 0 and A − B = −4, limit 2 / (B − A) = 0.5
  // (docs/design.md §5), i.e. exactly the paper's dt.
  const Parameters p{2.25, 6.25, 0.0, 0.0};
  EXPECT_DOUBLE_EQ(euler_dt_limit(p, Grid{}), 0.5);
}

TEST(TuringEulerStability, RefusesBeyondTheLimitUnlessAllowed) {
  const Parameters p{2.25, 6.25, 1e-5, 4e-5};  // with diffusion the limit drops just below 0.5
  const Grid g = small_grid();
  const double lim = euler_dt_limit(p, g);
  ASSERT_LT(lim, 0.5);
  const Fields init = random_initial_fields(g, 1);
  RunOptions ro;
  ro.t_end = 5;
  ro.quiet = true;
  EulerOptions eo;
  eo.dt = 0.5;
  try {
    (void)run_euler(p, g, init, eo, ro);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("stability limit"), std::string::npos) << msg;
    EXPECT_NE(msg.find("0.4999"), std::string::npos) << msg;
    EXPECT_NE(e.marked().find("{allow_unstable}"), std::string::npos) << msg;
  }
  eo.allow_unstable = true;
  const RunResult r = run_euler(p, g, init, eo, ro);
  EXPECT_FALSE(r.euler_stable);
  EXPECT_DOUBLE_EQ(r.dt_limit, lim);
}

TEST(TuringEulerConservation, MeanOfBPPlusACIsConservedByBothSolvers) {
  // Column sums of the discrete Laplacian vanish (mirror ghosts give zero
  // boundary flux), so d/dt Σ(B P + A C) = Σ(B A − A B)(P + C) = 0.
  for (ZBoundary zb : {ZBoundary::kCellMirror, ZBoundary::kNodeMirror}) {
    Grid g;
    g.nx = 6;
    g.ny = 5;
    g.nz = 4;
    g.z_boundary = zb;
    const Parameters p{0.5, 0.75, 0.05, 1.0};
    const Fields init = random_initial_fields(g, 5);
    RunOptions ro;
    ro.t_end = 60;
    ro.n_out = 30;
    ro.quiet = true;
    EulerOptions eo;
    eo.dt = 0.05;
    for (const RunResult& r : {run_exact(p, g, init, ro), run_euler(p, g, init, eo, ro)}) {
      const double c0 = r.series.conserved.front();
      const double grown = *std::max_element(r.series.mean_abs_C.begin(), r.series.mean_abs_C.end());
      ASSERT_GT(grown, 1e3 * r.series.mean_abs_C.front()) << "pattern should grow meanwhile";
      for (double c : r.series.conserved)
        EXPECT_NEAR(c, c0, 1e-15 * grown * static_cast<double>(g.cells())) << r.solver << " " << to_string(zb);
    }
  }
}

TEST(TuringEulerRate, FittedEulerRateIsTheDiscreteAmplificationFactor) {
  // Euler multiplies each mode by (I + dt J) per step, so its growth rate is
  // ln|1 + dt λ| / dt, not λ: at dt = 0.1 here ≈ 0.2723 instead of 0.2761.
  const Parameters p{0.5, 0.75, 0.05, 1.0};
  Grid g;
  g.nx = 4;
  g.ny = 4;
  g.nz = 2;
  const Fields init = random_initial_fields(g, 2);
  EulerOptions eo;
  eo.dt = 0.1;
  ASSERT_LT(eo.dt, euler_dt_limit(p, g));
  double expected = -1e300;
  for (int mx = 0; mx < g.nx; ++mx)
    for (int my = 0; my < g.ny; ++my)
      for (int mz = 0; mz < g.nz; ++mz) {
        const Eigen2 e = eigenvalues(mode_matrix(p, kappa2(g, mx, my, mz)));
        for (auto l : {e.lambda1, e.lambda2})
          if (!(mx == 0 && my == 0 && mz == 0 && std::abs(l) < 1e-12))
            expected = std::max(expected, std::log(std::abs(1.0 + eo.dt * l)) / eo.dt);
      }
  RunOptions ro;
  ro.t_end = 400;
  ro.n_out = 400;
  ro.quiet = true;
  const RunResult r = run_euler(p, g, init, eo, ro);
  const fit::GrowthRate f = pipeline::fit_series_rate(r.series, {});
  ASSERT_TRUE(f.found);
  EXPECT_NEAR(f.rate_ln, expected, 1e-3 * expected);
  const double exact_rate = dispersion(p, g).rate;
  EXPECT_GT(std::fabs(f.rate_ln - exact_rate), 5e-3 * exact_rate);  // Euler's bias is visible
}

}  // namespace
}  // namespace selfcharge::turing
