// From 1000 random starts every fit reaches the global minimum, checked
// against the independent long-double reference (reference_fit.hpp).
#include <gtest/gtest.h>

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "reference_fit.hpp"
#include "selfcharge/fit/exp_decay.hpp"

namespace selfcharge::fit {
namespace {

struct DecayResidual {
  double t, h;
  template <class T>
  bool operator()(const T* p, T* r) const {
    r[0] = T(h) - p[1] - p[2] * exp(-p[0] * T(t));
    return true;
  }
};

// Plain Ceres LM (default options) on all three parameters from `start`:
// the approach the global search replaces.
std::array<double, 3> plain_lm(const std::vector<double>& t, const std::vector<double>& h,
                               std::array<double, 3> p) {
  FLAGS_minloglevel = 2;  // plain LM wanders into overflow; keep its warnings out of the log
  ceres::Problem problem;
  for (std::size_t i = 0; i < t.size(); ++i)
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<DecayResidual, 1, 3>(new DecayResidual{t[i], h[i]}),
        nullptr, p.data());
  ceres::Solver::Options o;
  o.logging_type = ceres::SILENT;
  ceres::Solver::Summary s;
  ceres::Solve(o, &problem, &s);
  return p;
}

TEST(VarProFit, ReachesTheGlobalMinimumFromAnyStart) {
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int ok = 0, plain_ok = 0, total = 0;
  for (int d = 0; d < 10; ++d) {
    const double a = std::exp(std::log(0.2) + U(rng) * std::log(25.0));
    const double h0 = -10 + 60 * U(rng);
    const double h1 = (U(rng) < 0.5 ? -1 : 1) * (5 + 35 * U(rng));
    std::normal_distribution<double> noise(0.0, 0.05 * std::fabs(h1));
    std::vector<double> t(30), h(30);
    for (int i = 0; i < 30; ++i) {
      t[i] = 0.2 * i;
      h[i] = h0 + h1 * std::exp(-a * t[i]) + noise(rng);
    }
    const auto ref = reference::global_minimum(t, h, 1e-4, 1e4);
    const double a_ref = static_cast<double>(ref.a), rss_ref = static_cast<double>(ref.rss);
    for (int s = 0; s < 100; ++s, ++total) {
      const std::array<double, 3> start{std::exp(std::log(1e-3) + U(rng) * std::log(1e6)),
                                        -100 + 200 * U(rng), -100 + 200 * U(rng)};
      ExpDecayOptions o;
      o.initial = start;
      o.profile_ci = false;
      const auto r = fit_exp_decay(t, h, {}, o);
      const bool good = r.converged && std::fabs(r.a_per_s - a_ref) <= 1e-6 * a_ref &&
                        r.rss <= rss_ref * (1 + 1e-9);
      ok += good;
      EXPECT_TRUE(good) << "dataset " << d << " start (" << start[0] << ", " << start[1] << ", "
                        << start[2] << "): a = " << r.a_per_s << " vs " << a_ref
                        << ", rss = " << r.rss << " vs " << rss_ref;
      const auto p = plain_lm(t, h, start);
      const double rss_plain = static_cast<double>(reference::solve_at(t, h, p[0]).rss);
      plain_ok += std::fabs(p[0] - a_ref) <= 1e-6 * a_ref && rss_plain <= rss_ref * (1 + 1e-9);
    }
  }
  std::printf("global minimum reached: VarPro %d/%d, plain Ceres LM from the same starts %d/%d\n",
              ok, total, plain_ok, total);
  EXPECT_EQ(ok, total);
  // The comparison that motivates the method: plain LM does not always get there.
  EXPECT_LT(plain_ok, total);
}

}  // namespace
}  // namespace selfcharge::fit
