// The exact FFT/DCT solver against an independent oracle: the dense matrix
// exponential of the whole discretised system (Eigen unsupported
// MatrixFunctions, scaling-and-squaring Padé, in long double).
#include <gtest/gtest.h>

#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "dense_operator.hpp"
#include "selfcharge/turing/solvers.hpp"

namespace selfcharge::turing {
namespace {

using test::MatrixL;
using test::VectorL;

struct Case {
  const char* name;
  Parameters p;
  Grid g;
};

double max_rel_error(const Fields& got, const VectorL& want) {
  const VectorL v = test::stack(got);
  return static_cast<double>((v - want).cwiseAbs().maxCoeff() / want.cwiseAbs().maxCoeff());
}

void check_against_dense_expm(const Case& c, std::initializer_list<double> times, double* worst) {
  const Fields init = random_initial_fields(c.g, 7);
  const MatrixL M = test::system_matrix(c.p, c.g);
  const VectorL u0 = test::stack(init);
  SpectralSolver s(c.p, c.g, init);
  for (double t : times) {
    const MatrixL E = (static_cast<long double>(t) * M).exp();
    const double err = max_rel_error(s.at(t), E * u0);
    *worst = std::max(*worst, err);
    EXPECT_LE(err, 1e-12) << c.name << " at t = " << t;
  }
}

TEST(TuringExact, MatchesDenseMatrixExponentialOnSmallGrid) {
  // 4 × 4 × 3 grid, 96 unknowns; diffusivities large enough that every mode
  // moves differently, covering decay, Turing growth and complex pairs.
  Grid g;
  g.nx = 4;
  g.ny = 4;
  g.nz = 3;
  g.dx = 0.8;
  Grid g_node = g;
  g_node.z_boundary = ZBoundary::kNodeMirror;
  Grid g_odd = g;
  g_odd.nx = 5;
  g_odd.ny = 3;
  const Case cases[] = {
      {"turing", {0.5, 0.8, 0.05, 0.3}, g},
      {"turing-node-mirror", {0.5, 0.8, 0.05, 0.3}, g_node},
      {"odd-sizes", {0.5, 0.8, 0.05, 0.3}, g_odd},
      {"homogeneous-growth", {0.9, 0.4, 0.1, 0.1}, g},
      {"oscillatory (Dp > Dc)", {1.0, 1.0, 0.5, 0.01}, g},
      {"paper Fig.5a reaction", {2.25, 6.25, 1e-5, 4e-5}, g},
  };
  double worst = 0;
  for (const Case& c : cases) check_against_dense_expm(c, {0.0, 0.3, 2.0, 15.0}, &worst);
  std::printf("[ measured ] max relative error exact vs dense expm: %.3g\n", worst);
}

TEST(TuringExact, EulerStepIsTheOperatorTheSpectralSolverDiagonalises) {
  // Column j of M is euler_step(e_j, dt = 1) − e_j: the Euler code's stencil,
  // compared with the independently assembled matrix of the dense oracle.
  for (ZBoundary zb : {ZBoundary::kCellMirror, ZBoundary::kNodeMirror}) {
    Grid g;
    g.nx = 4;
    g.ny = 3;
    g.nz = 3;
    g.dx = 0.7;
    g.z_boundary = zb;
    const Parameters p{0.5, 0.8, 0.05, 0.3};
    const MatrixL M = test::system_matrix(p, g);
    const std::size_t n = g.cells();
    double worst = 0;
    Fields e, out;
    for (std::size_t j = 0; j < 2 * n; ++j) {
      e.P.assign(n, 0.0);
      e.C.assign(n, 0.0);
      (j < n ? e.P[j] : e.C[j - n]) = 1.0;
      euler_step(p, g, 1.0, e, out);
      for (std::size_t i = 0; i < 2 * n; ++i) {
        const double col = (i < n ? out.P[i] : out.C[i - n]) - (i == j ? 1.0 : 0.0);
        worst = std::max(worst, std::fabs(col - static_cast<double>(M(static_cast<Eigen::Index>(i),
                                                                       static_cast<Eigen::Index>(j)))));
      }
    }
    EXPECT_LE(worst, 1e-14) << to_string(zb);
  }
}

TEST(TuringExact, ResultDoesNotDependOnSolverInstanceOrCallOrder) {
  Grid g;
  g.nx = 6;
  g.ny = 6;
  g.nz = 4;
  const Parameters p{0.5, 0.8, 0.05, 0.3};
  const Fields init = random_initial_fields(g, 3);
  SpectralSolver a(p, g, init), b(p, g, init);
  const Fields late = a.at(10.0);
  (void)a.at(1.0);
  const Fields late_b = b.at(10.0);
  EXPECT_EQ(late.P, late_b.P);
  EXPECT_EQ(late.C, late_b.C);
  // at(0) gives back the initial condition (forward/backward transform pair).
  const Fields zero = a.at(0.0);
  for (std::size_t i = 0; i < g.cells(); ++i) {
    EXPECT_NEAR(zero.P[i], init.P[i], 1e-16);
    EXPECT_NEAR(zero.C[i], init.C[i], 1e-16);
  }
}

}  // namespace
}  // namespace selfcharge::turing
