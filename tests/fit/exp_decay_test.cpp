// fit_exp_decay against exact models (the analytic solution is the truth).
#include <gtest/gtest.h>

#include <cmath>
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
  for (Polish polish : {Polish::kCeres, Polish::kGaussNewton}) {
    const auto t = linspace(0, 6, 30);
    const auto h = exact(t, 1.31, 20.0, 35.0);
    ExpDecayOptions o;
    o.polish = polish;
    const auto r = fit_exp_decay(t, h, {}, o);
    EXPECT_TRUE(r.converged);
    EXPECT_NEAR(r.a_per_s, 1.31, 1e-8 * 1.31);
    EXPECT_NEAR(r.h0, 20.0, 1e-8 * 20);
    EXPECT_NEAR(r.h1, 35.0, 1e-8 * 35);
    EXPECT_LT(r.rss, 1e-20);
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

}  // namespace
}  // namespace selfcharge::fit
