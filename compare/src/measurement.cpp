// Measurements: an analyze directory or a fit JSON (docs/contract.md keys), and
// the conventions that turn a height rate into a charge rate.
#include <cmath>
#include <filesystem>

#include "selfcharge/compare/compare.hpp"
#include "selfcharge/core/constants.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"
#include "selfcharge/io/json.hpp"

namespace selfcharge::compare {

bool Conventions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(std::isfinite(exponent_n) && exponent_n > 0))
    return fail("{exponent_n} must be finite and > 0 (got " + format_number(exponent_n) + ")");
  if (!std::isnan(turing_time_scale_s) && !(std::isfinite(turing_time_scale_s) && turing_time_scale_s > 0))
    return fail("{turing_time_scale_s} must be > 0 seconds per model time unit (got " +
                format_number(turing_time_scale_s) + ")");
  if (!(std::isfinite(z) && z > 0)) return fail("{z} must be finite and > 0 (got " + format_number(z) + ")");
  return true;
}

double height_rate_to_charge_log10(double a_h, const Conventions& c) {
  return a_h / (c.exponent_n * constants::ln10);
}
double charge_log10_to_height_rate(double r, const Conventions& c) { return r * c.exponent_n * constants::ln10; }

namespace {

double number(const io::Json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) return std::nan("");
  return j[key].get<double>();
}

// A key of the wrong type reads as absent, as number() does: nlohmann's
// value() would throw its own type_error instead of an InputError.
bool flag(const io::Json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_boolean() && j[key].get<bool>();
}

std::string text(const io::Json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : "";
}

std::vector<double> numbers(const io::Json& j, const char* key) {
  std::vector<double> v;
  if (!j.contains(key) || !j[key].is_array()) return v;
  for (const auto& e : j[key]) v.push_back(e.is_number() ? e.get<double>() : std::nan(""));
  return v;
}

// The fit object of docs/contract.md into m; false when it is not one.
bool read_fit(const io::Json& f, Measurement& m) {
  if (!f.is_object() || !f.contains("a_per_s")) return false;
  m.a_per_s = number(f, "a_per_s");
  m.a_stderr = number(f, "a_stderr");
  const auto ci = numbers(f, "a_ci95");
  if (ci.size() == 2) {
    m.a_ci95_lo = ci[0];
    m.a_ci95_hi = ci[1];
  }
  m.r2 = number(f, "r2");
  m.h0 = number(f, "h0");
  m.h1 = number(f, "h1");
  m.converged = flag(f, "converged");
  if (f.contains("warnings") && f["warnings"].is_array())
    for (const auto& w : f["warnings"])
      if (w.is_string()) m.warnings.push_back(w.get<std::string>());
  return true;
}

void read_level_sensitivity(const io::Json& s, Measurement& m) {
  if (!s.contains("level_sensitivity") || !s["level_sensitivity"].is_object()) return;
  const io::Json& l = s["level_sensitivity"];
  LevelSensitivity ls;
  ls.levels = numbers(l, "levels");
  ls.a_per_s = numbers(l, "a_per_s");
  ls.a_stderr = numbers(l, "a_stderr");
  ls.consistent = flag(l, "consistent");
  if (ls.levels.empty() || ls.levels.size() != ls.a_per_s.size()) {
    m.warnings.push_back("level_sensitivity has mismatched levels/a_per_s; ignored");
    return;
  }
  if (ls.a_stderr.size() != ls.levels.size()) ls.a_stderr.assign(ls.levels.size(), std::nan(""));
  m.level_sensitivity = ls;
}

}  // namespace

Measurement read_measurement(const std::filesystem::path& path, const std::string& label) {
  namespace fs = std::filesystem;
  Measurement m;
  m.source = path;
  std::error_code ec;
  const bool dir = fs::is_directory(path, ec);
  if (!dir && !fs::is_regular_file(path, ec))
    throw InputError("{measured} " + path.string() + " does not exist (give an analyze output directory or a fit JSON)");
  const fs::path file = dir ? path / "summary.json" : path;
  if (dir && !fs::exists(file))
    throw InputError("{measured} " + path.string() + " is a directory without summary.json (not an analyze output directory)");
  io::Json j;
  try {
    j = io::read_json(file);
  } catch (const InputError&) {
    throw InputError("{measured} " + file.string() + " is not JSON (give an analyze output directory or a fit JSON)");
  }
  if (j.is_object() && j.contains("fit") && j.contains("heights")) {
    m.kind = "analyze";
    if (!read_fit(j["fit"], m))
      throw InputError("{measured} " + file.string() + ": its \"fit\" has no a_per_s");
    const io::Json& h = j["heights"];
    m.t_s = numbers(h, "t_s");
    m.h = numbers(h, "h");
    m.h_stderr = numbers(h, "h_stderr");
    m.h_unit = text(h, "unit");
    if (j.contains("level") && j["level"].is_object()) m.level = number(j["level"], "value");
    read_level_sensitivity(j, m);
  } else if (read_fit(j, m)) {
    m.kind = "fit";
    read_level_sensitivity(j, m);
  } else {
    throw InputError("{measured} " + file.string() +
                     " is neither an analyze summary (keys fit, heights) nor a fit JSON (key a_per_s)");
  }
  if (!std::isfinite(m.a_per_s))
    throw InputError("{measured} " + file.string() + " holds no finite a_per_s (the fit failed?)");
  // a is a rate in 1/s (docs/contract.md); a foreign JSON that says otherwise is
  // refused rather than read off by a factor of 1000.
  const io::Json& fit_obj = m.kind == "analyze" ? j["fit"] : j;
  for (const char* key : {"a_unit", "a_units"})
    if (fit_obj.contains(key) && fit_obj[key].is_string() && fit_obj[key].get<std::string>() != "1/s")
      throw InputError("{measured} " + file.string() + ": " + key + " is '" + fit_obj[key].get<std::string>() +
                       "', compare reads a in 1/s; convert a_per_s, a_stderr and a_ci95 to 1/s");
  if (std::isfinite(m.a_ci95_lo) && std::isfinite(m.a_ci95_hi) && m.a_ci95_lo > m.a_ci95_hi)
    throw InputError("{measured} " + file.string() + ": a_ci95 = [" + format_number(m.a_ci95_lo) + ", " +
                     format_number(m.a_ci95_hi) + "] runs backwards; give [low, high]");
  if (!(std::isfinite(m.a_ci95_lo) && std::isfinite(m.a_ci95_hi))) {
    if (!std::isfinite(m.a_stderr))
      throw InputError("{measured} " + file.string() + " holds neither a_ci95 nor a_stderr for a");
    m.a_ci95_lo = m.a_per_s - 1.96 * m.a_stderr;
    m.a_ci95_hi = m.a_per_s + 1.96 * m.a_stderr;
    m.warnings.push_back("no a_ci95 in the input: the interval is a ± 1.96·a_stderr");
  }
  if (!std::isfinite(m.a_stderr)) m.a_stderr = (m.a_ci95_hi - m.a_ci95_lo) / (2 * 1.96);
  fs::path named = fs::absolute(path).lexically_normal();
  if (named.filename().empty()) named = named.parent_path();
  m.label = label.empty() ? (dir ? named.filename().string() : path.stem().string()) : label;
  if (m.label.empty()) m.label = path.string();
  return m;
}

Difference difference(const Measurement& m1, const Measurement& m2, double z) {
  Difference d;
  d.delta = m2.a_per_s - m1.a_per_s;
  d.sigma = std::hypot(m1.a_stderr, m2.a_stderr);
  d.z_score = d.sigma > 0 ? d.delta / d.sigma : std::nan("");
  d.differ = std::isfinite(d.z_score) && std::fabs(d.z_score) > z;
  return d;
}

}  // namespace selfcharge::compare
