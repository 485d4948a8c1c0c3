// The measurement reader of `selfcharge compare --measured PATH`.
#include "harness_util.hpp"
#include "selfcharge/compare/compare.hpp"

namespace selfcharge::fuzz {

Outcome run_measurement(Bytes data) {
  const auto path = scratch_dir() / "summary.json";
  write_file(path, data);
  try {
    const compare::Measurement m = compare::read_measurement(path);
    (void)compare::difference(m, m);
    return Outcome::kAccepted;
  } catch (const InputError& e) {
    return rejected(e);
  }
}

}  // namespace selfcharge::fuzz
