#pragma once
// PNG plots through gnuplot (Debian's gnuplot-nox, pngcairo terminal). Chosen
// over a plotting library of our own: gnuplot is packaged, scriptable and its
// scripts stay readable for a user who wants to restyle a figure. Data goes
// inline as datablocks, so one script file reproduces one figure.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "selfcharge/core/atomic_file.hpp"

namespace selfcharge::io {

// "$name << EOD ... EOD" with one row per index; columns must have equal length.
std::string datablock(const std::string& name, const std::vector<std::vector<double>>& columns);

struct PlotSize {
  int width_px = 1000;
  int height_px = 700;
};

// Runs `script` with the terminal and output set to a temporary PNG, then
// renames it to `png`. Also writes the script beside it (`png` with .gp) so
// the figure can be regenerated. Returns false (and prints one warning line on
// stderr) when gnuplot is missing or fails: a missing plot never fails a run.
bool render_png(const std::string& script, const std::filesystem::path& png, PlotSize size = {});

// As render_png, but the PNG and its script are left under their temporary
// names and moved into `staged`, for the caller to commit (rename) with the
// rest of a run's outputs once the run has succeeded: a figure drawn beside
// a computation that then fails replaces nothing in an existing directory.
bool render_png_staged(const std::string& script, const std::filesystem::path& png,
                       std::vector<AtomicFile>& staged, PlotSize size = {});

struct Figure {
  std::string script;
  std::filesystem::path png;
  PlotSize size = {};
};

namespace detail {
struct PreparedFigure;
}

// Figures drawn by one gnuplot that starts when the queue is made, before
// the figures are known: its start-up (~100 libraries, fontconfig, the cairo
// terminal: ~0.06 s) runs while the caller still computes, and each figure
// is drawn as soon as it is added. Files, warnings and PNGs as one
// render_png_staged per figure (each loaded after `reset session`).
class FigureQueue {
 public:
  FigureQueue();
  ~FigureQueue();  // a gnuplot still running is ended and reaped
  FigureQueue(const FigureQueue&) = delete;
  FigureQueue& operator=(const FigureQueue&) = delete;
  void add(const Figure& figure);
  // Ends gnuplot's input, waits for it (a SIGINT/SIGTERM ends it and throws)
  // and stages the figures; when that run failed, each figure is drawn on its
  // own, so only a figure gnuplot cannot draw is missing. Returns how many
  // PNGs were made.
  int finish(std::vector<AtomicFile>& staged);

 private:
  void send(const std::string& commands);
  int pid_ = -1, fd_ = -1;  // gnuplot, and our end of its stdin
  bool lost_ = false;       // a command could not be sent (gnuplot has exited)
  std::vector<std::shared_ptr<detail::PreparedFigure>> figures_;
};

}  // namespace selfcharge::io
