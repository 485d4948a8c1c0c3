#pragma once
// Internal to the harnesses.
#include "harness.hpp"
#include "selfcharge/core/error.hpp"

namespace selfcharge::fuzz {
// Outcome::kRejected for an InputError; aborts when its message is not one line.
Outcome rejected(const InputError& e);
inline std::string_view as_text(Bytes data) {
  return {reinterpret_cast<const char*>(data.data()), data.size()};
}
}  // namespace selfcharge::fuzz
