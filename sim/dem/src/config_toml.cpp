// TOML -> DemConfig. The only translation unit that includes toml++.
// Every key is checked: an unknown key, a wrong type or an invalid value is an
// InputError naming the key, so a typo never silently falls back to a default.
#include <toml++/toml.h>

#include <algorithm>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>

#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"
#include "selfcharge/core/toml_table.hpp"
#include "selfcharge/dem/config.hpp"

namespace selfcharge::dem {

namespace {

// A table of the DEM config; unknown keys point to docs/dem.md.
class Table : public TomlTable {
 public:
  Table(const toml::table* t, std::string name, std::string source)
      : TomlTable(t, std::move(name), std::move(source), "see docs/dem.md for the accepted keys") {}
  void vec3(const std::string& key, Vec3& out) {
    std::array<double, 3> a{out.x, out.y, out.z};
    numbers(key, a);
    out = {a[0], a[1], a[2]};
  }
  // A string naming one of `choices` by its to_string name. Every enum key of
  // the config reads the same way, and the message lists the accepted names
  // in the order given: must be "a", "b" or "c" (got "x").
  template <class E>
  void choice(const std::string& key, E& out, std::initializer_list<E> choices) {
    std::string v;
    if (!string(key, v)) return;
    std::string accepted;
    std::size_t i = 0;
    for (const E e : choices) {
      if (v == to_string(e)) {
        out = e;
        return;
      }
      accepted += i == 0 ? "" : i + 1 == choices.size() ? " or " : ", ";
      accepted += std::string("\"") + to_string(e) + "\"";
      ++i;
    }
    bad(key, "must be " + accepted + " (got \"" + v + "\")");
  }
};

// Byte offset of a toml++ source position (1-based line, 1-based column in
// code points) in `text`.
std::size_t byte_offset(std::string_view text, const toml::source_position& p) {
  std::size_t off = 0;
  for (toml::source_index line = 1; line < p.line && off < text.size(); ++off)
    if (text[off] == '\n') ++line;
  for (toml::source_index col = 1; col < p.column && off < text.size(); ++col) {
    ++off;  // past the first byte of the code point, then its continuation bytes
    while (off < text.size() && (static_cast<unsigned char>(text[off]) & 0xC0) == 0x80) ++off;
  }
  return std::min(off, text.size());
}

// The spans of DemConfig::resumable_spans: each kResumableKeys entry of [run]
// from its key to the end of its value, widened to its whole line (with a
// trailing comment and the newline) when nothing else shares that line.
std::vector<std::pair<std::size_t, std::size_t>> resumable_spans(std::string_view text,
                                                                 const toml::table& root) {
  std::vector<std::pair<std::size_t, std::size_t>> spans;
  const toml::table* run = root["run"].as_table();
  if (!run) return spans;
  for (auto&& [k, v] : *run) {
    bool resumable = false;
    for (const char* r : kResumableKeys) resumable = resumable || k.str() == r;
    if (!resumable || !k.source().begin || !v.source().end) continue;
    std::size_t b = byte_offset(text, k.source().begin), e = byte_offset(text, v.source().end);
    if (e <= b) continue;
    std::size_t lb = b;
    while (lb > 0 && (text[lb - 1] == ' ' || text[lb - 1] == '\t')) --lb;
    std::size_t le = e;
    while (le < text.size() && (text[le] == ' ' || text[le] == '\t')) ++le;
    if (le < text.size() && text[le] == '#')
      while (le < text.size() && text[le] != '\n') ++le;
    if ((lb == 0 || text[lb - 1] == '\n') && (le == text.size() || text[le] == '\n' || text[le] == '\r')) {
      b = lb;
      e = le;
      if (e < text.size() && text[e] == '\r') ++e;
      if (e < text.size() && text[e] == '\n') ++e;
    }
    spans.emplace_back(b, e);
  }
  std::sort(spans.begin(), spans.end());
  return spans;
}

}  // namespace

DemConfig parse_dem_config(std::string_view text, std::string_view source_view) {
  const std::string source(source_view);
  toml::table root;
  try {
    root = toml::parse(text, source_view);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << source << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": TOML syntax error: " << one_line(e.description());
    throw InputError(os.str());
  }
  DemConfig c;
  c.source_text = std::string(text);
  c.resumable_spans = resumable_spans(text, root);
  static const std::set<std::string> kSections{"box", "run", "bed", "contact", "neighbour",
                                               "output", "charging", "electrostatics",
                                               "execution", "grain"};
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (!kSections.count(key))
      throw InputError(source + ": unknown key or section '" + one_line(key) +
                       "' (sections: [box] [run] [bed] [contact] [neighbour] [output] "
                       "[charging] [electrostatics] [execution] [[grain]])");
    if (key == "grain" ? !v.is_array_of_tables() : !v.is_table())
      throw InputError(source + ": '" + key + "' must be " +
                       (key == "grain" ? "an array of tables [[grain]]" : "a table [" + key + "]"));
  }
  auto section = [&](const char* name) {
    return Table(root[name].as_table(), std::string("[") + name + "]", source);
  };

  {  // [bed] first: the box reading needs R̄.
    Table t = section("bed");
    t.integer("grains", c.bed.grains);
    t.number("radius_mean_m", c.bed.radius_mean_m);
    t.number("radius_sd_rel", c.bed.radius_sd_rel);
    t.number("density_kg_m3", c.bed.density_kg_m3);
    t.number("lattice_spacing_rel", c.bed.lattice_spacing_rel);
    t.finish();
    std::string err;
    if (!c.bed.IsValid(&err)) throw InputError(source + ": " + err);
  }
  {
    Table t = section("box");
    std::string reading;
    const bool has_reading = t.string("reading", reading);
    const bool has_len = t.has("lx_m") || t.has("ly_m");
    if (has_reading && has_len)
      t.bad("reading", "cannot be combined with lx_m/ly_m (give one or the other)");
    if (has_len) {
      c.box.reading = BoxReading::kExplicit;
      t.number("lx_m", c.box.lx_m);
      c.box.ly_m = c.box.lx_m;
      t.number("ly_m", c.box.ly_m);
    } else {
      // docs/design.md §6: "10 R̄ × 10 R̄" read as 10 D̄ × 10 D̄ by default.
      if (!has_reading || reading == "diameters") c.box.reading = BoxReading::kDiameters;
      else if (reading == "radii_literal") c.box.reading = BoxReading::kRadiiLiteral;
      else t.bad("reading", "must be \"diameters\" or \"radii_literal\" (got \"" + reading + "\")");
      const double side = (c.box.reading == BoxReading::kDiameters ? 20.0 : 10.0) * c.bed.radius_mean_m;
      c.box.lx_m = c.box.ly_m = side;
    }
    t.boolean("bottom_wall", c.box.bottom_wall);
    t.finish();
  }
  {
    Table t = section("run");
    t.boolean("settle", c.run.settle);
    t.boolean("kick", c.run.kick);
    t.number("t_end_s", c.run.t_end_s);
    t.vec3("gravity_m_s2", c.run.gravity_m_s2);
    t.uint64("seed", c.run.seed);
    t.number("dt_s", c.run.dt_s);
    t.integer("min_steps_per_collision", c.run.min_steps_per_collision);
    t.number("settle_max_s", c.run.settle_max_s);
    t.number("settle_speed_ratio", c.run.settle_speed_ratio);
    t.number("settle_check_interval_s", c.run.settle_check_interval_s);
    t.number("settle_damping_per_s", c.run.settle_damping_per_s);
    t.choice("kick_mode", c.run.kick_mode,
             {KickMode::kSetOnTouch, KickMode::kMaxOnRelease, KickMode::kAdditive, KickMode::kQuadrature,
              KickMode::kQuadratureLasting});
    t.choice("kick_restitution", c.run.kick_restitution,
             {KickRestitution::kContact, KickRestitution::kWaltonBraun});
    t.boolean("kick_resting_at_start", c.run.kick_resting_at_start);
    t.number("kick_factor", c.run.kick_factor);
    t.number("kick_speed_m_s", c.run.kick_speed_m_s);
    t.number("overlap_guard_rel", c.run.overlap_guard_rel);
    t.choice("stop_when", c.run.stop_when, {StopWhen::kEnd, StopWhen::kRateKnown});
    t.number("stop_rate_rel", c.run.stop_rate_rel);
    t.number("stop_flat_s", c.run.stop_flat_s);
    t.number("stop_flat_decades", c.run.stop_flat_decades);
    t.number("stop_decay_decades", c.run.stop_decay_decades);
    t.number("stop_check_interval_s", c.run.stop_check_interval_s);
    t.finish();
  }
  {
    Table t = section("contact");
    t.number("k_load_N_m", c.contact.k_load_N_m);
    t.number("k_unload_N_m", c.contact.k_unload_N_m);
    t.number("friction", c.contact.friction);
    t.number("kt_over_kl", c.contact.kt_over_kl);
    t.number("tangential_damping_ratio", c.contact.tangential_damping_ratio);
    t.finish();
  }
  {
    Table t = section("neighbour");
    t.number("skin_rel", c.neighbour.skin_rel);
    t.finish();
  }
  {
    Table t = section("output");
    t.number("sample_interval_s", c.output.sample_interval_s);
    t.number("snapshot_interval_s", c.output.snapshot_interval_s);
    t.number("checkpoint_interval_s", c.output.checkpoint_interval_s);
    t.finish();
  }
  {
    Table t = section("charging");
    t.number("chi_e", c.charging.chi_e);
    t.number("eta", c.charging.eta);
    t.number("initial_charge_pC", c.charging.initial_charge_pC);
    t.uint64("initial_charge_seed", c.charging.initial_charge_seed);
    t.choice("domain_radius", c.charging.domain_radius,
             {DomainRadius::kMeanTruncated, DomainRadius::kScaledPerGrain});
    t.number("domain_radius_rel", c.charging.domain_radius_rel);
    t.number("radius_min_rel", c.charging.radius_min_rel);
    t.number("softening_rel", c.charging.softening_rel);
    t.integer("dipole_iterations", c.charging.dipole_iterations);
    t.choice("first_touch", c.charging.first_touch,
             {FirstTouchRule::kGap, FirstTouchRule::kTimeApart, FirstTouchRule::kEncounter});
    c.charging.separation_gap_given = t.has("separation_gap_rel");
    t.number("separation_gap_rel", c.charging.separation_gap_rel);
    t.number("separation_time_s", c.charging.separation_time_s);
    t.number("encounter_gap_D", c.charging.encounter_gap_D);
    t.finish();
  }
  {
    Table t = section("electrostatics");
    t.choice("method", c.electrostatics.method,
             {ElectrostaticsMethod::kAuto, ElectrostaticsMethod::kDirect, ElectrostaticsMethod::kNearFar});
    t.integer("direct_max_grains", c.electrostatics.direct_max_grains);
    t.number("tolerance", c.electrostatics.tolerance);
    t.number("near_cutoff_rel", c.electrostatics.near_cutoff_rel);
    t.integer("far_interval_steps", c.electrostatics.far_interval_steps);
    t.integer("max_far_interval_steps", c.electrostatics.max_far_interval_steps);
    t.integer("near_interval_steps", c.electrostatics.near_interval_steps);
    t.number("error_check_interval_s", c.electrostatics.error_check_interval_s);
    t.number("error_check_charge_factor", c.electrostatics.error_check_charge_factor);
    t.integer("error_check_refreshes_when_tightened", c.electrostatics.error_check_refreshes_when_tightened);
    t.boolean("near_extrapolate", c.electrostatics.near_extrapolate);
    t.boolean("near_rate", c.electrostatics.near_rate);
    t.boolean("near_charge_updates", c.electrostatics.near_charge_updates);
    t.boolean("far_charge_updates", c.electrostatics.far_charge_updates);
    t.number("dipole_follow_rel", c.electrostatics.dipole_follow_rel);
    t.number("near_inner_rel", c.electrostatics.near_inner_rel);
    t.boolean("far_image_flips", c.electrostatics.far_image_flips);
    t.boolean("far_dipole_updates", c.electrostatics.far_dipole_updates);
    t.boolean("far_rate", c.electrostatics.far_rate);
    t.boolean("adapt_intervals_apart", c.electrostatics.adapt_intervals_apart);
    t.number("far_widen_rel", c.electrostatics.far_widen_rel);
    t.number("far_max_displacement_rel", c.electrostatics.far_max_displacement_rel);
    t.number("far_cell_rel", c.electrostatics.far_cell_rel);
    t.number("far_theta", c.electrostatics.far_theta);
    t.number("far_rate_theta_rel", c.electrostatics.far_rate_theta_rel);
    t.number("far_dipole_theta_rel", c.electrostatics.far_dipole_theta_rel);
    t.boolean("far_target_quadrupole", c.electrostatics.far_target_quadrupole);
    t.finish();
  }
  {
    Table t = section("execution");
    t.integer("parallel_min_grains", c.execution.parallel_min_grains);
    t.finish();
  }
  if (const toml::array* grains = root["grain"].as_array()) {
    std::size_t k = 0;
    for (const toml::node& node : *grains) {
      ++k;
      Table t(node.as_table(), "[[grain]] #" + std::to_string(k), source);
      GrainSpec g;
      g.radius_m = c.bed.radius_mean_m;  // a scene grain defaults to R̄
      if (!t.has("position_m")) t.bad("position_m", "is required");
      t.vec3("position_m", g.position_m);
      t.vec3("velocity_m_s", g.velocity_m_s);
      t.vec3("angular_velocity_rad_s", g.angular_velocity_rad_s);
      t.number("radius_m", g.radius_m);
      t.numbers("charges_pC", g.charges_pC);
      t.finish();
      c.grains.push_back(g);
    }
  }
  std::string err;
  if (!c.IsValid(&err)) throw InputError(source + ": " + err);
  return c;
}

DemConfig load_dem_config(const std::filesystem::path& path) {
  const std::string text = read_input_file(path, "DEM config");
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    throw InputError("DEM config " + path.string() + " is empty; give at least the sections that differ from the "
                     "paper's defaults (docs/dem.md)");
  return parse_dem_config(text, path.string());
}

}  // namespace selfcharge::dem
