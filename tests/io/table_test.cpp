#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "selfcharge/core/error.hpp"
#include "selfcharge/io/table.hpp"

namespace fs = std::filesystem;
using namespace selfcharge;

TEST(Csv, RoundTripsAndReportsBadCellsWithLine) {
  fs::path f = fs::temp_directory_path() / ("selfcharge_csv_" + std::to_string(getpid()) + ".csv");
  io::write_csv(f, io::Table{{"t", "h"}, {{0.0, 0.2}, {5.0, 4.25}}});
  auto t = io::read_csv(f);
  EXPECT_EQ(t.column("h")[1], 4.25);
  EXPECT_THROW(t.column("x"), InputError);
  std::ofstream(f) << "t,h\n0,1\n0.2,abc\n";
  try {
    io::read_csv(f);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(":3:"), std::string::npos) << e.what();
  }
  std::ofstream(f) << "t,h\n0,nan\n";
  EXPECT_TRUE(std::isnan(io::read_csv(f).column("h")[0]));  // parsed; the fit rejects it
  fs::remove(f);
  EXPECT_THROW(io::read_csv("/nonexistent.csv"), InputError);
}
