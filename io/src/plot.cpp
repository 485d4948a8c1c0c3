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
  // A script that cannot be written means the output directory cannot take
  // files (disk full, permissions): that fails the run like any other output
  // (one error line), where a missing gnuplot only warns.
  write_text_atomic(gp, saved.str());
  FILE* p = popen("gnuplot 2>&1", "w");
  if (!p) {
    std::fprintf(stderr, "selfcharge: warning: gnuplot not available; skipped %s\n",
                 png.c_str());
    return false;
  }
  std::string s = full.str();
  std::fwrite(s.data(), 1, s.size(), p);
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
