// The run's rate against independent references: the dispersion relation
// (closed-form 2 × 2 eigenvalues), a dense scan of the continuum relation,
// single eigenmodes of the discrete Laplacian, and the run-length table of
// docs/turing.md (the defaults at t_end 5 000, 2e4, 1e5).
#include <gtest/gtest.h>

#include <cmath>

#include "selfcharge/core/constants.hpp"
#include "selfcharge/pipeline/turing.hpp"
#include "selfcharge/turing/dispersion.hpp"
#include "selfcharge/turing/pattern.hpp"

namespace selfcharge::turing {
namespace {

TEST(TuringContinuumFastest, MatchesADenseScanOfTheDispersionRelation) {
  for (const Parameters p : {Parameters{}, Parameters{0.001, 0.0011, 1e-5, 4e-5}, Parameters{0.0003, 0.0004, 1e-5, 4e-5}}) {
    const ContinuumFastest f = continuum_fastest(p);
    ASSERT_TRUE(f.finite);
    double best = -1, best_k2 = 0;
    for (int i = 1; i < 200000; ++i) {
      const double k2 = f.band_kappa2 * i / 200000.0;
      const double r = eigenvalues(mode_matrix(p, k2)).lambda1.real();
      if (r > best) best = r, best_k2 = k2;
    }
    EXPECT_GE(f.rate_ln, best * (1 - 1e-14));  // the search finds at least the scan's best
    EXPECT_NEAR(f.rate_ln, best, 1e-10 * best);
    EXPECT_NEAR(f.kappa2, best_k2, 2e-4 * best_k2);
    EXPECT_NEAR(f.wavelength, 2 * constants::pi / std::sqrt(f.kappa2), 1e-12);
  }
  // No Turing band (A Dc <= B Dp): no finite wavelength.
  EXPECT_FALSE(continuum_fastest(Parameters{0.0001, 0.001, 1e-5, 4e-5}).finite);
}

TEST(TuringResolvedDx, PutsTheRequestedCellsAcrossTheFastestWavelength) {
  const Parameters p;
  const double dx = resolved_dx(p, 8);
  EXPECT_NEAR(continuum_fastest(p).wavelength / dx, 8.0, 1e-12);
  EXPECT_EQ(resolved_dx(Parameters{0.0001, 0.001, 1e-5, 4e-5}, 8, 1.0), 1.0);
  // The default job resolves it: ≥ 8 cells for the grid's own fastest mode too.
  pipeline::TuringOptions o;
  const Grid g = pipeline::resolved_grid(o);
  const Dispersion d = dispersion(p, g);
  EXPECT_GE(2 * constants::pi / std::sqrt(d.kappa2) / g.dx, 8.0);
}

TEST(TuringPatternWavelength, OfOneEigenmodeIsItsDiscreteKappa) {
  for (ZBoundary zb : {ZBoundary::kCellMirror, ZBoundary::kNodeMirror}) {
    Grid g;
    g.nx = 12, g.ny = 10, g.nz = 6, g.dx = 0.3, g.z_boundary = zb;
    const int mx = 3, my = 2, mz = 1;
    std::vector<double> u(g.cells());
    const double zden = zb == ZBoundary::kCellMirror ? g.nz : g.nz - 1;
    for (int ix = 0; ix < g.nx; ++ix)
      for (int iy = 0; iy < g.ny; ++iy)
        for (int iz = 0; iz < g.nz; ++iz) {
          const double z = zb == ZBoundary::kCellMirror ? iz + 0.5 : iz;
          u[g.index(ix, iy, iz)] = std::cos(2 * constants::pi * mx * ix / g.nx) *
                                   std::sin(2 * constants::pi * my * iy / g.ny) * std::cos(constants::pi * mz * z / zden);
        }
    EXPECT_NEAR(pattern_kappa2(g, u), kappa2(g, mx, my, mz), 1e-12 * kappa2(g, mx, my, mz));
  }
}

TEST(TuringTransientEnd, TheDecayingPartsHoldTheBoundFromThenOn) {
  const Parameters p;
  Grid g;
  g.dx = resolved_dx(p, 8);
  const TransientEnd e = transient_end(p, g, 1e-2);
  EXPECT_GT(e.ratio_at_zero, 1e-2);
  EXPECT_NEAR(transient_energy_ratio(p, g, e.t), 1e-2, 1e-6);
  for (double f : {1.1, 2.0, 5.0}) EXPECT_LT(transient_energy_ratio(p, g, f * e.t), 1e-2);
}

// The run-length table of docs/turing.md: the run's rate does not depend on
// when the run ends, and agrees with the dispersion relation.
TEST(TuringRunRate, DoesNotDependOnTheRunLengthAndAgreesWithTheDispersionRate) {
  std::vector<pipeline::AsymptoticRate> fits;
  double disp = 0;
  for (double t_end : {5000.0, 2e4, 1e5}) {
    pipeline::TuringOptions o;
    const Grid g = pipeline::resolved_grid(o);
    RunOptions ro;
    ro.t_end = t_end;
    ro.quiet = true;
    const RunResult r = run_exact(o.parameters, g, random_initial_fields(g, 1), ro);
    const double t_tr = transient_end(o.parameters, g, o.transient_energy_ratio).t;
    fits.push_back(pipeline::fit_asymptotic_rate(r.series, t_tr));
    disp = dispersion(o.parameters, g).rate / constants::ln10;
  }
  EXPECT_FALSE(fits[0].found);
  EXPECT_EQ(fits[0].status, "run_too_short");
  EXPECT_GT(fits[0].min_t_end, 5000.0);
  ASSERT_TRUE(fits[1].found && fits[2].found);
  const double s = std::hypot(fits[1].rate_log10_stderr, fits[2].rate_log10_stderr);
  EXPECT_LE(std::fabs(fits[1].rate_log10 - fits[2].rate_log10), 1.96 * s);
  for (int i : {1, 2}) {
    const pipeline::RateAgreement a = pipeline::rate_agreement(fits[i], disp * constants::ln10, false, false, 1.96);
    EXPECT_TRUE(a.agree) << a.sentence;
    EXPECT_LT(std::fabs(a.rel_diff), 0.05);
  }
  // The longer run is the tighter one, and within 1% of the dispersion rate.
  EXPECT_LT(fits[2].rate_log10_stderr, fits[1].rate_log10_stderr);
  EXPECT_NEAR(fits[2].rate_log10, disp, 0.01 * disp);
}

TEST(TuringRunRate, OneDominantModeGivesItsRateWithinTheStatedUncertainty) {
  // A 4 × 4 × 2 grid where one κ² dominates (the dispersion test's case):
  // no shell of modes, so ν is small and r is λ/ln 10 within its error.
  Grid g;
  g.nx = 4, g.ny = 4, g.nz = 2;
  const Parameters p{0.5, 0.75, 0.05, 1.0};
  RunOptions ro;
  ro.t_end = 400;
  ro.n_out = 400;
  ro.quiet = true;
  const RunResult r = run_exact(p, g, random_initial_fields(g, 3), ro);
  const auto f = pipeline::fit_asymptotic_rate(r.series, transient_end(p, g, 1e-2).t);
  ASSERT_TRUE(f.found);
  const double disp = dispersion(p, g).rate / constants::ln10;
  EXPECT_NEAR(f.rate_log10, disp, 5e-3 * disp);
  EXPECT_LE(std::fabs(f.rate_log10 - disp), 1.96 * f.rate_log10_stderr);
  EXPECT_LT(std::fabs(f.nu), 0.25);
}

}  // namespace
}  // namespace selfcharge::turing
