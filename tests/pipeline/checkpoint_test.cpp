// checkpoint.h5 of the dem job: every field of the electrostatics' state
// table round-trips exactly (each set to a value of its own, so that two
// fields swapped or one written under another's name would show), and the
// table names every field once.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <set>
#include <string>
#include <variant>

#include "selfcharge/core/error.hpp"
#include "selfcharge/dem/config.hpp"
#include "selfcharge/dem/electrostatics.hpp"
#include "selfcharge/io/h5.hpp"
#include "selfcharge/pipeline/dem.hpp"

namespace selfcharge::pipeline {
namespace {

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

// Field k gets values no other field has: scalars k + 1 (+ 0.25 for doubles),
// vectors of k + 2 entries (a multiple of a 2-D field's columns).
dem::ElectrostaticsState distinct_state() {
  dem::ElectrostaticsState e;
  std::size_t k = 0;
  for (const auto& f : dem::electrostatics_state_fields()) {
    const double base = static_cast<double>(k + 1);
    const std::size_t len = f.columns ? f.columns * (k + 2) : k + 2;
    std::visit(Overloaded{[&](std::int64_t dem::ElectrostaticsState::*m) { e.*m = static_cast<std::int64_t>(base); },
                          [&](std::uint64_t dem::ElectrostaticsState::*m) { e.*m = static_cast<std::uint64_t>(base) + 1000; },
                          [&](double dem::ElectrostaticsState::*m) { e.*m = base + 0.25; },
                          [&](std::vector<double> dem::ElectrostaticsState::*m) {
                            for (std::size_t i = 0; i < len; ++i) (e.*m).push_back(base + 1e-3 * static_cast<double>(i));
                          },
                          [&](std::vector<std::int64_t> dem::ElectrostaticsState::*m) {
                            for (std::size_t i = 0; i < len; ++i) (e.*m).push_back(static_cast<std::int64_t>(100 * k + i));
                          }},
               f.member);
    ++k;
  }
  return e;
}

bool same(const dem::ElectrostaticsState& a, const dem::ElectrostaticsState& b, const dem::ElectrostaticsStateField& f) {
  return std::visit([&](auto m) { return a.*m == b.*m; }, f.member);
}

dem::RunCheckpoint checkpoint_with(const dem::ElectrostaticsState& e) {
  dem::RunCheckpoint cp;
  cp.grains.resize(2);
  cp.charging = true;
  cp.charge_state.electrostatics = e;
  return cp;
}

std::filesystem::path temp_path(const char* name) {
  return std::filesystem::temp_directory_path() / (std::string("selfcharge_ckpt_") + name + ".h5");
}

TEST(DemCheckpoint, EveryElectrostaticsFieldRoundTrips) {
  const dem::DemConfig cfg;
  const auto e = distinct_state();
  const auto path = temp_path("roundtrip");
  write_checkpoint(path, cfg, checkpoint_with(e), {0, 0});
  const dem::RunCheckpoint back = read_checkpoint(path, cfg);
  std::filesystem::remove(path);
  ASSERT_TRUE(back.charging);
  for (const auto& f : dem::electrostatics_state_fields())
    EXPECT_TRUE(same(e, back.charge_state.electrostatics, f)) << f.name;
}

TEST(DemCheckpoint, AResumeUnderAnotherFirstTouchGapIsRefused) {
  // The same config text resolving to another gap (a changed default): the
  // fingerprints agree, the model does not.
  dem::DemConfig cfg;
  const auto path = temp_path("gap");
  write_checkpoint(path, cfg, checkpoint_with(distinct_state()), {0, 0});
  EXPECT_NO_THROW(read_checkpoint(path, cfg));
  dem::DemConfig other = cfg;
  other.charging.separation_gap_rel = 0.05;
  try {
    read_checkpoint(path, other);
    ADD_FAILURE() << "resumed under another first-touch gap";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("first-touch gap 0.25 R"), std::string::npos) << e.what();
  }
  // Another first-touch rule has no gap to disagree on.
  other.charging.first_touch = dem::FirstTouchRule::kEncounter;
  EXPECT_NO_THROW(read_checkpoint(path, other));
  std::filesystem::remove(path);
}

TEST(DemCheckpoint, FieldNamesAreUniqueAndTwoDimensionalFieldsAreWrittenAsRows) {
  std::set<std::string> names;
  for (const auto& f : dem::electrostatics_state_fields()) EXPECT_TRUE(names.insert(f.name).second) << f.name;
  const dem::DemConfig cfg;
  const auto path = temp_path("rows");
  write_checkpoint(path, cfg, checkpoint_with(distinct_state()), {0, 0});
  io::H5Reader r(path);
  for (const auto& f : dem::electrostatics_state_fields())
    if (f.columns) {
      const auto ds = r.read(std::string("/charging/electrostatics/") + f.name);
      ASSERT_EQ(ds.dims.size(), 2u) << f.name;
      EXPECT_EQ(ds.dims[1], f.columns) << f.name;
    }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace selfcharge::pipeline
