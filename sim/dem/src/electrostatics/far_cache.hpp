#pragma once
// The far cache's row layout. A refresh writes one row of doubles per grain
// (ElectrostaticsState::far, and far_rate with the same layout for its time
// derivative); every evaluation until the next refresh reads it. A row is
//   centre (3)                the grain's centre at the refresh
//   E⁰ (3), ∇E⁰ (6)           the far zone's field of the permanent charges
//   per induction stage b:    E (3), ∇E (6) of the stage's induced dipoles
//   totals (20):              E (3), ∇E (6), φ⁰ (1), Hessian ∂∂E (10)
// Symmetric tensors are stored xx yy zz xy xz yz; the Hessian in kOctIdx
// order (multipole.hpp). far_on_charges (far_tree.hpp) reads a totals block.
#include <cstddef>

namespace selfcharge::dem::es {

struct FarRow {
  static constexpr std::size_t kCentre = 0;
  static constexpr std::size_t kE0 = 3;
  static constexpr std::size_t kGradE0 = 6;
  static constexpr std::size_t kStages = 12;
  static constexpr std::size_t kStageSize = 9;
  // Offsets inside the totals block.
  static constexpr std::size_t kTotalE = 0, kTotalGradE = 3, kTotalPhi = 9, kTotalHess = 10, kTotalSize = 20;

  static constexpr std::size_t stage_e(std::size_t b) { return kStages + kStageSize * b; }
  static constexpr std::size_t stage_grad(std::size_t b) { return stage_e(b) + 3; }
  // Start of the totals block and the row length for `stages` induction stages.
  static constexpr std::size_t totals(int stages) { return stage_e(static_cast<std::size_t>(stages)); }
  static constexpr std::size_t stride(int stages) { return totals(stages) + kTotalSize; }
};

}  // namespace selfcharge::dem::es
