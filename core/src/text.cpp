// Option marks in messages (error.hpp), number formatting (format.hpp) and the
// counter-based random numbers (random.hpp).
#include <sstream>
#include <cmath>
#include <cstdio>

#include "selfcharge/core/constants.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"
#include "selfcharge/core/random.hpp"

namespace selfcharge {

std::string render_option_marks(std::string_view m,
                                const std::function<std::string(std::string_view)>& name) {
  std::string out;
  out.reserve(m.size());
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (m[i] == '{') {
      const std::size_t close = m.find('}', i + 1);
      if (close != std::string_view::npos) {
        out += name(m.substr(i + 1, close - i - 1));
        i = close;
        continue;
      }
    }
    out += m[i];
  }
  return out;
}

std::string strip_option_marks(std::string_view m) {
  return render_option_marks(m, [](std::string_view s) { return std::string(s); });
}

std::string one_line(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (c == '\t') out += "\\t";
    else if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string format_significant(double v, int digits) {
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

double counter_uniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t index,
                       std::uint64_t counter) {
  std::uint64_t h = splitmix64(seed);
  h = splitmix64(h ^ stream);
  h = splitmix64(h ^ index);
  h = splitmix64(h ^ counter);
  return (static_cast<double>(h >> 11) + 0.5) * 0x1.0p-53;
}

double counter_normal(std::uint64_t seed, std::uint64_t stream, std::uint64_t index,
                      std::uint64_t counter) {
  const double u1 = counter_uniform(seed, stream, index, 2 * counter);
  const double u2 = counter_uniform(seed, stream, index, 2 * counter + 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * constants::pi * u2);
}

}  // namespace selfcharge
