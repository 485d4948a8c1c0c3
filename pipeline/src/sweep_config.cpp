// Sweep TOML → SweepConfig (docs/sweep.md). The only sweep translation unit
// that sees toml++. Every key is checked: an unknown key is an InputError
// naming it, so a typo never silently falls back to a default.
#include <toml++/toml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/enum_names.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"
#include "selfcharge/core/toml_table.hpp"
#include "selfcharge/pipeline/sweep.hpp"

namespace selfcharge::pipeline {

namespace {

inline constexpr EnumName<SweepSimulator> kSimulatorNames[] = {{SweepSimulator::kTuring, "turing"},
                                                               {SweepSimulator::kDem, "dem"}};

// A table of the sweep config ("[name] key ..." in messages).
class Reader : public TomlTable {
 public:
  Reader(const toml::table* t, const std::string& name, std::string source)
      : TomlTable(t, "[" + name + "]", std::move(source)), name_(name) {}
  // key = { min = , max = , n = } or key = { values = [...] } or key = [...].
  void axis(const std::string& key, SweepAxis& a) {
    a.name = key;
    const toml::node* n = get(key);
    if (!n) bad(key, "is missing (an axis: { min = LO, max = HI, n = N } or a list of values)");
    std::vector<double> v;
    auto read_list = [&](const toml::array& arr) {
      for (const auto& e : arr) {
        if (auto i = e.as_integer()) v.push_back(static_cast<double>(i->get()));
        else if (auto f = e.as_floating_point()) v.push_back(f->get());
        else bad(key, "values must be numbers");
      }
    };
    if (auto arr = n->as_array()) {
      read_list(*arr);
    } else if (auto t = n->as_table()) {
      Reader r(t, name_ + "." + key, source());
      if (r.has("values")) {
        const toml::node* vals = r.get("values");
        if (!vals->as_array()) r.bad("values", "must be a list of numbers");
        read_list(*vals->as_array());
      } else {
        double lo = std::nan(""), hi = std::nan("");
        int count = -1;
        r.number("min", lo);
        r.number("max", hi);
        r.integer("n", count, 0, 2000000000);
        if (std::isnan(lo) || std::isnan(hi) || count < 0) bad(key, "needs min, max and n (or values)");
        if (count == 0) bad(key, "has n = 0: an empty grid");
        if (static_cast<std::size_t>(count) > kMaxSweepPoints)
          bad(key, "has n = " + std::to_string(count) + ": more than " + std::to_string(kMaxSweepPoints) + " points");
        if (count == 1 && lo != hi) bad(key, "has n = 1 but min != max (give min = max, or n >= 2)");
        if (count > 1 && !(hi > lo)) bad(key, "needs max > min for n >= 2");
        for (int k = 0; k < count; ++k)
          v.push_back(count == 1 ? lo : lo + (hi - lo) * static_cast<double>(k) / static_cast<double>(count - 1));
      }
      r.finish();
    } else {
      bad(key, "must be { min = LO, max = HI, n = N }, { values = [...] } or a list of numbers");
    }
    if (v.empty()) bad(key, "has no values: an empty grid");
    if (v.size() > kMaxSweepPoints) bad(key, "has more than " + std::to_string(kMaxSweepPoints) + " values");
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (!std::isfinite(v[k])) bad(key, "values must be finite");
      if (k > 0 && !(v[k] > v[k - 1])) bad(key, "values must increase strictly");
    }
    a.values = std::move(v);
  }
 private:
  std::string name_;
};

void read_turing(const toml::table* t, const std::string& src, TuringOptions& o) {
  Reader r(t, "turing", src);
  r.number("Dp", o.parameters.Dp);
  r.number("Dc", o.parameters.Dc);
  r.integer("nx", o.grid.nx, 1, 4096);
  r.integer("ny", o.grid.ny, 1, 4096);
  r.integer("nz", o.grid.nz, 1, 4096);
  r.number("dx", o.grid.dx);
  std::string zb = turing::to_string(o.grid.z_boundary);
  r.string("z_boundary", zb);
  o.grid.z_boundary = turing::z_boundary_from_string(zb);
  r.number("t_end", o.run.t_end);
  r.integer("n_out", o.run.n_out, 1, 10000000);
  r.number("amplitude", o.amplitude);
  r.number("fit_tolerance_log10", o.rate_fit.tolerance_log10);
  r.number("fit_min_change_log10", o.rate_fit.min_change_log10);
  r.finish();
}

// The [dem] table: config = "FILE" (relative to the sweep config), or the DEM
// config's own tables embedded as [dem.box], [dem.run], …
void read_dem(const toml::table* t, const std::string& src, const std::filesystem::path& base_dir,
              SweepConfig& c) {
  if (!t) throw InputError(src + ": a DEM sweep needs a [dem] table (config = \"FILE\" or embedded [dem.*] tables)");
  if (t->contains("config")) {
    if (t->size() != 1)
      throw InputError(src + ": [dem] holds config = ... and other keys; give either a config file or embedded tables");
    auto s = t->get("config")->as_string();
    if (!s) throw InputError(src + ": [dem] config must be a string (a TOML file)");
    std::filesystem::path p = s->get();
    if (p.is_relative()) p = base_dir / p;
    try {
      c.dem = dem::load_dem_config(p);
    } catch (const InputError& e) {
      throw InputError(src + ": [dem] config: " + e.marked());
    }
    c.dem_source = p.string();
  } else {
    std::ostringstream os;
    os << toml::toml_formatter{*t};
    c.dem = dem::parse_dem_config(os.str(), src + " [dem]");
    c.dem_source = "embedded in " + src;
  }
  // The sweep sets these per point; a value in the base config would be
  // silently replaced, so it is refused.
  const toml::table* base = nullptr;
  toml::table parsed;
  if (!t->contains("config")) base = t;
  else {
    try {
      parsed = toml::parse(c.dem.source_text);
      base = &parsed;
    } catch (const std::exception&) {
    }
  }
  if (base) {
    if (auto ch = (*base)["charging"].as_table())
      for (const char* k : {"chi_e", "eta"})
        if (ch->contains(k))
          throw InputError(src + ": the DEM config sets [charging] " + std::string(k) +
                           ", which the sweep sets per point; remove it");
  }
}

}  // namespace

const char* to_string(SweepSimulator s) { return enum_name(kSimulatorNames, s); }
SweepSimulator sweep_simulator_from_string(const std::string& s) {
  return enum_from_name(kSimulatorNames, s, "simulator");
}

bool SweepConfig::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (x.values.empty() || y.values.empty()) return fail("the sweep grid is empty");
  if (points() > kMaxSweepPoints)
    return fail("the sweep grid has " + std::to_string(points()) + " points, more than " +
                std::to_string(kMaxSweepPoints));
  if (simulator == SweepSimulator::kDem && bed != "shared" && bed != "per_point")
    return fail("[sweep] bed must be \"shared\" or \"per_point\" (got \"" + bed + "\")");
  if (simulator == SweepSimulator::kDem) {
    for (const SweepAxis* a : {&x, &y})
      for (double v : a->values)
        if (v < 0 || v > 1) return fail(a->name + " values must lie in [0, 1] (got " + format_number(v) + ")");
    return dem.IsValid(error);
  }
  for (double a : x.values)
    if (a < 0) return fail("A values must be >= 0 (got " + format_number(a) + ")");
  return true;
}

SweepConfig parse_sweep_config(std::string_view text, SweepSimulator sim, const std::filesystem::path& base_dir,
                               std::string_view source) {
  const std::string src(source);
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << src << ":" << e.source().begin.line << ": " << one_line(e.description());
    throw InputError(os.str());
  }
  SweepConfig c;
  c.simulator = sim;
  c.source_text = std::string(text);
  {
    std::ostringstream os;
    os << toml::toml_formatter{root};
    c.canonical_text = os.str();
  }
  std::set<std::string> allowed = {"sweep", sim == SweepSimulator::kDem ? "dem" : "turing"};
  for (const auto& [k, node] : root) {
    (void)node;
    if (!allowed.count(std::string(k.str())))
      throw InputError(src + ": unknown table or key [" + one_line(k.str()) + "] for a " + to_string(sim) +
                       " sweep (allowed: [sweep], [" + (sim == SweepSimulator::kDem ? "dem" : "turing") + "])");
  }
  const toml::table* st = root["sweep"].as_table();
  if (!st) throw InputError(src + ": no [sweep] table (the grid axes and seeds)");
  Reader r(st, "sweep", src);
  std::string declared = to_string(sim);
  r.string("simulator", declared);
  if (declared != to_string(sim))
    throw InputError(src + ": [sweep] simulator = \"" + declared + "\" but the command is sweep " + to_string(sim));
  if (sim == SweepSimulator::kDem) {
    r.axis("chi_e", c.x);
    r.axis("eta", c.y);
  } else {
    r.axis("A", c.x);
    r.axis("A_minus_B", c.y);
  }
  r.uint64("seed", c.seed);
  r.uint64("seed_stride", c.seed_stride);
  if (sim == SweepSimulator::kDem) r.string("bed", c.bed);
  r.finish();
  if (sim == SweepSimulator::kDem) read_dem(root["dem"].as_table(), src, base_dir, c);
  else read_turing(root["turing"].as_table(), src, c.turing);
  std::string err;
  if (!c.IsValid(&err)) throw InputError(src + ": " + err);
  if (sim == SweepSimulator::kTuring) {
    TuringOptions probe = c.turing;
    probe.output.out_dir = "probe";
    if (!probe.IsValid(&err)) throw InputError(src + ": [turing] " + strip_option_marks(err));
  }
  return c;
}

SweepConfig load_sweep_config(const std::filesystem::path& path, SweepSimulator sim) {
  return parse_sweep_config(read_input_file(path, "{config}"), sim, path.parent_path(), path.string());
}

}  // namespace selfcharge::pipeline
