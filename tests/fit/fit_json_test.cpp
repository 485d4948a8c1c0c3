// The fit object (docs/contract.md): exactly the contract keys first, in order,
// with the values of the result; extra keys after them.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "selfcharge/pipeline/fit_json.hpp"
#include "selfcharge/fit/exp_decay.hpp"

namespace selfcharge::pipeline {
namespace {

TEST(FitJson, ContractKeysFirstAndValuesMatch) {
  std::vector<double> t, h;
  for (int i = 0; i < 25; ++i) {
    t.push_back(0.2 * i);
    h.push_back(20 + 35 * std::exp(-1.31 * t.back()) + 0.3 * std::sin(3.7 * i));
  }
  const auto r = fit::fit_exp_decay(t, h);
  const io::Json j = fit_to_json(r);
  const std::vector<std::string> contract{"converged", "a_per_s", "a_stderr", "a_ci95", "h0", "h1",
                                          "h0_stderr", "h1_stderr", "rss", "r2", "dof",
                                          "durbin_watson", "warnings"};
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  ASSERT_GE(keys.size(), contract.size());
  for (std::size_t k = 0; k < contract.size(); ++k) EXPECT_EQ(keys[k], contract[k]);
  EXPECT_EQ(j["converged"].get<bool>(), r.converged);
  EXPECT_EQ(j["a_per_s"].get<double>(), r.a_per_s);
  EXPECT_EQ(j["a_ci95"][0].get<double>(), r.a_ci95[0]);
  EXPECT_EQ(j["a_ci95"][1].get<double>(), r.a_ci95[1]);
  EXPECT_EQ(j["dof"].get<int>(), 22);
  EXPECT_TRUE(j["warnings"].is_array());
  EXPECT_EQ(j["a_ci95_profile"].size(), 2u);
  EXPECT_EQ(j["aicc"].get<double>(), r.aicc);
  // AICc by its definition (k = 4: a, h0, h1, σ²).
  const double n = 25, k = 4;
  EXPECT_NEAR(r.aicc, n * std::log(r.rss / n) + 2 * k + 2 * k * (k + 1) / (n - k - 1), 1e-12);
}

TEST(FitJson, NonFiniteValuesBecomeNull) {
  std::vector<double> t, h;
  for (int i = 0; i < 20; ++i) {
    t.push_back(1e4 + 0.2 * i);  // h1 at t = 0 overflows
    h.push_back(3 + 5 * std::exp(-2.0 * (t.back() - 1e4)));
  }
  // Serialised (nlohmann writes non-finite numbers as null) and read back.
  const io::Json j = io::Json::parse(fit_to_json(fit::fit_exp_decay(t, h)).dump());
  EXPECT_TRUE(j["h1"].is_null());
  EXPECT_NEAR(j["h1_at_t_ref"].get<double>(), 5.0, 1e-8);
  EXPECT_FALSE(j["warnings"].empty());
}

}  // namespace
}  // namespace selfcharge::pipeline
