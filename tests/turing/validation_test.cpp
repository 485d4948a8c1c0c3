// Bad parameters get one clear line (InputError -> exit 2 in the CLI).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "selfcharge/core/error.hpp"
#include "selfcharge/turing/rate_map.hpp"
#include "selfcharge/turing/solvers.hpp"
#include "selfcharge/turing/transient.hpp"

namespace selfcharge::turing {
namespace {

Grid grid(int nx, int ny, int nz) {
  Grid g;
  g.nx = nx;
  g.ny = ny;
  g.nz = nz;
  return g;
}

std::string why(const Parameters& p) {
  std::string e;
  EXPECT_FALSE(p.IsValid(&e));
  return e;
}
std::string why(const Grid& g) {
  std::string e;
  EXPECT_FALSE(g.IsValid(&e));
  return e;
}

TEST(TuringValidation, DefaultsAreValid) {
  std::string e;
  EXPECT_TRUE(Parameters{}.IsValid(&e)) << e;
  EXPECT_TRUE(Grid{}.IsValid(&e)) << e;
  EXPECT_TRUE(RunOptions{}.IsValid(&e)) << e;
  EXPECT_TRUE(EulerOptions{}.IsValid(&e)) << e;
  EXPECT_TRUE(TransientOptions{}.IsValid(&e)) << e;
  EXPECT_TRUE(RateMapOptions{}.IsValid(&e)) << e;
}

TEST(TuringValidation, NegativeDiffusivityIsRejected) {
  Parameters p;
  p.Dp = -1e-5;
  const std::string e = why(p);
  EXPECT_NE(e.find("{Dp}"), std::string::npos) << e;
  EXPECT_NE(e.find("diffusivity"), std::string::npos) << e;
  p = Parameters{};
  p.Dc = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(why(p).find("{Dc} must be a finite number"), std::string::npos);
  p = Parameters{};
  p.B = -1;
  EXPECT_NE(why(p).find("{B} must be >= 0"), std::string::npos);
}

TEST(TuringValidation, ZeroSizeGridIsRejected) {
  Grid g;
  g.ny = 0;
  EXPECT_NE(why(g).find("ny=0"), std::string::npos);
  g = Grid{};
  g.dx = 0;
  EXPECT_NE(why(g).find("{dx} must be"), std::string::npos);
  g = Grid{};
  g.nz = 1;
  g.z_boundary = ZBoundary::kNodeMirror;
  EXPECT_NE(why(g).find("{nz} >= 2"), std::string::npos);
  // The solvers refuse it too, with the same message as an InputError.
  Grid bad;
  bad.nx = 0;
  EXPECT_THROW(SpectralSolver(Parameters{}, bad, Fields{}), InputError);
}

TEST(TuringValidation, NonPositiveDtIsRejected) {
  const Grid g = grid(4, 4, 2);
  const Fields f = random_initial_fields(g, 1);
  RunOptions ro;
  ro.t_end = 1;
  ro.quiet = true;
  for (double dt : {0.0, -0.5, std::numeric_limits<double>::infinity()}) {
    EulerOptions eo;
    eo.dt = dt;
    try {
      (void)run_euler(Parameters{}, g, f, eo, ro);
      FAIL() << "dt = " << dt << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("dt must be a finite number > 0"), std::string::npos);
    }
  }
  ro.t_end = -1;
  EXPECT_THROW((void)run_euler(Parameters{}, g, f, EulerOptions{}, ro), InputError);
}

TEST(TuringValidation, WrongFieldSizeAndBadZBoundaryAreRejected) {
  const Grid g = grid(4, 4, 2);
  Fields f = random_initial_fields(g, 1);
  f.C.pop_back();
  EXPECT_THROW(SpectralSolver(Parameters{}, g, f), InputError);
  EXPECT_THROW((void)z_boundary_from_string("free"), InputError);
  EXPECT_EQ(z_boundary_from_string("node"), ZBoundary::kNodeMirror);
}

TEST(TuringValidation, InitialFieldsAreUniformInTheAmplitudeAndSeeded) {
  const Grid g;  // 4000 cells
  const Fields a = random_initial_fields(g, 1), b = random_initial_fields(g, 1), c = random_initial_fields(g, 2);
  EXPECT_EQ(a.P, b.P);
  EXPECT_NE(a.P, c.P);
  double mean = 0, var = 0;
  for (double v : a.C) {
    EXPECT_LE(std::fabs(v), 0.025);
    mean += v;
    var += v * v;
  }
  mean /= 4000;
  var /= 4000;
  // Uniform on [−a, a]: mean 0 ± a/√(3N), variance a²/3 (relative sd ~ √(0.8/N)).
  EXPECT_NEAR(mean, 0.0, 4 * 0.025 / std::sqrt(3.0 * 4000));
  EXPECT_NEAR(var, 0.025 * 0.025 / 3, 4 * std::sqrt(0.8 / 4000) * 0.025 * 0.025 / 3);
}

}  // namespace
}  // namespace selfcharge::turing
