// NIST StRD nonlinear regression: Misra1a and BoxBOD, y = b1 (1 − e^{−b2 x}).
// Certified parameters and standard deviations (computed by NIST in 128-bit
// arithmetic) are the independent truth; the data files carry their source.
#include <gtest/gtest.h>

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "selfcharge/fit/varpro.hpp"

namespace selfcharge::fit {
namespace {

struct NistProblem {
  std::vector<double> x, y;
  std::array<std::array<double, 2>, 2> start{};  // start[s][param]
  std::array<double, 2> cert{}, cert_sd{};
  double cert_rss = 0;
};

// Parses the NIST .dat layout: "b1 = start1 start2 certified sd" lines, the
// "Residual Sum of Squares:" line, and "y x" pairs after the "Data:   y" line.
NistProblem read_nist(const std::string& name) {
  std::ifstream in(std::string(SELFCHARGE_TEST_DATA) + "/nist/" + name);
  EXPECT_TRUE(in.good()) << name;
  NistProblem p;
  std::string line;
  bool data = false;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string w0, w1;
    if (data) {
      double y, x;
      if (ls >> y >> x) {
        p.y.push_back(y);
        p.x.push_back(x);
      }
      continue;
    }
    if (line.rfind("Data:   y", 0) == 0) {
      data = true;
      continue;
    }
    if (line.rfind("Residual Sum of Squares:", 0) == 0) {
      p.cert_rss = std::stod(line.substr(line.find(':') + 1));
      continue;
    }
    ls >> w0 >> w1;
    if ((w0 == "b1" || w0 == "b2") && w1 == "=") {
      const int k = w0 == "b1" ? 0 : 1;
      ls >> p.start[0][k] >> p.start[1][k] >> p.cert[k] >> p.cert_sd[k];
    }
  }
  return p;
}

// Log relative error, the StRD accuracy measure: the number of correct digits.
double lre(double est, double cert) {
  const double rel = std::fabs(est - cert) / std::fabs(cert);
  return rel == 0 ? 16.0 : -std::log10(rel);
}

double rss_at(const NistProblem& p, double b1, double b2) {
  double s = 0;
  for (std::size_t i = 0; i < p.x.size(); ++i) {
    const double r = p.y[i] - b1 * (1 - std::exp(-b2 * p.x[i]));
    s += r * r;
  }
  return s;
}

class NistStrd : public ::testing::TestWithParam<const char*> {};

TEST_P(NistStrd, DataFileReproducesCertifiedResidualSumOfSquares) {
  const auto p = read_nist(GetParam());
  ASSERT_GT(p.x.size(), 5u);
  EXPECT_NEAR(rss_at(p, p.cert[0], p.cert[1]) / p.cert_rss, 1.0, 1e-9);
}

TEST_P(NistStrd, CertifiedParametersAndStandardDeviationsFromBothStarts) {
  const auto p = read_nist(GetParam());
  const ExpRiseBasis basis;
  const double xmin = p.x.front(), xmax = p.x.back();
  for (Polish polish : {Polish::kCeres, Polish::kGaussNewton, Polish::kTinySolver}) {
    for (int s = 0; s < 2; ++s) {
      SeparableFitOptions o;
      o.theta_grid_min = 1e-4 / xmax;
      o.theta_grid_max = 200.0 / xmin;
      o.theta_start = p.start[s][1];
      o.polish = polish;
      const auto r = fit_separable(basis, p.x, p.y, {}, o);
      SCOPED_TRACE(std::string(GetParam()) + " start " + std::to_string(s + 1) + " " +
                   to_string(polish));
      ASSERT_TRUE(r.converged) << r.message;
      ASSERT_EQ(r.status, SeparableStatus::kConverged);
      const double b1 = r.linear[0], b2 = r.theta;
      const double sd_b2 = std::sqrt(r.covariance[0]), sd_b1 = std::sqrt(r.covariance[3]);
      EXPECT_GE(lre(b1, p.cert[0]), 6.0) << b1;
      EXPECT_GE(lre(b2, p.cert[1]), 6.0) << b2;
      EXPECT_GE(lre(sd_b1, p.cert_sd[0]), 6.0) << sd_b1;
      EXPECT_GE(lre(sd_b2, p.cert_sd[1]), 6.0) << sd_b2;
      EXPECT_GE(lre(r.rss, p.cert_rss), 6.0) << r.rss;
      RecordProperty(std::string("lre_") + (s ? "s2_" : "s1_") + to_string(polish),
                     std::to_string(std::min({lre(b1, p.cert[0]), lre(b2, p.cert[1]),
                                              lre(sd_b1, p.cert_sd[0]), lre(sd_b2, p.cert_sd[1])})));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Files, NistStrd, ::testing::Values("Misra1a.dat", "BoxBOD.dat"),
                         [](const ::testing::TestParamInfo<const char*>& param_info) {
                           std::string n = param_info.param;
                           return n.substr(0, n.find('.'));
                         });

// The reason for the global search: Ceres' LM with default options, started
// at BoxBOD's first NIST start (b1 = 1, b2 = 1), does not reach the
// certified minimum (b2 runs off and b1 with it; Ceres' own NIST table lists
// BoxBOD start 1 among its failures). The VarPro fit above does.
struct BoxBodResidual {
  double x, y;
  template <class T>
  bool operator()(const T* b, T* r) const {
    r[0] = T(y) - b[0] * (T(1) - exp(-b[1] * T(x)));
    return true;
  }
};

TEST(NistStrdBoxBod, PlainCeresLevenbergMarquardtFailsFromStartOne) {
  const auto p = read_nist("BoxBOD.dat");
  double b[2] = {p.start[0][0], p.start[0][1]};
  FLAGS_minloglevel = 2;  // its excursions into overflow would fill the log
  ceres::Problem problem;
  for (std::size_t i = 0; i < p.x.size(); ++i)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<BoxBodResidual, 1, 2>(
                                 new BoxBodResidual{p.x[i], p.y[i]}),
                             nullptr, b);
  ceres::Solver::Options o;  // defaults: LM, DENSE_QR for this size
  o.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem, &summary);
  const double rss = rss_at(p, b[0], b[1]);
  EXPECT_GT(rss / p.cert_rss, 1.01) << "b = (" << b[0] << ", " << b[1] << ")";
}

}  // namespace
}  // namespace selfcharge::fit
