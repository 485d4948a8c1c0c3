// Heat maps through gnuplot: boxxyerror cells coloured by the palette, so
// irregular grids and missing points draw honestly (no interpolation).
#include "selfcharge/compare/plots.hpp"

#include <cmath>
#include <sstream>

#include "selfcharge/io/plot.hpp"

namespace selfcharge::compare {

namespace {

// Half-widths of the cells around each axis value (half the distance to the
// neighbours; a single value gets a unit-ish width).
std::vector<double> half_widths(const std::vector<double>& v) {
  std::vector<double> h(v.size(), 0.5);
  if (v.size() == 1) {
    h[0] = v[0] != 0 ? 0.05 * std::fabs(v[0]) : 0.5;
    return h;
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double left = i > 0 ? v[i] - v[i - 1] : v[i + 1] - v[i];
    const double right = i + 1 < v.size() ? v[i + 1] - v[i] : v[i] - v[i - 1];
    h[i] = 0.5 * std::min(left, right);
  }
  return h;
}

std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '\n') o += "\\n";  // gnuplot's own newline escape in double quotes
    else if (c == '"' || c == '\\') o += std::string("\\") + c;
    else o += c;
  }
  return o + "\"";
}

}  // namespace

bool plot_heat_map(const HeatMapPlot& p, const std::filesystem::path& png) {
  const std::size_t nx = p.x.size(), ny = p.y.size();
  const auto hx = half_widths(p.x), hy = half_widths(p.y);
  std::vector<std::vector<double>> cells(5), nodata(2), norate(2), nogrowth(4), cons(2);
  for (std::size_t j = 0; j < ny; ++j)
    for (std::size_t i = 0; i < nx; ++i) {
      const std::size_t k = j * nx + i;
      const double v = p.values[k];
      const bool missing = !p.no_data.empty() && p.no_data[k];
      if (missing) {
        nodata[0].push_back(p.x[i]);
        nodata[1].push_back(p.y[j]);
      } else if (std::isfinite(v)) {
        for (auto [col, val] : {std::pair{0, p.x[i]}, {1, p.y[j]}, {2, hx[i]}, {3, hy[j]}, {4, v}})
          cells[static_cast<std::size_t>(col)].push_back(val);
      } else {
        norate[0].push_back(p.x[i]);
        norate[1].push_back(p.y[j]);
      }
      if (!p.no_growth.empty() && p.no_growth[k]) {
        nogrowth[0].push_back(p.x[i]);
        nogrowth[1].push_back(p.y[j]);
        nogrowth[2].push_back(hx[i]);
        nogrowth[3].push_back(hy[j]);
      }
      if (!p.consistent.empty() && p.consistent[k]) {
        cons[0].push_back(p.x[i]);
        cons[1].push_back(p.y[j]);
      }
    }
  std::ostringstream s;
  s << "set title " << quoted(p.title) << " noenhanced\n"
    << "set xlabel " << quoted(p.x_label) << " noenhanced\nset ylabel " << quoted(p.y_label) << " noenhanced\n"
    << "set cblabel " << quoted(p.cb_label) << " noenhanced\n"
    << "set palette defined (0 '#440154', 1 '#3b528b', 2 '#21918c', 3 '#5ec962', 4 '#fde725')\n"
    << "set xrange [" << p.x.front() - hx.front() << ":" << p.x.back() + hx.back() << "]\n"
    << "set yrange [" << p.y.front() - hy.front() << ":" << p.y.back() + hy.back() << "]\n"
    << "set key outside bottom center horizontal noenhanced\nset tics out\nset format cb '%.3g'\n"
    << "set rmargin at screen 0.80\n";
  std::vector<std::string> plots;
  if (!cells[0].empty()) {
    s << io::datablock("cells", cells);
    plots.push_back("$cells using 1:2:3:4:5 with boxxyerror fs solid 1.0 noborder lc palette notitle");
  } else {
    // No rate anywhere: an empty frame with a note, so the figure still says so.
    s << "set label 1 'no rate at any point' at graph 0.5, graph 0.5 center\nunset colorbox\n";
  }
  if (!nogrowth[0].empty()) {
    s << io::datablock("nogrowth", nogrowth);
    plots.push_back("$nogrowth using 1:2:3:4 with boxxyerror fs transparent pattern 4 border lc rgb '#8f00ff' "
                    "title 'no growth predicted (onset false)'");
  }
  if (!norate[0].empty()) {
    s << io::datablock("norate", norate);
    plots.push_back("$norate using 1:2 with points pt 2 ps 2 lw 2 lc rgb 'black' title 'no rate (NaN)'");
  }
  if (!nodata[0].empty()) {
    s << io::datablock("nodata", nodata);
    plots.push_back("$nodata using 1:2 with points pt 7 ps 0.6 lc rgb 'gray40' title 'not computed'");
  }
  if (!cons[0].empty()) {
    s << io::datablock("cons", cons);
    plots.push_back("$cons using 1:2 with points pt 6 ps 2.6 lw 2.5 lc rgb 'red' title 'consistent with the measurement'");
  }
  int k = 0;
  for (const IsoLine& l : p.iso_lines) {
    if (l.segments.empty()) continue;
    const std::string name = "iso" + std::to_string(k++);
    s << "$" << name << " << EOD\n";
    for (const Segment& g : l.segments) s << g.x0 << " " << g.y0 << "\n" << g.x1 << " " << g.y1 << "\n\n";
    s << "EOD\n";
    plots.push_back("$" + name + " using 1:2 with lines lw " + (l.dashed ? "2 dt 2" : "3") +
                    " lc rgb 'black' title " + quoted(l.title));
  }
  if (plots.empty()) {
    s << "set key off\nplot NaN notitle\n";
  } else {
    s << "plot ";
    for (std::size_t i = 0; i < plots.size(); ++i) s << (i ? ", \\\n     " : "") << plots[i];
    s << "\n";
  }
  return io::render_png(s.str(), png, {900, 760});
}

}  // namespace selfcharge::compare
