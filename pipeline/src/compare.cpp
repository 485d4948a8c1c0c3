// The compare job (compare.hpp): read everything, judge each map against each
// measurement, draw, write report.md, report.html and summary.json.
#include "selfcharge/pipeline/compare.hpp"

#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "compare_report.hpp"
#include "selfcharge/compare/plots.hpp"
#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"
#include "selfcharge/io/plot.hpp"

namespace selfcharge::pipeline {

namespace fs = std::filesystem;
using compare::Consistency;
using compare::Measurement;
using compare::RateMap;

bool CompareOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (output.out_dir.empty()) return fail("{out_dir} is empty");
  if (measured.empty()) return fail("{measured} is missing (an analyze output directory or a fit JSON)");
  if (!conventions.IsValid(error)) return false;
  const int scale_sources = conventions.has_time_scale() + !calibrate_on.empty() + !time_scale_from.empty();
  if (scale_sources > 1)
    return fail("give one Turing time scale: {turing_time_scale_s}, {calibrate_on} or {time_scale_from}");
  if (conventions.has_time_scale() && time_scale_source.empty())
    return fail("{time_scale_source} is needed with {turing_time_scale_s}: say where the time scale comes from");
  return true;
}

namespace {

std::string f4(double v) {
  if (!std::isfinite(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char c : s) o += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return o + "\"";
}

// h(t) with its fit, every analyze measurement on one figure.
bool plot_fits(const std::vector<Measurement>& ms, const fs::path& png) {
  std::ostringstream s;
  std::vector<std::string> plots;
  std::string unit;
  int k = 0;
  for (const Measurement& m : ms) {
    if (m.t_s.empty()) continue;
    unit = m.h_unit;
    std::vector<double> se = m.h_stderr;
    if (se.size() != m.t_s.size()) se.assign(m.t_s.size(), 0.0);
    const std::string name = "h" + std::to_string(k);
    s << io::datablock(name, {m.t_s, m.h, se});
    const int lc = k + 1;
    plots.push_back("$" + name + " using 1:2:3 with yerrorbars pt 7 ps 0.8 lc " + std::to_string(lc) + " title " +
                    quoted(m.label + " (heights)"));
    char fn[256];
    std::snprintf(fn, sizeof fn, "(%.10g + %.10g*exp(-%.10g*x))", m.h0, m.h1, m.a_per_s);
    plots.push_back(std::string(fn) + " with lines lw 2 lc " + std::to_string(lc) + " title " +
                    quoted("fit a = " + f4(m.a_per_s) + " ± " + f4(m.a_stderr) + " 1/s"));
    ++k;
  }
  if (plots.empty()) return false;
  s << "set title 'bed height h(t) at the chosen gray level, with h = h0 + h1 exp(-a t)' noenhanced\n"
    << "set xlabel 't [s]'\nset ylabel " << quoted("h [" + unit + "]") << "\nset key top right noenhanced\n"
    << "set samples 400\nplot ";
  for (std::size_t i = 0; i < plots.size(); ++i) s << (i ? ", \\\n  " : "") << plots[i];
  s << "\n";
  return io::render_png(s.str(), png, {900, 600});
}

// a at each gray level (with error bars), the chosen level marked.
bool plot_levels(const std::vector<Measurement>& ms, const fs::path& png) {
  std::ostringstream s;
  std::vector<std::string> plots;
  int k = 0;
  for (const Measurement& m : ms) {
    if (!m.level_sensitivity) continue;
    const auto& l = *m.level_sensitivity;
    const std::string name = "l" + std::to_string(k);
    s << io::datablock(name, {l.levels, l.a_per_s, l.a_stderr});
    plots.push_back("$" + name + " using 1:2:3 with yerrorlines pt 7 lw 1.5 lc " + std::to_string(k + 1) +
                    " title " + quoted(m.label));
    if (std::isfinite(m.level))
      s << "set arrow from " << m.level << ", graph 0 to " << m.level << ", graph 1 nohead dt 2 lc " << k + 1 << "\n";
    ++k;
  }
  if (plots.empty()) return false;
  s << "set title 'sensitivity of a to the gray level (dashed: the chosen level)' noenhanced\n"
    << "set xlabel 'gray level'\nset ylabel 'a [1/s]'\nset key top left noenhanced\nset offsets graph 0.05, graph 0.05, graph 0.1, graph 0.1\nplot ";
  for (std::size_t i = 0; i < plots.size(); ++i) s << (i ? ", " : "") << plots[i];
  s << "\n";
  return io::render_png(s.str(), png, {900, 500});
}

// The measurements side by side: a with its 95% interval.
bool plot_measurements(const std::vector<Measurement>& ms, const fs::path& png) {
  std::vector<double> idx, a, lo, hi;
  std::ostringstream tics;
  for (std::size_t i = 0; i < ms.size(); ++i) {
    idx.push_back(static_cast<double>(i + 1));
    a.push_back(ms[i].a_per_s);
    lo.push_back(ms[i].a_ci95_lo);
    hi.push_back(ms[i].a_ci95_hi);
    tics << (i ? ", " : "") << quoted(ms[i].label) << " " << i + 1;
  }
  std::ostringstream s;
  s << io::datablock("m", {idx, a, lo, hi}) << "set title 'measured a with its 95% interval' noenhanced\n"
    << "set xtics (" << tics.str() << ") noenhanced\nset xrange [0.5:" << static_cast<double>(ms.size()) + 0.5 << "]\n"
    << "set ylabel 'a [1/s]'\nset offsets 0, 0, graph 0.2, graph 0.2\nset key off\n"
    << "plot $m using 1:2:3:4 with yerrorbars pt 7 ps 1.5 lw 2 lc rgb '#1f77b4'\n";
  return io::render_png(s.str(), png, {700, 450});
}

std::string map_title(const RateMap& m) {
  const std::string parent = m.source.parent_path().filename().string();
  return std::string(m.simulator == "dem" ? "DEM" : "Turing") + " map " + (parent.empty() ? "" : parent + "/") +
         m.source.filename().string();
}

bool plot_map(const RateMap& map, const Consistency& k, const Measurement& m, const compare::Conventions& c,
              const fs::path& png) {
  compare::HeatMapPlot p;
  p.title = map_title(map) + " vs " + m.label;
  p.x_label = map.x_label;
  p.y_label = map.y_label;
  p.cb_label = "rate [decades per " + map.time_unit + "] (" + map.rate_source + ")";
  p.x = map.x;
  p.y = map.y;
  p.values = map.rate_log10;
  const std::size_t n = p.x.size() * p.y.size();
  p.no_data.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) p.no_data[i] = map.done.empty() ? 0 : !map.done[i];
  if (!map.onset.empty()) {
    p.no_growth.assign(n, 0);
    for (std::size_t i = 0; i < n; ++i) p.no_growth[i] = !map.onset[i] && !p.no_data[i];
  }
  p.consistent = k.consistent;
  if (k.mode == compare::CompareMode::kRate) {
    p.iso_lines.push_back({compare::iso_line(map.x, map.y, map.rate_log10, k.target),
                           "measured a -> " + f4(k.target) + " dec/" + map.time_unit + " (n = " + f4(c.exponent_n) + ")",
                           false});
    p.iso_lines.push_back({compare::iso_line(map.x, map.y, map.rate_log10, k.target_lo), "95% band", true});
    p.iso_lines.push_back({compare::iso_line(map.x, map.y, map.rate_log10, k.target_hi), "", true});
  }
  return compare::plot_heat_map(p, png);
}

// Does the judgement of `map` flip within the measurement's gray-level range?
io::Json level_flip(const RateMap& map, const Measurement& m, const Consistency& chosen,
                    const compare::Conventions& c, std::string* sentence) {
  if (!m.level_sensitivity) {
    *sentence = "";
    return nullptr;
  }
  const auto& l = *m.level_sensitivity;
  io::Json per = io::Json::array();
  bool flips = false;
  std::vector<double> flip_levels;
  for (std::size_t i = 0; i < l.levels.size(); ++i) {
    const double a = l.a_per_s[i], se = std::isfinite(l.a_stderr[i]) ? l.a_stderr[i] : 0.0;
    if (!std::isfinite(a)) continue;
    const Consistency k = compare::consistent_region(map, a, a - c.z * se, a + c.z * se, c);
    const bool changed = k.any != chosen.any;
    flips = flips || changed;
    if (changed) flip_levels.push_back(l.levels[i]);
    per.push_back({{"level", l.levels[i]}, {"a_per_s", a}, {"any", k.any}, {"count", k.count}});
  }
  std::ostringstream s;
  if (flips) {
    s << "Within the gray-level range the judgement flips: at level";
    for (std::size_t i = 0; i < flip_levels.size(); ++i) s << (i ? ", " : " ") << f4(flip_levels[i]);
    s << " the measurement is " << (chosen.any ? "not consistent" : "consistent") << " with this map.";
  } else {
    s << "The judgement holds at every gray level of the sensitivity range (" << f4(l.levels.front()) << " to "
      << f4(l.levels.back()) << ").";
  }
  *sentence = s.str();
  return {{"flips", flips}, {"levels", per}};
}

io::Json region_json(const RateMap& map, const Consistency& k) {
  io::Json pts = io::Json::array();
  for (std::size_t iy = 0; iy < map.ny(); ++iy)
    for (std::size_t ix = 0; ix < map.nx(); ++ix)
      if (k.consistent[map.index(ix, iy)]) pts.push_back({map.x[ix], map.y[iy]});
  io::Json r;
  r["parameters"] = {map.x_name, map.y_name};
  r["count"] = k.count;
  r["points_with_rate"] = k.with_rate;
  r[map.x_name + "_range"] = {k.x_min, k.x_max};
  r[map.y_name + "_range"] = {k.y_min, k.y_max};
  r["points"] = pts;
  return {{"any", k.any}, {"mode", compare::to_string(k.mode)}, {"region", r}};
}

// Stage 1: every input read (InputError before anything is written), every
// map judged against every measurement.
// The time scale from a calibration (here or in an earlier run's
// calibration.json) goes into the conventions every map is judged with.
void calibrate(CompareOptions& o, CompareResult& res) {
  if (!o.time_scale_from.empty()) {
    if (!fs::is_regular_file(o.time_scale_from))
      throw InputError("{time_scale_from} " + o.time_scale_from.string() + " does not exist (give a calibration.json)");
    const io::Json j = io::read_json(o.time_scale_from);
    if (!j.contains("tau_s") || !j["tau_s"].is_number() || !(j["tau_s"].get<double>() > 0))
      throw InputError("{time_scale_from} " + o.time_scale_from.string() + " holds no positive tau_s (not a calibration)");
    o.conventions.turing_time_scale_s = j["tau_s"].get<double>();
    o.time_scale_source = "calibrated earlier (" + o.time_scale_from.string() + "): " + j.value("sentence", std::string());
    return;
  }
  if (o.calibrate_on.empty()) return;
  const RateMap* turing = nullptr;
  for (const RateMap& m : res.maps)
    if (m.simulator == "turing") {
      turing = &m;
      break;
    }
  if (!turing) throw InputError("{calibrate_on} needs a Turing map among {sim} to calibrate against");
  std::vector<compare::DemPoint> pts;
  for (const auto& p : o.calibrate_on) {
    auto v = compare::read_dem_points(p);
    pts.insert(pts.end(), v.begin(), v.end());
  }
  res.calibration = compare::calibrate_time_scale(pts, *turing, o.correspondence);
  res.calibration_map = turing->source.string();
  if (res.calibration->ok) {
    o.conventions.turing_time_scale_s = res.calibration->tau_s;
    std::string on;
    for (const auto& p : o.calibrate_on) on += (on.empty() ? "" : ", ") + p.string();
    o.time_scale_source = "calibrated on the DEM rates of " + on + " against " + res.calibration_map + ": " +
                          res.calibration->sentence;
  }
}

CompareResult judge(CompareOptions& o) {
  CompareResult res;
  for (const MeasuredInput& in : o.measured) res.measurements.push_back(compare::read_measurement(in.path, in.label));
  for (const auto& p : o.maps) res.maps.push_back(compare::read_rate_map(p));
  calibrate(o, res);
  for (const RateMap& map : res.maps) {
    std::vector<Consistency> row;
    for (const Measurement& m : res.measurements)
      row.push_back(compare::consistent_region(map, m.a_per_s, m.a_ci95_lo, m.a_ci95_hi, o.conventions));
    res.consistency.push_back(std::move(row));
  }
  return res;
}

// Stage 2: the figures (a missing gnuplot leaves them out, never fails the run).
void draw_figures(const CompareOptions& o, const CompareResult& res, const OutputDir& out, ReportData& rd) {
  if (plot_fits(res.measurements, out.file("fit.png"))) rd.figures["fit"] = "fit.png";
  if (plot_levels(res.measurements, out.file("level_sensitivity.png"))) rd.figures["levels"] = "level_sensitivity.png";
  if (res.measurements.size() > 1 && plot_measurements(res.measurements, out.file("measurements.png")))
    rd.figures["measurements"] = "measurements.png";
  for (std::size_t k = 0; k < res.maps.size(); ++k) {
    const std::string png = "map_" + std::to_string(k + 1) + "_" + res.maps[k].simulator + ".png";
    const bool ok = plot_map(res.maps[k], res.consistency[k][0], res.measurements.front(), o.conventions, out.file(png));
    rd.map_figures.push_back(ok ? png : "");
  }
}

io::Json measurement_json(const Measurement& m, const compare::Conventions& c) {
  return io::Json{{"label", m.label},
                  {"source", m.source.string()},
                  {"kind", m.kind},
                  {"a_per_s", m.a_per_s},
                  {"a_stderr", m.a_stderr},
                  {"a_ci95", {m.a_ci95_lo, m.a_ci95_hi}},
                  {"r2", m.r2},
                  {"a_q_log10_per_s", compare::height_rate_to_charge_log10(m.a_per_s, c)},
                  {"a_q_log10_ci95",
                   {compare::height_rate_to_charge_log10(m.a_ci95_lo, c),
                    compare::height_rate_to_charge_log10(m.a_ci95_hi, c)}},
                  {"level_sensitivity", m.level_sensitivity ? io::Json("present") : io::Json("absent")},
                  {"warnings", m.warnings}};
}

io::Json conventions_json(const CompareOptions& o) {
  const compare::Conventions& c = o.conventions;
  return {{"log_base", {{"measured", "e (a is the natural-log rate of h)"}, {"maps", "10 (decades of the mean charge)"}}},
          {"rate_ln_from_log10", "rate_ln = rate_log10 * ln 10"},
          {"exponent_n", c.exponent_n},
          {"relation", "a_h = n * a_q (h ~ KE/F, F ~ q^n)"},
          {"measured_to_map", "a_q,log10 = a / (n ln 10)"},
          {"time_scale",
           {{"turing_s_per_model_time_unit", c.has_time_scale() ? io::Json(c.turing_time_scale_s) : io::Json(nullptr)},
            {"source", c.has_time_scale() ? o.time_scale_source
                                          : std::string("none: Turing maps are compared by the onset side only")},
            {"dem", "seconds (simulated time)"}}},
          {"z", c.z}};
}

io::Json map_json(const CompareResult& res, std::size_t k, const compare::Conventions& c, ReportData& rd) {
  const RateMap& map = res.maps[k];
  std::size_t done = 0;
  for (int d : map.done) done += d != 0;
  const Consistency& k0 = res.consistency[k][0];
  io::Json mj;
  mj["file"] = map.source.string();
  mj["shipped_with_selfcharge"] = res.is_shipped(map);
  mj["simulator"] = map.simulator;
  mj["bed"] = map.bed;
  mj["parameters"] = {map.x_name, map.y_name};
  mj["time_unit"] = map.time_unit;
  mj["rate_source"] = map.rate_source;
  mj["points"] = map.x.size() * map.y.size();
  mj["points_done"] = done;
  mj["mode"] = compare::to_string(k0.mode);
  mj["measured_in_map_units"] = {{"value", k0.target}, {"ci95", {k0.target_lo, k0.target_hi}},
                                 {"unit", "decades/" + map.time_unit}};
  const io::Json reg = region_json(map, k0);
  mj["consistent"] = {{"any", reg["any"]}, {"region", reg["region"]}};
  io::Json by = io::Json::array();
  for (std::size_t j = 0; j < res.measurements.size(); ++j) {
    io::Json e = region_json(map, res.consistency[k][j]);
    e["label"] = res.measurements[j].label;
    e["sentence"] = res.consistency[k][j].sentence;
    by.push_back(e);
  }
  mj["by_measurement"] = by;
  std::string flip_sentence;
  mj["level_flip"] = level_flip(map, res.measurements.front(), k0, c, &flip_sentence);
  rd.flip_sentences.push_back(flip_sentence);
  mj["sentence"] = k0.sentence;
  mj["notes"] = map.notes;
  mj["figure"] = rd.map_figures[k];
  return mj;
}

io::Json calibration_json(const compare::Calibration& c, const std::string& map) {
  io::Json pts = io::Json::array();
  for (const auto& p : c.points)
    pts.push_back({{"source", p.dem.source},
                   {"chi_e", p.dem.chi_e},
                   {"eta", p.dem.eta},
                   {"rate_log10_per_s", p.dem.rate_log10_per_s},
                   {"rate_log10_stderr_per_s", p.dem.rate_log10_stderr_per_s},
                   {"A", p.A},
                   {"A_minus_B", p.AmB},
                   {"turing_rate_log10_per_unit", p.turing_rate_log10_per_unit},
                   {"predicted_log10_per_s", p.predicted_log10_per_s},
                   {"z", p.z},
                   {"held_out_predicted_log10_per_s", p.held_out_predicted_log10_per_s},
                   {"held_out_z", p.held_out_z}});
  return {{"ok", c.ok},
          {"status", c.status},
          {"turing_map", map},
          {"tau_s", c.ok ? io::Json(c.tau_s) : io::Json(nullptr)},
          {"tau_stderr_s", c.ok ? io::Json(c.tau_stderr_s) : io::Json(nullptr)},
          {"unit", "seconds per model time unit"},
          {"correspondence",
           {{"mode", compare::to_string(c.mode)},
            {"A", {{"per_chi_e", c.correspondence.a_A}}},
            {"A_minus_B", {{"at_eta_0", c.correspondence.b_0}, {"per_eta", c.correspondence.b_eta}}}}},
          {"chi2", c.chi2},
          {"dof", c.dof},
          {"chi2_per_dof", c.chi2_per_dof},
          {"fits", c.fits},
          {"points_used", c.points_used},
          {"points_outside_turing_map", c.points_outside},
          {"held_out", {{"method", "leave-one-out"}, {"rms_z", c.held_out_rms_z}, {"median_rel_err", c.held_out_median_rel_err}}},
          {"points", pts},
          {"sentence", c.sentence}};
}

// DEM rates against the calibrated Turing prediction, y = x drawn.
bool plot_calibration(const compare::Calibration& c, const fs::path& png) {
  std::vector<double> x, y, e, hx;
  for (const auto& p : c.points) {
    if (!std::isfinite(p.predicted_log10_per_s)) continue;
    x.push_back(p.predicted_log10_per_s);
    y.push_back(p.dem.rate_log10_per_s);
    e.push_back(p.dem.rate_log10_stderr_per_s);
    hx.push_back(p.held_out_predicted_log10_per_s);
  }
  if (x.empty()) return false;
  double lo = 0, hi = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (double v : {x[i], y[i] - e[i], y[i] + e[i], hx[i]})
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  const double pad = 0.08 * (hi - lo + 1e-30);
  std::ostringstream s;
  s << io::datablock("c", {x, y, e, hx});
  s << "set title " << quoted("DEM rates against the Turing map with tau = " + f4(c.tau_s) + " s/unit (chi2/dof = " +
                              f4(c.chi2_per_dof) + ")") << " noenhanced\n"
    << "set xlabel 'Turing prediction R(A, A - B)/tau [decades/s]'\nset ylabel 'DEM rate [decades/s]'\nset grid\n"
    << "set xrange [" << lo - pad << ":" << hi + pad << "]\nset yrange [" << lo - pad << ":" << hi + pad << "]\n"
    << "set size ratio -1\nset key top left box opaque noenhanced\n"
    << "plot x with lines dt 2 lc rgb '#555555' title 'y = x', $c using 1:2:3 with yerrorbars pt 7 ps 1.3 lc rgb "
       "'#b2182b' title 'fit to all points', $c using 4:2 with points pt 6 ps 1.6 lc rgb '#2166ac' title 'held out "
       "(fit without the point)'\n";
  return io::render_png(s.str(), png, {750, 700});
}

// Stage 3: summary.json (docs/contract.md keys first).
io::Json summary_json(const CompareOptions& o, const CompareResult& res, const JobContext& ctx, ReportData& rd) {
  const compare::Conventions& c = o.conventions;
  io::Json s;
  s["measured"] = measurement_json(res.measurements.front(), c);
  s["conventions"] = conventions_json(o);
  io::Json ms = io::Json::array();
  for (const Measurement& m : res.measurements) ms.push_back(measurement_json(m, c));
  s["measurements"] = ms;
  io::Json diffs = io::Json::array();
  for (std::size_t i = 0; i < res.measurements.size(); ++i)
    for (std::size_t j = i + 1; j < res.measurements.size(); ++j) {
      const auto d = compare::difference(res.measurements[i], res.measurements[j], c.z);
      diffs.push_back({{"a", res.measurements[i].label},
                       {"b", res.measurements[j].label},
                       {"delta_a_per_s", d.delta},
                       {"sigma_per_s", d.sigma},
                       {"z_score", d.z_score},
                       {"differ", d.differ}});
      rd.differences.push_back(d);
    }
  s["differences"] = diffs;
  io::Json maps = io::Json::array();
  for (std::size_t k = 0; k < res.maps.size(); ++k) maps.push_back(map_json(res, k, c, rd));
  s["maps"] = maps;
  if (res.calibration) s["calibration"] = calibration_json(*res.calibration, res.calibration_map);
  s["report"] = "report.html";
  s["report_md"] = "report.md";
  s["version"] = version_text();
  s["command_line"] = ctx.command_line;
  return s;
}

}  // namespace

std::filesystem::path shipped_dem_map() {
  namespace fs = std::filesystem;
  const fs::path rel = fs::path("maps") / "dem_paper_map.h5";
  std::error_code ec;
  if (const char* d = std::getenv("SELFCHARGE_DATA_DIR"); d && *d) {
    const fs::path p = fs::path(d) / rel;
    return fs::exists(p, ec) ? p : fs::path();
  }
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path p = exe.parent_path().parent_path() / "share" / "selfcharge" / "sample_data" / rel;
    if (fs::exists(p, ec)) return p;
  }
  const fs::path p = fs::path(SELFCHARGE_SOURCE_DIR) / "sample_data" / rel;
  return fs::exists(p, ec) ? p : fs::path();
}

CompareResult run_compare(const CompareOptions& options, const JobContext& ctx) {
  std::string err;
  if (!options.IsValid(&err)) throw InputError(err);
  CompareOptions o = options;  // the calibration fills in the time scale
  const std::filesystem::path shipped = shipped_dem_map();
  const bool implicit = o.maps.empty();
  if (implicit) {
    if (shipped.empty())
      throw InputError("no {sim} given, and the DEM map shipped with selfcharge (sample_data/maps/dem_paper_map.h5) "
                       "is not installed here; give {sim} MAP.h5");
    o.maps.push_back(shipped);
  }
  CompareResult res = judge(o);
  res.shipped_map = shipped;
  res.shipped_map_implicit = implicit;
  OutputDir out(o.output.out_dir, o.output.force);
  ReportData rd;
  rd.options = &o;
  rd.result = &res;
  draw_figures(o, res, out, rd);
  if (res.calibration && plot_calibration(*res.calibration, out.file("calibration.png")))
    rd.figures["calibration"] = "calibration.png";
  res.summary = summary_json(o, res, ctx, rd);
  rd.summary = &res.summary;
  write_text_atomic(out.file("report.md"), report_markdown(rd));
  write_text_atomic(out.file("report.html"), report_html(rd, out.path()));
  if (res.calibration) io::write_json(out.file("calibration.json"), res.summary["calibration"]);
  io::write_json(out.file("summary.json"), res.summary);
  out.commit();
  if (!ctx.quiet) {
    for (const auto& mj : res.summary["maps"])
      std::fprintf(stderr, "compare: %s\n", mj["sentence"].get<std::string>().c_str());
    if (res.calibration) std::fprintf(stderr, "compare: calibration: %s\n", res.calibration->sentence.c_str());
    std::fprintf(stderr, "compare: wrote %s\n", out.file("report.html").string().c_str());
  }
  return res;
}

}  // namespace selfcharge::pipeline
