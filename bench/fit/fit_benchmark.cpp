// Speed against error for the exponential-decay fit.
//
// One set of datasets, every method: 100 noisy h0 + h1 e^{−a t} series of 30
// points (a log-uniform in [0.3, 3] 1/s, σ = 0.5), fitted by
//   - naive Ceres LM on (a, h0, h1) from the fixed start (1, 1, 1), with
//     ceres::Covariance (what one writes without the global search),
//   - VarPro + Ceres LM (Polish::kCeres, the reference polish), covariance,
//     with and without the profile-likelihood interval,
//   - VarPro + Gauss–Newton in Eigen (Polish::kGaussNewton), covariance,
//   - VarPro + ceres::TinySolver (Polish::kTinySolver, fit_exp_decay's
//     default), covariance, with and without the profile interval,
//   - scipy.optimize.curve_fit from p0 = (1, 1, 1) when /usr/bin/python3 has
//     scipy (bench/fit/scipy_curve_fit.py).
// Google Benchmark times one fit per iteration (median of 5 repetitions);
// the error of a is measured once per method against the long-double
// reference (tests/fit/reference_fit.hpp), outside the timed loop, so a
// method that is fast and wrong shows as wrong. A markdown table closes the run.
#include <benchmark/benchmark.h>
#include <ceres/ceres.h>
#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include "reference_fit.hpp"
#include "selfcharge/fit/exp_decay.hpp"

namespace {

using namespace selfcharge::fit;

struct Dataset {
  std::vector<double> t, h;
  double a_ref = 0;
};

const std::vector<Dataset>& datasets() {
  static const std::vector<Dataset> sets = [] {
    std::vector<Dataset> v;
    std::mt19937_64 rng(31415);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    std::normal_distribution<double> noise(0.0, 0.5);
    for (int d = 0; d < 100; ++d) {
      Dataset s;
      const double a = std::exp(std::log(0.3) + U(rng) * std::log(10.0));
      const double h0 = 10 + 20 * U(rng), h1 = 20 + 20 * U(rng);
      for (int i = 0; i < 30; ++i) {
        s.t.push_back(0.2 * i);
        s.h.push_back(h0 + h1 * std::exp(-a * s.t.back()) + noise(rng));
      }
      s.a_ref = static_cast<double>(reference::global_minimum(s.t, s.h, 1e-3, 1e3).a);
      v.push_back(std::move(s));
    }
    return v;
  }();
  return sets;
}

struct DecayResidual {
  double t, h;
  template <class T>
  bool operator()(const T* p, T* r) const {
    r[0] = T(h) - p[1] - p[2] * exp(-p[0] * T(t));
    return true;
  }
};

// Naive: Ceres LM from (1, 1, 1), then its covariance scaled by s².
double naive_ceres(const Dataset& s, std::array<double, 9>* cov) {
  std::array<double, 3> p{1.0, 1.0, 1.0};
  ceres::Problem problem;
  for (std::size_t i = 0; i < s.t.size(); ++i)
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<DecayResidual, 1, 3>(new DecayResidual{s.t[i], s.h[i]}),
        nullptr, p.data());
  ceres::Solver::Options o;
  o.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem, &summary);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance c(co);
  std::vector<std::pair<const double*, const double*>> blocks{{p.data(), p.data()}};
  if (c.Compute(blocks, &problem)) {
    c.GetCovarianceBlock(p.data(), p.data(), cov->data());
    const double s2 = 2 * summary.final_cost / static_cast<double>(s.t.size() - 3);
    for (double& v : *cov) v *= s2;
  }
  return p[0];
}

ExpDecayOptions varpro_options(Polish polish, bool profile) {
  ExpDecayOptions o;
  o.polish = polish;
  o.profile_ci = profile;
  return o;
}

struct Method {
  std::string name;
  std::function<double(const Dataset&)> fit;  // returns a
};

const std::vector<Method>& methods() {
  static const std::vector<Method> m{
      {"naive Ceres LM, start (1,1,1), covariance",
       [](const Dataset& s) {
         std::array<double, 9> cov{};
         return naive_ceres(s, &cov);
       }},
      {"VarPro + Ceres LM, covariance",
       [](const Dataset& s) {
         return fit_exp_decay(s.t, s.h, {}, varpro_options(Polish::kCeres, false)).a_per_s;
       }},
      {"VarPro + Ceres LM, covariance + profile CI (default before TinySolver)",
       [](const Dataset& s) {
         return fit_exp_decay(s.t, s.h, {}, varpro_options(Polish::kCeres, true)).a_per_s;
       }},
      {"VarPro + Gauss-Newton, covariance",
       [](const Dataset& s) {
         return fit_exp_decay(s.t, s.h, {}, varpro_options(Polish::kGaussNewton, false)).a_per_s;
       }},
      {"VarPro + Gauss-Newton, covariance + profile CI",
       [](const Dataset& s) {
         return fit_exp_decay(s.t, s.h, {}, varpro_options(Polish::kGaussNewton, true)).a_per_s;
       }},
      {"VarPro + TinySolver, covariance",
       [](const Dataset& s) {
         return fit_exp_decay(s.t, s.h, {}, varpro_options(Polish::kTinySolver, false)).a_per_s;
       }},
      {"VarPro + TinySolver, covariance + profile CI (default)",
       [](const Dataset& s) {
         return fit_exp_decay(s.t, s.h, {}, varpro_options(Polish::kTinySolver, true)).a_per_s;
       }},
  };
  return m;
}

void BM_Fit(benchmark::State& state) {
  const auto& method = methods()[static_cast<std::size_t>(state.range(0))];
  const auto& sets = datasets();
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(method.fit(sets[k]));
    k = (k + 1) % sets.size();
  }
  state.SetLabel(method.name);
}

// Records the median aggregate of each benchmark for the closing table.
class TableReporter : public benchmark::ConsoleReporter {
 public:
  // Colours only on a terminal (a file of results stays plain text).
  TableReporter() : ConsoleReporter(isatty(fileno(stdout)) ? OO_Defaults : OO_Tabular) {}
  std::map<int64_t, double> median_us;
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs)
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name == "median") {
        const std::string name = r.benchmark_name();
        const auto slash = name.find('/');
        const int64_t idx = std::stoll(name.substr(slash + 1));
        median_us[idx] = r.GetAdjustedCPUTime();  // CPU time, in the run's unit (µs)
      }
    ConsoleReporter::ReportRuns(runs);
  }
};

struct ErrorStats {
  double median = 0, max = 0, success = 0, basin = 0;
};

ErrorStats errors_of(const Method& m) {
  std::vector<double> e;
  for (const auto& s : datasets()) e.push_back(std::fabs(m.fit(s) - s.a_ref) / s.a_ref);
  ErrorStats st;
  std::vector<double> sorted = e;
  std::sort(sorted.begin(), sorted.end());
  st.median = sorted[sorted.size() / 2];
  st.max = sorted.back();
  st.success = static_cast<double>(std::count_if(e.begin(), e.end(), [](double v) { return v < 1e-6; })) /
               static_cast<double>(e.size());
  st.basin = static_cast<double>(std::count_if(e.begin(), e.end(), [](double v) { return v < 1e-3; })) /
             static_cast<double>(e.size());
  return st;
}

}  // namespace

int main(int argc, char** argv) {
  FLAGS_minloglevel = 2;  // the naive LM's excursions into overflow would fill the log
  for (std::size_t i = 0; i < methods().size(); ++i)
    benchmark::RegisterBenchmark("BM_Fit", BM_Fit)
        ->Arg(static_cast<int64_t>(i))
        ->Unit(benchmark::kMicrosecond)
        ->Repetitions(5)
        ->ReportAggregatesOnly(true);
  benchmark::Initialize(&argc, argv);
  TableReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);

  // scipy, on the same datasets with the same reference.
  std::string scipy_json;
  {
    const auto csv = std::filesystem::temp_directory_path() / "selfcharge_fit_benchmark.csv";
    std::ofstream out(csv);
    out << "dataset,t,h,a_ref\n";
    out.precision(17);
    for (std::size_t d = 0; d < datasets().size(); ++d)
      for (std::size_t i = 0; i < datasets()[d].t.size(); ++i)
        out << d << "," << datasets()[d].t[i] << "," << datasets()[d].h[i] << ","
            << datasets()[d].a_ref << "\n";
    out.close();
    const std::string cmd = std::string("/usr/bin/python3 ") + SELFCHARGE_SCIPY_SCRIPT + " " +
                            csv.string() + " 2>/dev/null";
    if (FILE* p = popen(cmd.c_str(), "r")) {
      char buf[4096];
      while (std::fgets(buf, sizeof buf, p)) scipy_json += buf;
      pclose(p);
    }
    std::filesystem::remove(csv);
  }

  const double ref_us = reporter.median_us.count(1) ? reporter.median_us[1] : 0;
  std::printf("\n| method | median CPU µs/fit | time / VarPro+Ceres | median rel. error of a | max rel. error | within 1e-6 | within 1e-3 |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|\n");
  for (std::size_t i = 0; i < methods().size(); ++i) {
    const auto it = reporter.median_us.find(static_cast<int64_t>(i));
    if (it == reporter.median_us.end()) continue;  // filtered out
    const auto e = errors_of(methods()[i]);
    std::printf("| %s | %.1f | %.2f | %.1e | %.1e | %.0f%% | %.0f%% |\n", methods()[i].name.c_str(),
                it->second, ref_us > 0 ? it->second / ref_us : 0.0, e.median, e.max,
                100 * e.success, 100 * e.basin);
  }
  if (!scipy_json.empty()) {
    auto num = [&](const std::string& key) {
      const auto p = scipy_json.find("\"" + key + "\":");
      return p == std::string::npos ? NAN : std::atof(scipy_json.c_str() + p + key.size() + 3);
    };
    const double us = num("median_us");
    std::printf("| scipy curve_fit, p0 (1,1,1), covariance | %.1f | %.2f | %.1e | %.1e | %.0f%% | %.0f%% |\n",
                us, ref_us > 0 ? us / ref_us : 0.0, num("median_rel_error"), num("max_rel_error"),
                100 * num("success"), 100 * num("basin"));
  } else {
    std::printf("(scipy not available to /usr/bin/python3: curve_fit row skipped)\n");
  }
  std::printf("\n100 datasets, N = 30, a log-uniform in [0.3, 3] 1/s, sigma = 0.5; error against the "
              "long-double reference minimum.\n");
  return 0;
}
