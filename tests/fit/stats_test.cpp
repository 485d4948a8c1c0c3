// Statistics helpers against published table values and closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "selfcharge/fit/stats.hpp"

namespace selfcharge::fit {
namespace {

TEST(FitStats, StudentTQuantilesMatchTables) {
  // Closed forms (Shaw, J. Comput. Finance 9(4), 2006): ν = 1 tan(π(p − ½)),
  // ν = 2 (2p − 1)/sqrt(2p(1 − p)), ν = 4 2 sqrt(cos(⅓ arccos √α)/√α − 1),
  // α = 4p(1 − p). These are exact, so the tolerance is rounding.
  auto nu4 = [](double p) {
    const double r = std::sqrt(4 * p * (1 - p));
    return 2 * std::sqrt(std::cos(std::acos(r) / 3) / r - 1);
  };
  EXPECT_NEAR(student_t_quantile(0.975, 1), std::tan(0.475 * std::numbers::pi), 1e-11);
  EXPECT_NEAR(student_t_quantile(0.975, 2), 0.95 / std::sqrt(2 * 0.975 * 0.025), 1e-13);
  EXPECT_NEAR(student_t_quantile(0.975, 4), nu4(0.975), 1e-13);
  EXPECT_NEAR(student_t_quantile(0.995, 4), nu4(0.995), 1e-12);
  // Other ν: scipy.stats.t.ppf 1.10.1, an independent implementation (Boost's
  // inverse incomplete beta), which itself is good to ~1e-10 (it misses the
  // closed forms above by 2e-11 relative); the printed tables agree (2.228
  // for ν = 10, 1.984 for ν = 100).
  EXPECT_NEAR(student_t_quantile(0.975, 3), 3.182446305284263, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.975, 10), 2.2281388519649385, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.975, 27), 2.0518305164802833, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.975, 100), 1.9839715184496334, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.975, 1e7), 1.959964221767205, 1e-9);  // → normal 1.959964
  EXPECT_NEAR(student_t_quantile(0.025, 10), -2.2281388519649385, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.995, 5), 4.032142983557536, 1e-9);
}

TEST(FitStats, StudentTCdfInvertsQuantile) {
  for (double dof : {1.0, 3.0, 7.5, 40.0})
    for (double p : {0.6, 0.9, 0.975, 0.999})
      EXPECT_NEAR(student_t_cdf(student_t_quantile(p, dof), dof), p, 1e-12) << dof << " " << p;
}

TEST(FitStats, DurbinWatsonOfKnownSequences) {
  // Alternating ±1: every difference is 2, DW = 4(n−1)/n; constant: DW = 0.
  std::vector<double> alt(10), cst(10, 1.0);
  for (int i = 0; i < 10; ++i) alt[i] = i % 2 ? 1.0 : -1.0;
  EXPECT_NEAR(durbin_watson(alt), 4.0 * 9 / 10, 1e-15);
  EXPECT_NEAR(durbin_watson(cst), 0.0, 1e-15);
  EXPECT_NEAR(lag1_autocorrelation(alt), -0.9, 1e-15);
}

}  // namespace
}  // namespace selfcharge::fit
