// selfcharge fit CSV [--json]: h(t) = h0 + h1 exp(-a t) from a CSV table
// (docs/contract.md "selfcharge fit"), printed as a table or the JSON fit object.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "cli_util.hpp"
#include "command.hpp"
#include "selfcharge/pipeline/fit_json.hpp"
#include "selfcharge/fit/exp_decay.hpp"
#include "selfcharge/io/table.hpp"

namespace selfcharge::app {
namespace {

struct FitArgs {
  std::string csv;
  bool json = false;
  std::string t_col = "t", h_col = "h", h_err_col = "h_stderr";
  bool no_weights = false;
  std::string loss = "squared";
  double loss_scale = 1.0;
  std::string polish = "ceres";
  bool bootstrap = false;
  int replicates = 400;
  int block_length = 0;
  std::uint64_t seed = 1;
  double a_start = 0;
  bool allow_duplicate_t = false;
};

// Two rows at one time are replicates to some tables and a pasted-twice
// file to others (a superposition series has one row per window): refused
// unless asked for, with both rows named.
void check_distinct_times(const std::string& col, const std::vector<double>& t) {
  std::vector<std::size_t> order(t.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return t[a] < t[b]; });
  for (std::size_t k = 1; k < order.size(); ++k)
    if (t[order[k]] == t[order[k - 1]])
      throw InputError(col + " = " + std::to_string(t[order[k]]) + " appears in data rows " +
                       std::to_string(order[k - 1] + 1) + " and " + std::to_string(order[k] + 1) +
                       "; remove the repeat, or pass --allow-duplicate-t if they are replicates");
}

void run_fit_table(const FitArgs& a);

// Every bad-input message names the file (read_csv's already do).
void run_fit(const FitArgs& a) {
  if (!std::isfinite(a.a_start) || a.a_start < 0)
    throw InputError("--a-start must be a finite rate >= 0 (got " + std::to_string(a.a_start) + ")");
  try {
    run_fit_table(a);
  } catch (const InputError& e) {
    const std::string m = e.what();
    throw InputError(m.find(a.csv) != std::string::npos ? m : a.csv + ": " + m);
  }
}

void run_fit_table(const FitArgs& a) {
  const io::Table table = io::read_csv(a.csv);
  const auto& t = table.column(a.t_col);
  const auto& h = table.column(a.h_col);
  if (!a.allow_duplicate_t) check_distinct_times(a.t_col, t);
  std::vector<double> herr;
  if (table.has(a.h_err_col)) herr = table.column(a.h_err_col);
  fit::ExpDecayOptions o;
  o.use_weights = !a.no_weights;
  o.loss.kind = fit::loss_from_string(a.loss);
  o.loss.scale = a.loss_scale;
  o.polish = a.polish == "ceres"          ? fit::Polish::kCeres
             : a.polish == "tiny-solver" ? fit::Polish::kTinySolver
                                         : fit::Polish::kGaussNewton;
  o.bootstrap.enabled = a.bootstrap;
  o.bootstrap.replicates = a.replicates;
  o.bootstrap.block_length = a.block_length;
  o.bootstrap.seed = a.seed;
  if (a.a_start > 0) o.initial = std::array<double, 3>{a.a_start, 0.0, 0.0};
  {
    const fit::ExpDecayResult r = fit::fit_exp_decay(t, h, herr, o);
    if (a.json) {
      std::cout << pipeline::fit_to_json(r).dump(2) << "\n";
    } else {
      std::cout << r.BriefReport() << "\n";
    }
    std::cout.flush();
    if (!std::cout) throw RuntimeError("cannot write the fit to standard output (closed pipe or full disk?)");
  }
}

const RegisterCommand reg{"fit", 40, [](CLI::App& app) {
  auto args = std::make_shared<FitArgs>();
  auto* sub = app.add_subcommand("fit", "fit h(t) = h0 + h1*exp(-a t) to a CSV table (columns t, h[, h_stderr])");
  sub->add_option("csv", args->csv, "CSV file with a header row")->required();
  sub->add_flag("--json", args->json, "print the JSON fit object instead of a table");
  sub->add_option("--t-col", args->t_col, "time column (s)")->capture_default_str();
  sub->add_option("--h-col", args->h_col, "height column")->capture_default_str();
  sub->add_option("--h-err-col", args->h_err_col,
                  "standard-error column; used as weights 1/err^2 when present")->capture_default_str();
  sub->add_flag("--no-weights", args->no_weights, "ignore the standard-error column");
  sub->add_option("--loss", args->loss, "squared | huber | cauchy")
      ->check(CLI::IsMember({"squared", "huber", "cauchy"}))->capture_default_str();
  sub->add_option("--loss-scale", args->loss_scale,
                  "robust loss scale, in units of h (of standard errors when weighted)")
      ->capture_default_str();
  sub->add_option("--polish", args->polish,
                  "ceres (Ceres LM problem, default) | tiny-solver (ceres::TinySolver, ~3x faster) | "
                  "gauss-newton (Eigen)")
      ->check(CLI::IsMember({"ceres", "tiny-solver", "gauss-newton"}))->capture_default_str();
  sub->add_flag("--bootstrap", args->bootstrap,
                "residual block bootstrap for a's interval (for autocorrelated residuals)");
  sub->add_option("--bootstrap-replicates", args->replicates, "bootstrap refits")->capture_default_str();
  sub->add_option("--block-length", args->block_length, "bootstrap block length in points, 0 = auto")
      ->capture_default_str();
  sub->add_option("--seed", args->seed, "bootstrap seed")->capture_default_str();
  sub->add_flag("--allow-duplicate-t", args->allow_duplicate_t,
                "accept rows that share a time (replicates); refused by default");
  sub->add_option("--a-start", args->a_start, "optional starting guess for a (1/s); the global search runs anyway");
  sub->callback([args] {
    require_positive("--loss-scale", args->loss_scale);
    run_fit(*args);
  });
}};

}  // namespace
}  // namespace selfcharge::app
