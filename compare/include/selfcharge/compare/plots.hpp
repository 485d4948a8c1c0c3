#pragma once
// Rate-map heat maps (paper Figs. 2c, 6c) for the sweep and the compare
// report: one filled cell per grid point (any spacing), points without a
// rate marked ×, the no-growth region (Turing onset false) hatched violet as
// in Fig. 6c, the points consistent with a measurement circled, and
// iso-lines (the measured rate and its band) on top. Drawn by gnuplot
// through io::render_png (the script is kept beside the PNG).
#include <filesystem>
#include <string>
#include <vector>

#include "selfcharge/compare/compare.hpp"

namespace selfcharge::compare {

struct IsoLine {
  std::vector<Segment> segments;
  std::string title;
  bool dashed = false;
};

struct HeatMapPlot {
  std::string title, x_label, y_label, cb_label;
  std::vector<double> x, y;
  std::vector<double> values;    // [ny][nx]; NaN: no rate (drawn ×)
  std::vector<int> no_data;      // [ny][nx] 1: not computed (drawn ·); may be empty
  std::vector<int> no_growth;    // [ny][nx] 1: hatched violet; may be empty
  std::vector<int> consistent;   // [ny][nx] 1: circled; may be empty
  std::vector<IsoLine> iso_lines;
};

// false (and one warning line) when gnuplot is missing or fails.
bool plot_heat_map(const HeatMapPlot& p, const std::filesystem::path& png);

}  // namespace selfcharge::compare
