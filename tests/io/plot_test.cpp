// gnuplot datablocks: the numbers as printf's %.10g (the format the saved
// scripts have always had), non-finite values as NaN.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "selfcharge/io/plot.hpp"

using namespace selfcharge;

TEST(Datablock, NumbersAreThoseOfPrintfG10) {
  std::vector<double> a{0.0, -0.0, 0.1, 1.0 / 3.0, -2.5e-7, 123456789012.0, 1e-300, 6.02214076e23,
                        std::nan(""), std::numeric_limits<double>::infinity(), 42.0, 5e-324};
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1e6, 1e6);
  for (int i = 0; i < 500; ++i) a.push_back(U(rng) * std::pow(10.0, i % 40 - 20));
  std::vector<double> b(a.rbegin(), a.rend());
  std::string want = "$d << EOD\n";
  char buf[64];
  auto fmt = [&](double v) {
    if (!std::isfinite(v)) return std::string("NaN");
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return std::string(buf);
  };
  for (std::size_t i = 0; i < a.size(); ++i) want += fmt(a[i]) + " " + fmt(b[i]) + "\n";
  want += "EOD\n";
  EXPECT_EQ(io::datablock("d", {a, b}), want);
  EXPECT_EQ(io::datablock("e", {}), "$e << EOD\nEOD\n");
}

namespace {
std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}
std::filesystem::path scratch(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("selfcharge_plot_" + name + std::to_string(getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}
// Scripts whose settings would leak into the next figure without a reset.
std::vector<std::string> scripts() {
  return {io::datablock("a", {{1, 2, 3, 4}, {1, 10, 100, 1000}}) +
              "set logscale y\nset label 1 'first' at 2,50\nset palette defined (0 'red', 1 'blue')\n"
              "plot $a using 1:2:1 with lines lc palette lw 2 notitle\n",
          io::datablock("a", {{0, 1, 2}, {3, 1, 2}}) + "set title 'second'\nplot $a using 1:2 with linespoints\n",
          "f(x) = x**2\nset xrange [-2:2]\nplot f(x) title 'third'\n"};
}
}  // namespace

// FigureQueue (one gnuplot started before the figures are known, each drawn
// when added) draws what one gnuplot per figure draws; a figure that fails
// costs only its own PNG; a queue dropped unfinished leaves nothing and no
// gnuplot behind.
TEST(FigureQueue, DrawsWhatOneGnuplotPerFigureDrawsAndFailsFigureByFigure) {
  const auto a = scratch("qref"), b = scratch("queue"), c = scratch("qfail"), d = scratch("qdrop");
  const auto sc = scripts();
  std::vector<AtomicFile> sa, sb, sc_files;
  {
    io::FigureQueue q;
    for (std::size_t i = 0; i < sc.size(); ++i) {
      const std::string name = "f" + std::to_string(i) + ".png";
      ASSERT_TRUE(io::render_png_staged(sc[i], a / name, sa, {400, 300}));
      q.add({sc[i], b / name, {400, 300}});
    }
    EXPECT_EQ(q.finish(sb), 3);
  }
  for (auto& f : sa) f.commit();
  for (auto& f : sb) f.commit();
  for (std::size_t i = 0; i < sc.size(); ++i) {
    const std::string png = "f" + std::to_string(i) + ".png", gp = "f" + std::to_string(i) + ".gp";
    ASSERT_GT(slurp(a / png).size(), 1000u);
    EXPECT_TRUE(slurp(a / png) == slurp(b / png)) << png << " differs";
    EXPECT_EQ(slurp(a / gp), slurp(b / gp));
  }
  {
    auto bad = sc;
    bad[1] = "plot $undefined_block using 1:2\n";
    io::FigureQueue q;
    for (std::size_t i = 0; i < bad.size(); ++i) q.add({bad[i], c / ("f" + std::to_string(i) + ".png"), {400, 300}});
    EXPECT_EQ(q.finish(sc_files), 2);
    for (auto& f : sc_files) f.commit();
    EXPECT_TRUE(slurp(a / "f0.png") == slurp(c / "f0.png"));
    EXPECT_FALSE(std::filesystem::exists(c / "f1.png"));
    EXPECT_TRUE(slurp(a / "f2.png") == slurp(c / "f2.png"));
  }
  {
    io::FigureQueue q;
    q.add({sc[0], d / "f0.png", {400, 300}});
  }  // dropped: gnuplot ended, temporaries removed
  EXPECT_TRUE(std::filesystem::is_empty(d));
  int status = 0;
  EXPECT_EQ(waitpid(-1, &status, WNOHANG), -1);  // no child left (ECHILD)
  for (const auto& p : {a, b, c, d}) std::filesystem::remove_all(p);
}
