// The non-normal transient of Fig. 5a and the non-normality measures of its
// matrix, checked against closed forms and the Kreiss matrix theorem.
#include <gtest/gtest.h>

#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "selfcharge/turing/dispersion.hpp"
#include "selfcharge/turing/transient.hpp"

namespace selfcharge::turing {
namespace {

TEST(TuringTransient, DipsBeforeItRisesToTheProjectedPlateau) {
  const TransientOptions o;  // the paper's A = 2.25, B = 6.25, 36 points
  const TransientResult r = nonnormal_transient(o);
  ASSERT_EQ(r.t.size(), static_cast<std::size_t>(o.n_out + 1));
  // Dip: the minimum lies strictly inside, below the start and below the end.
  EXPECT_GT(r.t_min, 0.0);
  EXPECT_LT(r.t_min, 0.5);
  EXPECT_LT(r.min_ratio, 0.97);
  EXPECT_GT(r.sum_norm.back(), r.sum_norm.front() * r.min_ratio * 1.01);
  // The initial slope is the mean over the points of uᵀ S u / |u|
  // (S the symmetric part of J), negative here: compare with a difference quotient.
  double slope0 = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      const double P = -1e-6 + 2e-6 * i / 5, C = -1e-6 + 2e-6 * j / 5;
      const double dP = 2.25 * (P + C), dC = -6.25 * (P + C);
      slope0 += (P * dP + C * dC) / std::hypot(P, C);
    }
  EXPECT_LT(slope0, 0);
  TransientOptions early = o;
  early.t_end = 1e-6;
  early.n_out = 2;
  const TransientResult re = nonnormal_transient(early);
  const double h = re.t[1] - re.t[0];
  EXPECT_NEAR((re.sum_norm[1] - re.sum_norm[0]) / h, slope0, 1e-4 * std::fabs(slope0));
  // Plateau: Σ √2 |B P + A C| / (B − A) (projection on the null vector (1, −1)),
  // reached to e^{−4t}: 6e−6 at the plotted t = 3, 1e−21 at t = 12.
  EXPECT_NEAR(r.sum_norm.back(), r.plateau_predicted, 1e-5 * r.plateau_predicted);
  TransientOptions late = o;
  late.t_end = 12;
  const TransientResult rl = nonnormal_transient(late);
  EXPECT_NEAR(rl.sum_norm.back(), rl.plateau_predicted, 1e-13 * rl.plateau_predicted);
  // Eigenvalues 0 and A − B = −4: no exponential growth.
  EXPECT_NEAR(r.lambda1, 0.0, 1e-15);
  EXPECT_NEAR(r.lambda2, -4.0, 1e-14);
  std::printf("[ measured ] transient: min %.4f of start at t = %.4f, plateau %.4f of start\n",
              r.min_ratio, r.t_min, r.sum_norm.back() / r.sum_norm.front());
}

TEST(TuringTransient, NumericalAbscissaIsTheInitialGrowthRateOfTheNorm) {
  const double a = 2.25, b = 2.25, c = -6.25, d = -6.25;
  const double w = numerical_abscissa(a, b, c, d);
  // Closed form: −2 + sqrt(4.25² + 2²).
  EXPECT_NEAR(w, -2.0 + std::sqrt(4.25 * 4.25 + 4.0), 1e-14);
  const double h = 1e-7;
  const Mat2Value E = expm2(make_mat2(a, b, c, d), h);
  EXPECT_NEAR((norm2(E.a, E.b, E.c, E.d) - 1.0) / h, w, 1e-5);
}

TEST(TuringTransient, KreissConstantObeysTheKreissMatrixTheorem) {
  // K ≤ sup_t ‖e^{tJ}‖ ≤ e·N·K (N = 2), Trefethen & Embree (2005), Thm 18.5.
  struct M {
    double a, b, c, d;
  };
  for (const M& m : {M{2.25, 2.25, -6.25, -6.25}, M{-1.0, 10.0, 0.0, -2.0}, M{-0.5, 3.0, -0.2, -0.7}}) {
    const double K = kreiss_constant(m.a, m.b, m.c, m.d);
    double sup = 0;
    for (int k = 0; k <= 20000; ++k) {
      const Mat2Value E = expm2(make_mat2(m.a, m.b, m.c, m.d), 40.0 * k / 20000);
      sup = std::max(sup, norm2(E.a, E.b, E.c, E.d));
    }
    EXPECT_GE(K, 1.0 - 1e-9);
    EXPECT_LE(K, sup * (1 + 1e-6));
    EXPECT_LE(sup, 2.0 * std::exp(1.0) * K);
  }
  // A normal matrix with spectrum in the left half-plane has K = 1.
  EXPECT_NEAR(kreiss_constant(-1.0, 0.0, 0.0, -3.0), 1.0, 1e-6);
}

TEST(TuringTransient, NormIsTheLargestSingularValue) {
  Eigen::Matrix2d M;
  M << 0.3, -1.7, 2.2, 0.9;
  Eigen::JacobiSVD<Eigen::Matrix2d> svd(M);
  EXPECT_NEAR(norm2(0.3, -1.7, 2.2, 0.9), svd.singularValues()(0), 1e-14);
}

}  // namespace
}  // namespace selfcharge::turing
