#include "selfcharge/io/plot.hpp"

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "selfcharge/core/atomic_file.hpp"

namespace selfcharge::io {

std::string datablock(const std::string& name, const std::vector<std::vector<double>>& cols) {
  std::ostringstream os;
  os.precision(10);
  os << "$" << name << " << EOD\n";
  std::size_t n = cols.empty() ? 0 : cols[0].size();
  for (std::size_t r = 0; r < n; ++r) {
    for (std::size_t c = 0; c < cols.size(); ++c) {
      double v = cols[c][r];
      if (c) os << ' ';
      if (std::isfinite(v))
        os << v;
      else
        os << "NaN";
    }
    os << '\n';
  }
  os << "EOD\n";
  return os.str();
}

bool render_png(const std::string& script, const std::filesystem::path& png, PlotSize size) {
  std::filesystem::path gp = png;
  gp.replace_extension(".gp");
  AtomicFile out(png);
  std::ostringstream full;
  full << "set terminal pngcairo size " << size.width_px << "," << size.height_px
       << " enhanced font 'DejaVu Sans,11'\n"
       << "set output '" << out.tmp_path().string() << "'\n"
       << script << "\nunset output\n";
  // The saved script writes to the final name, so a user can rerun it as is.
  std::ostringstream saved;
  saved << "set terminal pngcairo size " << size.width_px << "," << size.height_px
        << " enhanced font 'DejaVu Sans,11'\n"
        << "set output '" << png.filename().string() << "'\n"
        << script << "\nunset output\n";
  try {
    write_text_atomic(gp, saved.str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "selfcharge: warning: %s\n", e.what());
    return false;
  }
  // gnuplot reads a script from stdin one byte per read() (it treats stdin
  // as interactive): a 0.5 MB profile script cost ~1 s of CPU that way
  // against 0.2 s from a file (measured, docs/imaging.md "Speed"). So the
  // script goes to a temporary file beside the PNG, named on the command line.
  AtomicFile render(png.parent_path() / ("." + png.filename().string() + ".render.gp"));
  {
    std::FILE* f = std::fopen(render.tmp_path().c_str(), "wb");
    const std::string s = full.str();
    const bool ok = f && std::fwrite(s.data(), 1, s.size(), f) == s.size();
    if (f && std::fclose(f) != 0) f = nullptr;
    if (!ok || !f) {
      std::fprintf(stderr, "selfcharge: warning: cannot write the gnuplot script for %s\n", png.c_str());
      return false;
    }
  }
  std::string quoted = "'";
  for (char c : render.tmp_path().string()) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  quoted += "'";
  FILE* p = popen(("gnuplot " + quoted + " 2>&1").c_str(), "w");
  if (!p) {
    std::fprintf(stderr, "selfcharge: warning: gnuplot not available; skipped %s\n",
                 png.c_str());
    return false;
  }
  int st = pclose(p);
  if (st != 0 || !std::filesystem::exists(out.tmp_path())) {
    std::fprintf(stderr, "selfcharge: warning: gnuplot failed for %s (script: %s)\n",
                 png.c_str(), gp.c_str());
    return false;
  }
  out.commit();
  return true;
}

}  // namespace selfcharge::io
