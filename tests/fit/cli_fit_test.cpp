// `selfcharge fit CSV [--json]` end to end: exit codes, the JSON object, options.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>
#include <algorithm>

#include "selfcharge/io/json.hpp"

namespace {

struct Run {
  int rc;
  std::string out;
};

Run run(const std::string& args) {
  const std::string cmd = std::string(SELFCHARGE_BIN) + " " + args + " 2>&1";
  Run r{-1, {}};
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int status = pclose(p);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::filesystem::path write_csv(const std::string& name, const std::string& header,
                                double a, int n, double noise_amp) {
  const auto path = std::filesystem::temp_directory_path() / ("selfcharge_fit_cli_" + name);
  std::ofstream f(path);
  f << header << "\n";
  f.precision(17);
  for (int i = 0; i < n; ++i) {
    const double t = 0.2 * i;
    f << t << "," << 20 + 35 * std::exp(-a * t) + noise_amp * std::sin(2.3 * i) << ",0.3\n";
  }
  return path;
}

TEST(FitCli, JsonObjectRecoversRateAndCarriesNewFields) {
  const auto csv = write_csv("ok.csv", "t,h,h_stderr", 1.31, 40, 0.2);
  const auto r = run("fit " + csv.string() + " --json --bootstrap --seed 3");
  ASSERT_EQ(r.rc, 0) << r.out;
  const auto j = selfcharge::io::Json::parse(r.out);
  // Against the synthetic truth a = 1.31, in the fit's own units: within
  // 3 standard errors, and inside the reported 95% interval.
  const double a = j["a_per_s"].get<double>(), se = j["a_stderr"].get<double>();
  EXPECT_GT(se, 0.0);
  EXPECT_LT(std::fabs(a - 1.31), 3 * se) << a << " +/- " << se;
  EXPECT_LE(j["a_ci95"][0].get<double>(), 1.31);
  EXPECT_GE(j["a_ci95"][1].get<double>(), 1.31);
  EXPECT_TRUE(j["weighted"].get<bool>());
  EXPECT_EQ(j["a_ci95_method"], "block_bootstrap");
  EXPECT_TRUE(j.contains("a_ci95_profile"));
  EXPECT_TRUE(j.contains("aicc"));
  EXPECT_TRUE(j.contains("a_stderr_bootstrap"));
  // Deterministic given the seed.
  const auto r2 = run("fit " + csv.string() + " --json --bootstrap --seed 3");
  EXPECT_EQ(r.out, r2.out);
  std::filesystem::remove(csv);
}

TEST(FitCli, ColumnsLossAndTable) {
  const auto csv = write_csv("cols.csv", "time,height,err", 0.8, 30, 0.1);
  const auto r = run("fit " + csv.string() + " --t-col time --h-col height --h-err-col err --loss huber --loss-scale 2");
  ASSERT_EQ(r.rc, 0) << r.out;
  // The table line "a  = VALUE +/- STDERR 1/s": the value against the truth 0.8.
  const auto pos = r.out.find("a  = ");
  ASSERT_NE(pos, std::string::npos) << r.out;
  double a = 0, se = 0;
  ASSERT_EQ(std::sscanf(r.out.c_str() + pos, "a  = %lf +/- %lf", &a, &se), 2) << r.out;
  EXPECT_GT(se, 0.0);
  EXPECT_LT(std::fabs(a - 0.8), 3 * se) << a << " +/- " << se;
  std::filesystem::remove(csv);
}

TEST(FitCli, BadInputExitsTwoWithOneLine) {
  const auto csv = write_csv("bad.csv", "t,h,h_stderr", 1.0, 3, 0.0);  // 3 points
  for (const std::string& args : std::vector<std::string>{
           "fit " + csv.string(), "fit /nonexistent/x.csv", "fit " + csv.string() + " --t-col nope",
        "fit " + csv.string() + " --loss huber --loss-scale -1"}) {
    const auto r = run(args);
    EXPECT_EQ(r.rc, 2) << args << ": " << r.out;
    EXPECT_EQ(r.out.rfind("selfcharge: error: ", 0), 0u) << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  }
  std::filesystem::remove(csv);
}

}  // namespace
