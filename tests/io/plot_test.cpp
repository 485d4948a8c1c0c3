// gnuplot datablocks: the numbers as printf's %.10g (the format the saved
// scripts have always had), non-finite values as NaN.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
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
