#pragma once
// Number formatting for messages and notes: one home for every module.
#include <string>
#include <string_view>

namespace selfcharge {
// Shortest round-trip-ish text of v ("%.6g"; "nan", "inf" as such).
std::string format_number(double v);
// v with `digits` significant digits, as an ostream with precision(digits)
// writes it (shortest of fixed and scientific, like %g).
std::string format_significant(double v, int digits);
// `text` with its control characters written as escapes (\n, \r, \t, \xNN),
// for messages that quote the input (a CSV cell, a TOML parser's "saw '\n'"):
// an error stays one line (docs/contract.md).
std::string one_line(std::string_view text);
}  // namespace selfcharge
