#include "selfcharge/io/plot.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>

#include "selfcharge/core/atomic_file.hpp"
#include "selfcharge/core/interrupt.hpp"

namespace selfcharge::io {

namespace {
// gnuplot on the script file `script` (stdin and its own output
// /dev/null: a failure shows as the exit status and a missing PNG). Returns
// the exit status, or -1 when gnuplot cannot be started. A SIGINT/SIGTERM
// received while it renders ends it and throws (core/interrupt.hpp), so a
// long figure does not hold a stopping run.
int run_gnuplot(const std::filesystem::path& script) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  char arg0[] = "gnuplot";
  std::string arg1 = script.string();
  char* argv[] = {arg0, arg1.data(), nullptr};
  pid_t pid = 0;
  const int st = posix_spawnp(&pid, "gnuplot", &fa, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  if (st != 0) return -1;
  int status = 0;
  for (;;) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0) return -1;
    if (interrupt_signal() != 0) {
      kill(pid, SIGTERM);
      waitpid(pid, &status, 0);
      throw_if_interrupted("while drawing a figure; summary.json was not written");
    }
    usleep(10000);
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}
}  // namespace

std::string datablock(const std::string& name, const std::vector<std::vector<double>>& cols) {
  // Numbers as printf's %.10g (what an ostream at precision 10 wrote) by
  // std::to_chars, without the stream's per-number locale machinery: the
  // profile figure's block is ~65,000 numbers.
  std::string out = "$" + name + " << EOD\n";
  const std::size_t n = cols.empty() ? 0 : cols[0].size();
  out.reserve(out.size() + n * cols.size() * 12 + 4);
  char buf[32];
  for (std::size_t r = 0; r < n; ++r) {
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const double v = cols[c][r];
      if (c) out += ' ';
      if (std::isfinite(v)) {
        const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 10);
        out.append(buf, res.ptr);
      } else {
        out += "NaN";
      }
    }
    out += '\n';
  }
  out += "EOD\n";
  return out;
}

bool render_png(const std::string& script, const std::filesystem::path& png, PlotSize size) {
  std::vector<AtomicFile> staged;
  const bool ok = render_png_staged(script, png, staged, size);
  for (auto& f : staged) f.commit();
  return ok;
}

namespace {

// One figure's files: the saved script (committed with the PNG), the PNG
// under its temporary name and the script gnuplot runs, which writes there.
struct Prepared {
  std::filesystem::path png, gp;
  AtomicFile script_file, out, render;
};

std::unique_ptr<Prepared> prepare(const std::string& script, const std::filesystem::path& png,
                                  PlotSize size) {
  std::filesystem::path gp = png;
  gp.replace_extension(".gp");
  auto f = std::unique_ptr<Prepared>(new Prepared{
      png, gp, AtomicFile(gp), AtomicFile(png),
      AtomicFile(png.parent_path() / ("." + png.filename().string() + ".render.gp"))});
  std::ostringstream full;
  full << "set terminal pngcairo size " << size.width_px << "," << size.height_px
       << " enhanced font 'DejaVu Sans,11'\n"
       << "set output '" << f->out.tmp_path().string() << "'\n"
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
  write_text_atomic(f->script_file.tmp_path(), saved.str());
  // gnuplot reads a script from stdin one byte per read() (it treats stdin
  // as interactive): a 0.5 MB profile script cost ~1 s of CPU that way
  // against 0.2 s from a file (measured, docs/imaging.md "Speed"). So the
  // script goes to a temporary file beside the PNG, named on the command line.
  write_text_atomic(f->render.tmp_path(), full.str());
  return f;
}

// gnuplot's exit status `st` for `f`: stages its files (true) or warns.
bool finish(Prepared& f, int st, std::vector<AtomicFile>& staged) {
  staged.push_back(std::move(f.script_file));
  if (st < 0) {
    std::fprintf(stderr, "selfcharge: warning: gnuplot not available; skipped %s\n", f.png.c_str());
    return false;
  }
  if (st != 0 || !std::filesystem::exists(f.out.tmp_path())) {
    std::fprintf(stderr, "selfcharge: warning: gnuplot failed for %s (script: %s)\n", f.png.c_str(),
                 f.gp.c_str());
    return false;
  }
  staged.push_back(std::move(f.out));
  return true;
}

}  // namespace

bool render_png_staged(const std::string& script, const std::filesystem::path& png,
                       std::vector<AtomicFile>& staged, PlotSize size) {
  auto f = prepare(script, png, size);
  return finish(*f, run_gnuplot(f->render.tmp_path()), staged);
}

int render_pngs_staged(const std::vector<Figure>& figures, std::vector<AtomicFile>& staged) {
  if (figures.empty()) return 0;
  std::vector<std::unique_ptr<Prepared>> fs;
  for (const auto& fig : figures) fs.push_back(prepare(fig.script, fig.png, fig.size));
  // One gnuplot for all: each figure's script loaded after `reset session`
  // (variables, datablocks and settings back to those of a fresh gnuplot:
  // the PNGs are byte for byte those of one gnuplot per figure, checked by
  // tests/io/plot_test.cpp). A gnuplot start (its ~100 libraries, fontconfig)
  // cost ~0.05 s of CPU per figure.
  std::ostringstream driver;
  for (const auto& f : fs) driver << "reset session\nload '" << f->render.tmp_path().string() << "'\n";
  const std::filesystem::path dir = figures.front().png.parent_path();
  AtomicFile run(dir / ".figures.render.gp");
  write_text_atomic(run.tmp_path(), driver.str());
  const int st = run_gnuplot(run.tmp_path());
  bool all = st == 0;
  for (const auto& f : fs) all = all && std::filesystem::exists(f->out.tmp_path());
  int made = 0;
  for (auto& f : fs) {
    // A failed run (a figure gnuplot cannot draw stops it): each figure on
    // its own, so the others are still drawn and only the failed one warns.
    const int one = all ? 0 : st < 0 ? -1 : run_gnuplot(f->render.tmp_path());
    made += finish(*f, one, staged) ? 1 : 0;
  }
  return made;
}

}  // namespace selfcharge::io
