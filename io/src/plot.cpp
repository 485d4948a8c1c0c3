#include "selfcharge/io/plot.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include <cerrno>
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
// gnuplot with `script` as its argument (or none: commands on stdin),
// stdin from `stdin_fd` (-1: /dev/null) and its own output to /dev/null (a
// failure shows as the exit status and a missing PNG). The pid, or -1 when
// gnuplot cannot be started.
pid_t spawn_gnuplot(const std::filesystem::path* script, int stdin_fd) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  if (stdin_fd >= 0)
    posix_spawn_file_actions_adddup2(&fa, stdin_fd, 0);
  else
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  char arg0[] = "gnuplot";
  std::string arg1 = script ? script->string() : std::string();
  char* argv[] = {arg0, script ? arg1.data() : nullptr, nullptr};
  pid_t pid = 0;
  const int st = posix_spawnp(&pid, "gnuplot", &fa, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  return st == 0 ? pid : -1;
}

// Waits for gnuplot `pid`: its exit status (-1 when it cannot be waited
// for). A SIGINT/SIGTERM received meanwhile ends it and throws
// (core/interrupt.hpp), so a long figure does not hold a stopping run.
int wait_gnuplot(pid_t pid) {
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
    usleep(2000);  // the figures' end is on analyze's critical path: 10 ms polls lost ~5 ms each
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

// gnuplot on the script file `script`: its exit status, or -1 when gnuplot
// cannot be started.
int run_gnuplot(const std::filesystem::path& script) {
  const pid_t pid = spawn_gnuplot(&script, -1);
  return pid < 0 ? -1 : wait_gnuplot(pid);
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

// One figure's files: the saved script (committed with the PNG), the PNG
// under its temporary name and the script gnuplot runs, which writes there.
struct detail::PreparedFigure {
  std::filesystem::path png, gp;
  AtomicFile script_file, out, render;
};

namespace {
using Prepared = detail::PreparedFigure;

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
bool finish_one(Prepared& f, int st, std::vector<AtomicFile>& staged) {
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
  return finish_one(*f, run_gnuplot(f->render.tmp_path()), staged);
}

FigureQueue::FigureQueue() {
  int sv[2];
  // A socket rather than a pipe: send(MSG_NOSIGNAL) to a gnuplot that has
  // died returns EPIPE instead of raising SIGPIPE in a library's caller.
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) return;
  pid_ = spawn_gnuplot(nullptr, sv[1]);
  ::close(sv[1]);
  if (pid_ < 0) {
    ::close(sv[0]);
    return;
  }
  fd_ = sv[0];
  // Fonts and the cairo terminal set up before the first figure arrives (a
  // plot to /dev/null; each figure then starts from `reset session`).
  send("set terminal pngcairo size 1000,700 enhanced font 'DejaVu Sans,11'\nset output '/dev/null'\n"
       "plot 0 notitle\nunset output\n");
}

FigureQueue::~FigureQueue() {
  if (fd_ >= 0) ::close(fd_);
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
}

void FigureQueue::send(const std::string& commands) {
  std::size_t done = 0;
  while (fd_ >= 0 && done < commands.size()) {
    const ssize_t n = ::send(fd_, commands.data() + done, commands.size() - done, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      lost_ = true;  // gnuplot is gone: finish() draws the figures on their own
      return;
    }
    done += static_cast<std::size_t>(n);
  }
}

void FigureQueue::add(const Figure& f) {
  figures_.push_back(std::shared_ptr<Prepared>(prepare(f.script, f.png, f.size)));
  // `reset session`: variables, datablocks and settings back to those of a
  // fresh gnuplot, so the PNG is byte for byte that of a gnuplot of its own
  // (tests/io/plot_test.cpp).
  send("reset session\nload '" + figures_.back()->render.tmp_path().string() + "'\n");
}

int FigureQueue::finish(std::vector<AtomicFile>& staged) {
  int st = -1;
  if (fd_ >= 0) {
    ::shutdown(fd_, SHUT_WR);  // the end of gnuplot's input: it exits when done
    const pid_t pid = pid_;
    pid_ = -1;
    st = wait_gnuplot(pid);
    ::close(fd_);
    fd_ = -1;
  }
  bool all = st == 0 && !lost_;
  for (const auto& f : figures_) all = all && std::filesystem::exists(f->out.tmp_path());
  int made = 0;
  for (auto& f : figures_) {
    // A failed run (a figure gnuplot cannot draw ends it): each figure on
    // its own, so the others are still drawn and only the failed one warns.
    const int one = all ? 0 : run_gnuplot(f->render.tmp_path());
    made += finish_one(*f, one, staged) ? 1 : 0;
  }
  figures_.clear();
  return made;
}

}  // namespace selfcharge::io
