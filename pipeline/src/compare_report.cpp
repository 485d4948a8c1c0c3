// report.md and report.html of the compare job from one document model.
#include "compare_report.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "selfcharge/core/constants.hpp"

namespace selfcharge::pipeline {

namespace {

using compare::Measurement;
using compare::RateMap;

struct Element {
  enum Kind { kH1, kH2, kH3, kPara, kTable, kFigure, kPre } kind;
  std::string text;                            // heading, paragraph, caption, pre text
  std::vector<std::vector<std::string>> rows;  // table (first row: header)
  std::string file;                            // figure
};
using Doc = std::vector<Element>;

std::string g(double v, const char* fmt = "%.4g") {
  if (!std::isfinite(v)) return "n/a";
  char b[48];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

std::string interval(double lo, double hi) { return "[" + g(lo) + ", " + g(hi) + "]"; }

// The document, built section by section.
class Builder {
 public:
  explicit Builder(const ReportData& d) : d_(d), o_(*d.options), r_(*d.result), c_(o_.conventions) {}
  Doc build() {
    h1("selfcharge compare: measured decay rate against simulated charging rates");
    verdict();
    conventions();
    measurements();
    fit_and_levels();
    calibration();
    maps();
    versions();
    return doc_;
  }

 private:
  void h1(std::string t) { doc_.push_back({Element::kH1, std::move(t), {}, ""}); }
  void h2(std::string t) { doc_.push_back({Element::kH2, std::move(t), {}, ""}); }
  void h3(std::string t) { doc_.push_back({Element::kH3, std::move(t), {}, ""}); }
  void para(std::string t) { doc_.push_back({Element::kPara, std::move(t), {}, ""}); }
  void table(std::vector<std::vector<std::string>> rows) { doc_.push_back({Element::kTable, "", std::move(rows), ""}); }
  void figure(const std::string& file, std::string caption) {
    if (!file.empty()) doc_.push_back({Element::kFigure, std::move(caption), {}, file});
  }
  void pre(std::string t) { doc_.push_back({Element::kPre, std::move(t), {}, ""}); }
  std::string figure_file(const char* key) const { return d_.figures.count(key) ? d_.figures.at(key) : ""; }
  static std::string sim_name(const RateMap& m) { return m.simulator == "dem" ? "DEM" : "Turing"; }

  // Beside every DEM map: how the DEM's charging time scale compares with
  // the paper's, as measured (docs/studies/time_scale.md). A DEM rate in
  // decades per second is only as good as the first-touch reading it was run
  // with, and the reading moves it by orders of magnitude.
  static constexpr const char* kDemTimeScale =
      "DEM time scale against the paper's (measured on the paper's 1000-grain bed, eta = 1, "
      "docs/studies/time_scale.md): the paper's bed saturates after about 5 s, of order one decade per second, "
      "and small chi_e decays. At the default first-touch reading (a pair re-armed after a 0.25 R gap) ours "
      "charges at 3.8 +- 0.9 decades/s at chi_e = 0.6 (three seeds) and 6.3 at chi_e = 1, saturating 0.8-1.3 s "
      "after the first kick; chi_e = 0.4 grows late (1.2-2.8) and chi_e = 0.2 decays, as in the paper's Fig. 2b, c. "
      "After a 0.05 R gap every chi_e grows (38 decades/s at 0.6, saturated within 0.33 s); after 0.5 R or once "
      "per encounter nothing grows. The counted touches set the rate, and no reading reproduces the paper's "
      "saturation at R_cg ~ 1 in the fastest-charging layers (ours 0.03-0.12). Read a DEM rate as the rate under "
      "its first-touch reading (the map's bed text names it), and a growing point's seed-to-seed spread as about "
      "a quarter of its rate (0.9 decades/s at chi_e = 0.6), larger than its fit error.";

  // One sentence per map first.
  void verdict() {
    h2("Verdict");
    for (std::size_t k = 0; k < r_.maps.size(); ++k) {
      std::string s = r_.consistency[k][0].sentence;
      if (!d_.flip_sentences[k].empty()) s += " " + d_.flip_sentences[k];
      para(sim_name(r_.maps[k]) + " (" + r_.maps[k].source.string() + "): " + s);
    }
  }

  void conventions() {
    h2("Conventions");
    table({{"quantity", "convention"},
           {"measured a", "natural-log rate of h(t) = h0 + h1 exp(-a t), 1/s (paper Fig. 7c)"},
           {"simulated rates", "slopes of log10 of the mean charge, decades per time unit (paper Figs. 2c, 6c); rate_ln = rate_log10 * ln 10"},
           {"height vs charge", "a_h = n * a_q with n = " + g(c_.exponent_n) + " (h ~ KE/F and F ~ q^n; n = 2 for F ~ q^2)"},
           {"measured a on a map", "a_q,log10 = a / (n ln 10) = a / " + g(c_.exponent_n * constants::ln10) + " decades/s"},
           {"Turing time scale",
            c_.has_time_scale() ? g(c_.turing_time_scale_s) + " s per model time unit (" + o_.time_scale_source + ")"
                                : "none given: Turing maps are compared only by the dimensionless onset side (a measured growth is consistent with the points that grow)"},
           {"intervals", "measured: its 95% interval; map point: rate ± " + g(c_.z) + " standard errors (its value alone when no error is known); consistent when they overlap"}});
    para("Without the exponent the paper set a = 1.31 1/s beside log10 slopes directly; with n = 2 it is " +
         g(1.31 / (2 * constants::ln10), "%.3f") + " decades/s of charge, a factor 2 ln 10 = 4.6 apart.");
  }

  void measurements() {
    h2("Measurements");
    std::vector<std::vector<std::string>> mt = {
        {"label", "source", "a [1/s]", "95% interval", "r^2", "a_q [decades/s]", "a_q 95% interval"}};
    for (const Measurement& m : r_.measurements)
      mt.push_back({m.label, m.source.string() + " (" + m.kind + ")", g(m.a_per_s) + " ± " + g(m.a_stderr),
                    interval(m.a_ci95_lo, m.a_ci95_hi), g(m.r2),
                    g(compare::height_rate_to_charge_log10(m.a_per_s, c_)),
                    interval(compare::height_rate_to_charge_log10(m.a_ci95_lo, c_),
                             compare::height_rate_to_charge_log10(m.a_ci95_hi, c_))});
    table(mt);
    for (const Measurement& m : r_.measurements)
      for (const auto& w : m.warnings) para("Note on " + m.label + ": " + w);
    if (r_.measurements.size() < 2) return;
    std::size_t k = 0;
    for (std::size_t i = 0; i < r_.measurements.size(); ++i)
      for (std::size_t j = i + 1; j < r_.measurements.size(); ++j, ++k) {
        const auto& df = d_.differences[k];
        para(r_.measurements[j].label + " minus " + r_.measurements[i].label + ": " + g(df.delta) + " ± " +
             g(df.sigma) + " 1/s (z = " + g(df.z_score, "%.2f") + "): " +
             (df.differ ? "they differ at the " + g(c_.z) + "-sigma level."
                        : "they do not differ at the " + g(c_.z) + "-sigma level."));
      }
    figure(figure_file("measurements"), "The measurements side by side.");
  }

  void fit_and_levels() {
    h3("h(t) and its fit");
    if (d_.figures.count("fit"))
      figure(figure_file("fit"), "Bed height at the chosen gray level with the fitted h0 + h1 exp(-a t).");
    else
      para("No h(t) data: every measurement is a fit JSON (only its fit object is known).");
    h3("Sensitivity to the gray level");
    for (const Measurement& m : r_.measurements) {
      if (!m.level_sensitivity) {
        para(m.label + ": the input holds no level_sensitivity, so the dependence of a on the chosen gray level is not "
             "known here; the comparison below uses the chosen level only.");
        continue;
      }
      const auto& l = *m.level_sensitivity;
      std::vector<std::vector<std::string>> lt = {{"gray level", "a [1/s]", "stderr [1/s]"}};
      for (std::size_t i = 0; i < l.levels.size(); ++i) lt.push_back({g(l.levels[i]), g(l.a_per_s[i]), g(l.a_stderr[i])});
      para(m.label + ": a at gray levels around the chosen one (" + g(m.level) + "); the analyze job judged them " +
           (l.consistent ? "consistent with each other." : "NOT consistent with each other."));
      table(lt);
    }
    figure(figure_file("levels"), "a against the gray level.");
  }

  void calibration() {
    if (!r_.calibration) return;
    const compare::Calibration& c = *r_.calibration;
    h2("Turing time scale calibrated on DEM rates");
    para(c.sentence);
    para("Correspondence " + std::string(compare::to_string(c.mode)) +
         (c.mode == compare::CorrespondenceMode::kPaper
              ? ": the paper's A ~ chi_e, A - B ~ eta read as a linear map through its Fig. 5b, c pairs."
              : ": A = a chi_e, A - B = b0 + b1 eta fitted with tau.") +
         " Turing map: " + r_.calibration_map + ".");
    std::vector<std::vector<std::string>> t = {{"DEM point", "chi_e", "eta", "DEM rate [dec/s]", "A", "A - B",
                                                "Turing [dec/unit]", "predicted [dec/s]", "z", "held out [dec/s]",
                                                "held-out z"}};
    for (const auto& p : c.points)
      t.push_back({p.dem.source, g(p.dem.chi_e), g(p.dem.eta),
                   g(p.dem.rate_log10_per_s) + " ± " + g(p.dem.rate_log10_stderr_per_s), g(p.A), g(p.AmB),
                   g(p.turing_rate_log10_per_unit), g(p.predicted_log10_per_s), g(p.z, "%.2f"),
                   g(p.held_out_predicted_log10_per_s), g(p.held_out_z, "%.2f")});
    table(t);
    figure(figure_file("calibration"), "DEM rates against the calibrated Turing prediction (y = x dashed), the "
                                       "held-out predictions open.");
  }

  void maps() {
    h2("Rate maps");
    para("The simulated beds are not the experiment's. Experiment: hollow glass spheres of 125-150 um diameter "
         "(0.14 g/cm^3: 1.4e-7 to 2.5e-7 g each) vibrated at 2 kHz on a plate under microgravity, a bed of about 9 "
         "diameters. Each map says which bed it comes from.");
    for (std::size_t k = 0; k < r_.maps.size(); ++k) one_map(k);
  }

  void one_map(std::size_t k) {
    const RateMap& map = r_.maps[k];
    const compare::Consistency& k0 = r_.consistency[k][0];
    h3(sim_name(map) + " map: " + map.source.string());
    std::size_t done = 0, rated = 0;
    for (std::size_t i = 0; i < map.rate_log10.size(); ++i) {
      done += map.done[i] != 0;
      rated += map.done[i] && std::isfinite(map.rate_log10[i]);
    }
    table({{"map", sim_name(map)},
           {"bed / model", map.bed},
           {"parameters", map.x_name + " (" + std::to_string(map.nx()) + " values, " + g(map.x.front()) + " to " +
                              g(map.x.back()) + ") x " + map.y_name + " (" + std::to_string(map.ny()) + " values, " +
                              g(map.y.front()) + " to " + g(map.y.back()) + ")"},
           {"points", std::to_string(done) + " of " + std::to_string(map.rate_log10.size()) + " computed, " +
                          std::to_string(rated) + " with a rate"},
           {"rates from", map.rate_source + ", decades per " + map.time_unit},
           {"compared by", k0.mode == compare::CompareMode::kRate
                               ? "rate: the measured a is " + g(k0.target) + " decades per " + map.time_unit +
                                     ", 95% band " + interval(k0.target_lo, k0.target_hi)
                               : "onset side only (no time scale for model time units)"}});
    if (r_.is_shipped(map))
      para(std::string(r_.shipped_map_implicit ? "No map was given (--sim), so this is the" : "This is the") +
           " paper-size DEM map shipped with selfcharge: " + map.source.string() +
           " (how it was made: its sweep and DEM configs, below; docs/studies/dem_paper_map.md).");
    for (const auto& n : map.notes) para("Note: " + n);
    if (map.simulator == "dem") para(kDemTimeScale);
    for (std::size_t j = 0; j < r_.measurements.size(); ++j)
      para(r_.measurements[j].label + ": " + r_.consistency[k][j].sentence);
    if (!d_.flip_sentences[k].empty()) para(d_.flip_sentences[k]);
    const std::string& first = r_.measurements.front().label;
    figure(d_.map_figures[k],
           "Rate map (colour, decades per " + map.time_unit + ")" +
               (k0.mode == compare::CompareMode::kRate
                    ? ", the measured rate of " + first +
                          " as an iso-line (solid) with its 95% band (dashed) where they cross the map"
                    : std::string(", compared by onset side only (no iso-line: no time scale)")) +
               ", the points consistent with " + first + " circled red, points without a rate marked x" +
               (map.onset.empty() ? std::string(".")
                                  : std::string(", the predicted no-growth region (onset false) hatched violet.")));
  }

  void versions() {
    h2("Versions and inputs");
    std::string inputs = d_.summary->value("version", std::string()) + "\ncommand: " +
                         d_.summary->value("command_line", std::string());
    for (const auto& m : o_.measured) inputs += "\nmeasured: " + m.path.string();
    for (const auto& p : o_.maps) inputs += "\nmap: " + p.string();
    pre(inputs);
    for (const RateMap& map : r_.maps)
      if (!map.config_text.empty()) {
        para("Sweep config of " + map.source.string() + ":");
        pre(map.config_text);
      }
  }

  const ReportData& d_;
  const CompareOptions& o_;
  const CompareResult& r_;
  const compare::Conventions& c_;
  Doc doc_;
};

Doc build(const ReportData& d) { return Builder(d).build(); }

std::string md_cell(const std::string& s) {
  std::string o;
  for (char ch : s) o += ch == '|' ? std::string("\\|") : std::string(1, ch);
  return o;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    switch (ch) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += ch;
    }
  }
  return o;
}

std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += t[(v >> 6) & 63];
    out += t[v & 63];
  }
  if (i + 1 == in.size()) {
    const unsigned v = static_cast<unsigned char>(in[i]) << 16;
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == in.size()) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8);
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += t[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

}  // namespace

std::string report_markdown(const ReportData& d) {
  std::ostringstream s;
  for (const Element& e : build(d)) {
    switch (e.kind) {
      case Element::kH1: s << "# " << e.text << "\n\n"; break;
      case Element::kH2: s << "## " << e.text << "\n\n"; break;
      case Element::kH3: s << "### " << e.text << "\n\n"; break;
      case Element::kPara: s << e.text << "\n\n"; break;
      case Element::kPre: s << "```\n" << e.text << "\n```\n\n"; break;
      case Element::kFigure: s << "![" << e.text << "](" << e.file << ")\n\n*" << e.text << "*\n\n"; break;
      case Element::kTable:
        for (std::size_t i = 0; i < e.rows.size(); ++i) {
          s << "|";
          for (const auto& cell : e.rows[i]) s << " " << md_cell(cell) << " |";
          s << "\n";
          if (i == 0) {
            s << "|";
            for (std::size_t k = 0; k < e.rows[0].size(); ++k) s << "---|";
            s << "\n";
          }
        }
        s << "\n";
        break;
    }
  }
  return s.str();
}

std::string report_html(const ReportData& d, const std::filesystem::path& dir) {
  std::ostringstream s;
  s << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
    << "<title>selfcharge compare report</title>\n<style>\n"
    << "body{font-family:sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;line-height:1.45;color:#222}\n"
    << "table{border-collapse:collapse;margin:0.5em 0 1em}td,th{border:1px solid #bbb;padding:3px 8px;text-align:left;vertical-align:top}\n"
    << "th{background:#eee}figure{margin:1em 0}img{max-width:100%;border:1px solid #ddd}figcaption{font-size:90%;color:#444}\n"
    << "pre{background:#f6f6f6;padding:0.5em;white-space:pre-wrap}\n</style></head><body>\n";
  for (const Element& e : build(d)) {
    switch (e.kind) {
      case Element::kH1: s << "<h1>" << html_escape(e.text) << "</h1>\n"; break;
      case Element::kH2: s << "<h2>" << html_escape(e.text) << "</h2>\n"; break;
      case Element::kH3: s << "<h3>" << html_escape(e.text) << "</h3>\n"; break;
      case Element::kPara: s << "<p>" << html_escape(e.text) << "</p>\n"; break;
      case Element::kPre: s << "<pre>" << html_escape(e.text) << "</pre>\n"; break;
      case Element::kFigure: {
        std::ifstream in(dir / e.file, std::ios::binary);
        std::stringstream bytes;
        bytes << in.rdbuf();
        s << "<figure><img alt=\"" << html_escape(e.file) << "\" src=\"data:image/png;base64," << base64(bytes.str())
          << "\"><figcaption>" << html_escape(e.text) << "</figcaption></figure>\n";
        break;
      }
      case Element::kTable:
        s << "<table>\n";
        for (std::size_t i = 0; i < e.rows.size(); ++i) {
          s << "<tr>";
          for (const auto& cell : e.rows[i]) s << (i == 0 ? "<th>" : "<td>") << html_escape(cell) << (i == 0 ? "</th>" : "</td>");
          s << "</tr>\n";
        }
        s << "</table>\n";
        break;
    }
  }
  s << "</body></html>\n";
  return s.str();
}

}  // namespace selfcharge::pipeline
