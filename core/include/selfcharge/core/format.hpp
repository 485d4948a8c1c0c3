#pragma once
// Number formatting for messages and notes: one home for every module.
#include <string>

namespace selfcharge {
// Shortest round-trip-ish text of v ("%.6g"; "nan", "inf" as such).
std::string format_number(double v);
}  // namespace selfcharge
