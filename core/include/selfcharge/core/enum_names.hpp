#pragma once
// One way to turn an enum into its name and back. A module lists its names
// once,
//   inline constexpr EnumName<ZBoundary> kZBoundaryNames[] = {{ZBoundary::kCell, "cell"}, ...};
// and uses enum_name(kZBoundaryNames, v) / enum_from_name(kZBoundaryNames, s, "z_boundary").
// An unknown name is an InputError naming the option and the accepted names.
#include <span>
#include <string>
#include <string_view>

#include "selfcharge/core/error.hpp"

namespace selfcharge {

template <class E>
struct EnumName {
  E value;
  const char* name;
};

template <class E, std::size_t N>
const char* enum_name(const EnumName<E> (&names)[N], E v) {
  for (const auto& n : names)
    if (n.value == v) return n.name;
  return "?";
}

template <class E, std::size_t N>
E enum_from_name(const EnumName<E> (&names)[N], std::string_view s, std::string_view option) {
  std::string accepted;
  for (std::size_t i = 0; i < N; ++i) {
    if (s == names[i].name) return names[i].value;
    accepted += (i == 0 ? "" : i + 1 == N ? " or " : ", ") + std::string("'") + names[i].name + "'";
  }
  throw InputError("{" + std::string(option) + "} must be " + accepted + " (got '" +
                   std::string(s) + "')");
}

}  // namespace selfcharge
