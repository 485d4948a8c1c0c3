// Rate map over (A, A − B) (paper Fig. 6c): the no-growth mask against the
// closed-form boundary line, and the fitted rates of the exact runs against
// the dispersion relation where one mode dominates.
#include <gtest/gtest.h>

#include <cmath>

#include "selfcharge/pipeline/turing.hpp"
#include "selfcharge/turing/dispersion.hpp"
#include "selfcharge/turing/rate_map.hpp"

namespace selfcharge::turing {
namespace {

TEST(TuringRateMap, NoGrowthRegionIsBelowTheLineAMinusBEqualsMinusThreeA) {
  // Paper's Dp, Dc: with B = A − (A − B), A·Dc − B·Dp > 0 ⇔ A − B > −A (Dc/Dp − 1) = −3A,
  // and A > B ⇔ A − B > 0. Points on the line (equal within rounding) are not asserted.
  RateMapOptions o;  // A 0..0.001, A − B −0.001..0, 11 × 11
  const RateMap m = rate_map(Parameters{}, Grid{}, o);
  ASSERT_EQ(m.onset.size(), 121u);
  int violet = 0;
  for (std::size_t j = 0; j < m.AmB.size(); ++j)
    for (std::size_t i = 0; i < m.A.size(); ++i) {
      const std::size_t k = j * m.A.size() + i;
      const double A = m.A[i], d = m.AmB[j];
      const bool above = d > -3.0 * A * (1 - 1e-9) || d > 0;
      const bool below = d < -3.0 * A * (1 + 1e-9) || (A == 0 && d <= 0);
      if (above) {
        EXPECT_EQ(m.onset[k], 1) << "A=" << A << " A-B=" << d;
      }
      if (below) {
        EXPECT_EQ(m.onset[k], 0) << "A=" << A << " A-B=" << d;
      }
      violet += m.onset[k] == 0;
      EXPECT_NEAR(m.rate_dispersion_log10[k] * std::log(10.0), m.rate_dispersion_ln[k], 1e-18);
      EXPECT_GE(m.rate_dispersion_ln[k], 0.0);
      EXPECT_TRUE(std::isnan(m.rate_fit_log10[k]));  // no runs requested
    }
  EXPECT_GT(violet, 10);
  EXPECT_LT(violet, 60);
}

TEST(TuringRateMap, NegativeBIsOutsideTheModel) {
  RateMapOptions o;
  o.A_min = 0.0;
  o.A_max = 0.001;
  o.n_A = 2;
  o.AmB_min = 0.0;
  o.AmB_max = 0.002;  // A − B = 0.002 > A: B < 0
  o.n_AmB = 2;
  const RateMap m = rate_map(Parameters{}, Grid{}, o);
  EXPECT_TRUE(std::isnan(m.rate_dispersion_ln[2]));  // A = 0, A − B = 0.002
  EXPECT_TRUE(std::isnan(m.rate_dispersion_ln[3]));  // A = 0.001, A − B = 0.002
  EXPECT_FALSE(std::isnan(m.rate_dispersion_ln[0]));
}

TEST(TuringRateMap, FittedRatesFollowTheDispersionRelationWhereOneModeDominates) {
  // Coarse 4 × 4 × 2 grid with large diffusivities (as in the dispersion
  // test): a well separated fastest mode at every growing point.
  Grid g;
  g.nx = 4;
  g.ny = 4;
  g.nz = 2;
  Parameters base{0.5, 0.75, 0.05, 1.0};
  RateMapOptions o;
  o.A_min = 0.4;
  o.A_max = 0.6;
  o.n_A = 3;
  o.AmB_min = -0.3;
  o.AmB_max = -0.2;
  o.n_AmB = 2;
  o.fit_runs = true;
  o.run.t_end = 400;
  o.run.n_out = 400;
  o.run.quiet = true;
  const RateMap m = rate_map(base, g, o, [](const Parameters&, const Grid&, const Series& s) {
    const fit::GrowthRate f = pipeline::fit_series_rate(s, {});
    return SeriesRateValue{f.found ? f.rate_log10 : std::nan(""), 0.0};
  });
  for (std::size_t k = 0; k < m.onset.size(); ++k) {
    ASSERT_EQ(m.onset[k], 1);
    ASSERT_TRUE(std::isfinite(m.rate_fit_log10[k])) << k;
    EXPECT_NEAR(m.rate_fit_log10[k], m.rate_dispersion_log10[k], 1e-3 * m.rate_dispersion_log10[k]) << k;
  }
}

TEST(TuringRateMap, BadRangesAreRejected) {
  std::string e;
  RateMapOptions o;
  o.n_A = 0;
  EXPECT_FALSE(o.IsValid(&e));
  o = RateMapOptions{};
  o.A_min = -1;
  EXPECT_FALSE(o.IsValid(&e));
  EXPECT_NE(e.find("{map_A}"), std::string::npos);
  o = RateMapOptions{};
  o.AmB_max = -0.01;  // below AmB_min
  EXPECT_FALSE(o.IsValid(&e));
}

}  // namespace
}  // namespace selfcharge::turing
