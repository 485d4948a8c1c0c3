// gnuplot datablocks: the numbers as printf's %.10g (the format the saved
// scripts have always had), non-finite values as NaN.
#include <gtest/gtest.h>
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

// One gnuplot for several figures (render_pngs_staged) draws the PNGs and
// saves the scripts one gnuplot per figure (render_png_staged) does.
TEST(RenderPngs, OneGnuplotForSeveralFiguresDrawsWhatOnePerFigureDraws) {
  const auto a = scratch("one"), b = scratch("batch");
  const auto sc = scripts();
  std::vector<AtomicFile> sa, sb;
  std::vector<io::Figure> figs;
  for (std::size_t i = 0; i < sc.size(); ++i) {
    const std::string name = "f" + std::to_string(i) + ".png";
    ASSERT_TRUE(io::render_png_staged(sc[i], a / name, sa, {400, 300}));
    figs.push_back({sc[i], b / name, {400, 300}});
  }
  EXPECT_EQ(io::render_pngs_staged(figs, sb), 3);
  // Nothing under the final names before the caller commits.
  for (std::size_t i = 0; i < sc.size(); ++i) EXPECT_FALSE(std::filesystem::exists(b / ("f" + std::to_string(i) + ".png")));
  for (auto& f : sa) f.commit();
  for (auto& f : sb) f.commit();
  for (std::size_t i = 0; i < sc.size(); ++i) {
    const std::string png = "f" + std::to_string(i) + ".png", gp = "f" + std::to_string(i) + ".gp";
    const std::string pa = slurp(a / png), pb = slurp(b / png);
    ASSERT_GT(pa.size(), 1000u) << png;
    EXPECT_TRUE(pa == pb) << png << " differs";
    EXPECT_EQ(slurp(a / gp), slurp(b / gp));
  }
  // The figures do differ (a leaked log scale or label would show as equal
  // failures above; this checks the comparison is not vacuous).
  EXPECT_FALSE(slurp(a / "f0.png") == slurp(a / "f1.png"));
  // Only the outputs are left: no render scripts or temporaries.
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(b)) {
    EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
    ++files;
  }
  EXPECT_EQ(files, 6u);
  std::filesystem::remove_all(a);
  std::filesystem::remove_all(b);
}

// A figure gnuplot cannot draw stops the shared run: the others are drawn
// (again, each on its own) and only the failed one is missing.
TEST(RenderPngs, AFigureThatFailsCostsOnlyItsOwnPng) {
  const auto b = scratch("fail"), a = scratch("failref");
  auto sc = scripts();
  sc[1] = "plot $undefined_block using 1:2\n";
  std::vector<io::Figure> figs;
  for (std::size_t i = 0; i < sc.size(); ++i) figs.push_back({sc[i], b / ("f" + std::to_string(i) + ".png"), {400, 300}});
  std::vector<AtomicFile> sb, sa;
  EXPECT_EQ(io::render_pngs_staged(figs, sb), 2);
  for (auto& f : sb) f.commit();
  EXPECT_TRUE(std::filesystem::exists(b / "f0.png"));
  EXPECT_FALSE(std::filesystem::exists(b / "f1.png"));
  EXPECT_TRUE(std::filesystem::exists(b / "f1.gp"));  // the script stays, to see why
  EXPECT_TRUE(std::filesystem::exists(b / "f2.png"));
  ASSERT_TRUE(io::render_png_staged(sc[2], a / "f2.png", sa, {400, 300}));
  for (auto& f : sa) f.commit();
  EXPECT_TRUE(slurp(a / "f2.png") == slurp(b / "f2.png"));
  std::filesystem::remove_all(a);
  std::filesystem::remove_all(b);
}
