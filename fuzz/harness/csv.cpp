// The CSV reader and fit of `selfcharge fit CSV` (app/cmd_fit.cpp).
#include "harness_util.hpp"
#include "selfcharge/fit/exp_decay.hpp"
#include "selfcharge/io/table.hpp"

namespace selfcharge::fuzz {

Outcome run_csv(Bytes data) {
  const auto path = scratch_dir() / "input.csv";
  write_file(path, data);
  try {
    const io::Table table = io::read_csv(path);
    if (!table.has("t") || !table.has("h")) return Outcome::kAccepted;
    std::vector<double> herr;
    if (table.has("h_stderr")) herr = table.column("h_stderr");
    (void)fit::fit_exp_decay(table.column("t"), table.column("h"), herr, fit::ExpDecayOptions{});
    return Outcome::kAccepted;
  } catch (const InputError& e) {
    return rejected(e);
  }
}

}  // namespace selfcharge::fuzz
