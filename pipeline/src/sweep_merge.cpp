// The sweep's merge step (sweep.hpp): every finished point on disk into
// rate_map.h5 (dimension scales on both axes, so xarray selects by χe/η or
// A/A−B), rate_map.png and the summary.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>

#include "selfcharge/compare/plots.hpp"
#include "selfcharge/core/constants.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/io/h5.hpp"
#include "selfcharge/pipeline/sweep.hpp"

namespace selfcharge::pipeline {

namespace fs = std::filesystem;

namespace {

double num(const io::Json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : std::nan("");
}

// j[a][b]... as a number, NaN where absent or not a number.
double num_at(const io::Json& j, std::initializer_list<const char*> path) {
  const io::Json* at = &j;
  for (const char* k : path) {
    if (!at->is_object() || !at->contains(k)) return std::nan("");
    at = &(*at)[k];
  }
  return at->is_number() ? at->get<double>() : std::nan("");
}

// What ended a DEM point's run (summary.json stopped_because) as CF flag
// values: the index in this table; the last is anything else.
struct StopReason {
  const char* stopped_because;
  const char* meaning;
};
constexpr StopReason kStopReasons[] = {{"", "not_finished"},
                                       {"t_end_s", "t_end_s"},
                                       {"rate_known: growth then saturation", "rate_known_growth_then_saturation"},
                                       {"rate_known: decay", "rate_known_decay"},
                                       {"rate_known: flat", "rate_known_flat"},
                                       {"eta = 0: not run", "eta_zero_not_run"},
                                       {"", "other"}};
constexpr std::size_t kStopOther = std::size(kStopReasons) - 1;
std::uint8_t stop_code(const std::string& why) {
  for (std::size_t f = 1; f < kStopOther; ++f)
    if (why == kStopReasons[f].stopped_because) return static_cast<std::uint8_t>(f);
  return static_cast<std::uint8_t>(kStopOther);
}

// A DEM point's record beyond its rate (summary.json keys), one 2-D dataset each.
struct DemColumn {
  const char* name;
  std::initializer_list<const char*> key;
  const char* units;
  const char* long_name;
};
const DemColumn kDemColumns[] = {
    {"touches_per_grain_per_s", {"touches_per_grain_per_s"}, "1/s",
     "first touches a grain takes part in per second, over the fit window"},
    {"retouch_fraction", {"retouch_fraction"}, "1", "share of contact starts that were re-touches, over the fit window"},
    {"log10_gain_per_touch", {"log10_gain_per_touch"}, "decades", "decades of q-bar per grain-touch (rate / touches)"},
    {"q_bar_final_C", {"q_bar_final_C"}, "C", "q-bar at the end of the run (saturation where the run saturated)"},
    {"r_cg_bed_final", {"r_cg", "bed_final"}, "1", "R_cg over the whole bed at the end of the run"},
    {"r_cg_fastest_layers_final", {"r_cg", "fastest_layers_final"}, "1",
     "R_cg over the three fastest-charging slices at the end of the run"},
    {"most_charged_layer_D", {"bed_state", "most_charged_layer_D"}, "mean diameters",
     "height of the most-charged one-diameter slice over the charging window"},
    {"agitation_s", {"agitation_s"}, "s", "simulated time kicked"},
};

struct Merged {
  std::size_t nx = 0, ny = 0;
  std::vector<double> rate, stderr_, disp_ln;
  std::size_t eta_zero_not_run = 0;
  std::vector<std::uint8_t> done, onset;
  std::vector<std::int64_t> seed;
  std::size_t with_rate = 0, done_count = 0;
  // DEM: the record beyond the rate, and log10 q-bar on a common coarse clock.
  std::vector<std::vector<double>> columns;
  std::vector<std::uint8_t> stop;
  std::vector<double> wall_s;  // provenance, not data: an attribute (maps of equal runs stay equal)
  double coarse_interval_s = 0;
  std::vector<std::vector<double>> coarse;  // per point, index k: t = k * interval
};

}  // namespace

io::Json merge_sweep(const SweepConfig& c, const fs::path& dir, const JobContext& ctx) {
  Merged m;
  m.nx = c.x.values.size();
  m.ny = c.y.values.size();
  const std::size_t n = m.nx * m.ny;
  m.rate.assign(n, std::nan(""));
  m.stderr_.assign(n, std::nan(""));
  m.disp_ln.assign(n, std::nan(""));
  m.done.assign(n, 0);
  m.onset.assign(n, 0);
  m.seed.assign(n, 0);
  const bool dem = c.simulator == SweepSimulator::kDem;
  if (dem) {
    m.columns.assign(std::size(kDemColumns), std::vector<double>(n, std::nan("")));
    m.stop.assign(n, 0);
    m.wall_s.assign(n, std::nan(""));
    m.coarse.resize(n);
  }
  std::vector<std::string> notes;
  for (std::size_t i = 0; i < n; ++i) {
    m.seed[i] = static_cast<std::int64_t>(c.seed + c.seed_stride * i);
    const fs::path s = dir / "points" / sweep_point_name(i) / "summary.json";
    if (!fs::exists(s)) continue;
    const io::Json j = io::read_json(s);
    m.done[i] = 1;
    ++m.done_count;
    if (dem) {
      m.rate[i] = num(j, "rate_log10_per_s");
      m.stderr_[i] = num(j, "rate_log10_stderr_per_s");
    } else {
      // The run's fitted rate (after the transient, run-length independent)
      // and its standard error; the dispersion rate is the prediction.
      m.rate[i] = num(j, "rate_fit_log10_per_unit");
      m.stderr_[i] = num(j, "rate_fit_log10_stderr_per_unit");
      m.disp_ln[i] = num(j, "rate_dispersion_ln_per_unit");
      m.onset[i] = j.contains("onset") && j["onset"].is_boolean() && j["onset"].get<bool>();
    }
    if (dem) {
      for (std::size_t k = 0; k < std::size(kDemColumns); ++k) m.columns[k][i] = num_at(j, kDemColumns[k].key);
      m.stop[i] = stop_code(j.value("stopped_because", ""));
      m.wall_s[i] = num_at(j, {"wall_s"});
      if (j.contains("q_bar_coarse") && j["q_bar_coarse"].is_object()) {
        const io::Json& q = j["q_bar_coarse"];
        const double dt = num_at(q, {"interval_s"});
        if (m.coarse_interval_s == 0 && dt > 0) m.coarse_interval_s = dt;
        if (dt > 0 && q.contains("t_from_first_kick_s") && q.contains("log10_q_bar_C")) {
          const auto& ts = q["t_from_first_kick_s"];
          const auto& ys = q["log10_q_bar_C"];
          for (std::size_t r = 0; r < ts.size() && r < ys.size(); ++r) {
            if (!ts[r].is_number()) continue;
            const auto k = static_cast<std::size_t>(std::llround(ts[r].get<double>() / m.coarse_interval_s));
            if (m.coarse[i].size() <= k) m.coarse[i].resize(k + 1, std::nan(""));
            m.coarse[i][k] = ys[r].is_number() ? ys[r].get<double>() : std::nan("");
          }
        }
      }
    }
    if (std::isfinite(m.rate[i])) ++m.with_rate;
    if (dem && j.value("stopped_because", "") == "eta = 0: not run") ++m.eta_zero_not_run;
  }
  if (m.eta_zero_not_run > 0)
    notes.push_back(std::to_string(m.eta_zero_not_run) +
                    " point(s) at eta = 0 were not run: no charge can change there, so their rate is 0 exactly");
  if (dem && m.done_count > 0 && m.with_rate == 0)
    notes.push_back("no DEM point has a charging rate (rate_log10_per_s is null in every point's summary.json): "
                    "the map is all NaN, which says the runs gave no rate, not that the rate is zero");
  const std::string bed = sweep_bed_text(c);
  const std::string xs = c.x.name, ys = c.y.name;
  const std::string tu = dem ? "s" : "model time unit";
  {
    io::H5Writer w(dir / "rate_map.h5");
    w.write(xs, std::span<const double>(c.x.values), {m.nx},
            {dem ? "1" : "1/model time unit", dem ? "polarizability chi_e (axis 1)" : "polarisation growth rate A (axis 1)"});
    w.write(ys, std::span<const double>(c.y.values), {m.ny},
            {dem ? "1" : "1/model time unit", dem ? "neutralization efficiency eta (axis 0)" : "A - B (axis 0)"});
    std::vector<std::string> names;
    auto put = [&](const std::string& name, const std::vector<double>& v, const std::string& units,
                   const std::string& ln) {
      w.write(name, std::span<const double>(v), {m.ny, m.nx}, {units, ln});
      names.push_back(name);
    };
    std::vector<double> rate_ln(n);
    for (std::size_t i = 0; i < n; ++i) rate_ln[i] = m.rate[i] * constants::ln10;
    if (dem) {
      put("rate_log10_per_s", m.rate, "decades/s", "slope of log10 q-bar over its linear region (NaN: no rate)");
      put("rate_log10_stderr_per_s", m.stderr_, "decades/s", "standard error of rate_log10_per_s");
      put("rate_ln_per_s", rate_ln, "1/s", "rate_log10_per_s * ln 10");
    } else {
      std::vector<double> disp_log10(n);
      for (std::size_t i = 0; i < n; ++i) disp_log10[i] = m.disp_ln[i] / constants::ln10;
      put("rate_fit_log10_per_unit", m.rate, "decades/model time unit",
          "asymptotic rate of log10 mean|C| fitted after the transient (NaN: run too short or B < 0)");
      put("rate_fit_log10_stderr_per_unit", m.stderr_, "decades/model time unit",
          "standard error of rate_fit_log10_per_unit");
      put("rate_fit_ln_per_unit", rate_ln, "1/model time unit", "rate_fit_log10_per_unit * ln 10");
      put("rate_dispersion_ln_per_unit", m.disp_ln, "1/model time unit",
          "largest Re eigenvalue of the discrete operator");
      put("rate_dispersion_log10_per_unit", disp_log10, "decades/model time unit",
          "rate_dispersion_ln_per_unit / ln 10: the model's prediction (compare uses it)");
      w.write("onset", std::span<const std::uint8_t>(m.onset), {m.ny, m.nx},
              {"1", "paper's onset predicate A*Dc - B*Dp > 0 or A > B (0 = violet no-growth region)"});
      names.push_back("onset");
    }
    if (dem) {
      for (std::size_t k = 0; k < std::size(kDemColumns); ++k)
        put(kDemColumns[k].name, m.columns[k], kDemColumns[k].units, kDemColumns[k].long_name);
      w.write("stop_reason", std::span<const std::uint8_t>(m.stop), {m.ny, m.nx},
              {"1", "what ended the point's run (flag_meanings)"});
      std::vector<std::int64_t> flags;
      std::string meanings;
      for (std::size_t f = 0; f < std::size(kStopReasons); ++f) {
        flags.push_back(static_cast<std::int64_t>(f));
        meanings += (f ? " " : "") + std::string(kStopReasons[f].meaning);
      }
      w.set_attr("stop_reason", "flag_values", flags);
      w.set_attr("stop_reason", "flag_meanings", meanings);
      names.push_back("stop_reason");
      // Wall time per point ([y][x] flattened; NaN: not run here) and in all.
      double total = 0;
      for (double v : m.wall_s) total += std::isfinite(v) ? v : 0.0;
      w.set_attr("/", "point_wall_s", m.wall_s);
      w.set_attr("/", "points_wall_s", total);
      std::size_t nt = 0;
      for (const auto& v : m.coarse) nt = std::max(nt, v.size());
      if (nt > 0) {
        std::vector<double> tt(nt), q(n * nt, std::nan(""));
        for (std::size_t k = 0; k < nt; ++k) tt[k] = static_cast<double>(k) * m.coarse_interval_s;
        for (std::size_t i = 0; i < n; ++i)
          for (std::size_t k = 0; k < m.coarse[i].size(); ++k) q[i * nt + k] = m.coarse[i][k];
        w.write("time_from_first_kick_s", std::span<const double>(tt), {nt},
                {"s", "time since the first kick of log10_q_bar_C"});
        w.write("log10_q_bar_C", std::span<const double>(q), {m.ny, m.nx, nt},
                {"log10(C)", "log10 q-bar every interval of agitation (NaN: no sample, or the run ended)"});
        w.attach_scale("log10_q_bar_C", 0, ys);
        w.attach_scale("log10_q_bar_C", 1, xs);
        w.attach_scale("log10_q_bar_C", 2, "time_from_first_kick_s");
      }
    }
    w.write("done", std::span<const std::uint8_t>(m.done), {m.ny, m.nx}, {"1", "1: the point's run finished"});
    w.write("seed", std::span<const std::int64_t>(m.seed), {m.ny, m.nx}, {"1", "seed of the point's run"});
    names.push_back("done");
    names.push_back("seed");
    for (const auto& d : names) {
      w.attach_scale(d, 0, ys);
      w.attach_scale(d, 1, xs);
    }
    w.set_attr("/", "simulator", std::string(to_string(c.simulator)));
    w.set_attr("/", "parameters", std::vector<std::string>{xs, ys});
    w.set_attr("/", "x_axis", xs);
    w.set_attr("/", "y_axis", ys);
    w.set_attr("/", "time_unit", tu);
    if (!dem) w.set_attr("/", "prediction", std::string("rate_dispersion_log10_per_unit"));
    w.set_attr("/", "bed", bed);
    w.set_attr("/", "layout", std::string("2-D datasets are [") + ys + "][" + xs + "], " + xs + " fastest");
    w.set_attr("/", "points", static_cast<std::int64_t>(n));
    w.set_attr("/", "points_done", static_cast<std::int64_t>(m.done_count));
    w.set_attr("/", "sweep_config", c.source_text);
    w.set_attr("/", "version", std::string(version_text()));
    if (dem) {
      w.set_attr("/", "dem_config", c.dem.source_text);
      w.set_attr("/", "dem_config_source", c.dem_source);
    }
    w.close();
  }
  compare::HeatMapPlot p;
  p.title = std::string(dem ? "DEM" : "Turing") + " charging rate, " + std::to_string(m.done_count) + "/" +
            std::to_string(n) + " points: " + bed.substr(0, 90);
  p.x_label = dem ? "polarizability chi_e" : "A [1/model time unit]";
  p.y_label = dem ? "neutralization efficiency eta" : "A - B [1/model time unit]";
  p.cb_label = dem ? "rate [decades of q-bar per s]" : "rate [decades of mean|C| per model time unit]";
  p.x = c.x.values;
  p.y = c.y.values;
  // Turing: the prediction (dispersion rate); DEM: the fitted rate.
  std::vector<double> shown = m.rate;
  if (!dem)
    for (std::size_t i = 0; i < n; ++i) shown[i] = m.disp_ln[i] / constants::ln10;
  p.values = shown;
  p.no_data.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) p.no_data[i] = !m.done[i];
  if (!dem) {
    p.no_growth.assign(n, 0);
    for (std::size_t i = 0; i < n; ++i) p.no_growth[i] = m.done[i] && !m.onset[i] && std::isfinite(m.disp_ln[i]);
  }
  compare::plot_heat_map(p, dir / "rate_map.png");
  (void)ctx;
  io::Json s;
  s["points"] = n;
  s["points_done"] = m.done_count;
  s["parameters"] = {xs, ys};
  s["rate_map"] = "rate_map.h5";
  s["simulator"] = to_string(c.simulator);
  s["points_with_rate"] = m.with_rate;
  s["axes"] = {{xs, c.x.values}, {ys, c.y.values}};
  s["rate_unit"] = dem ? "decades/s" : "decades/model time unit";
  s["bed"] = bed;
  s["plot"] = "rate_map.png";
  s["notes"] = notes;
  s["version"] = version_text();
  return s;
}

}  // namespace selfcharge::pipeline
