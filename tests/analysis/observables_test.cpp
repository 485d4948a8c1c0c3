// The DEM charging observables on explicit small scenes, against values
// computed by hand, and the power spectrum of a signal of known frequency.
#include <gtest/gtest.h>

#include <cmath>

#include "selfcharge/analysis/charge_observables.hpp"
#include "selfcharge/analysis/spectrum.hpp"
#include "selfcharge/core/constants.hpp"

namespace selfcharge::analysis {
namespace {

using dem::GrainState;
using dem::Quat;
using dem::Vec3;

GrainState scene(std::vector<Vec3> x, std::vector<std::array<double, 6>> q) {
  GrainState s;
  s.resize(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    s.position_m[i] = x[i];
    s.charges_C[i] = q[i];
    s.radius_m[i] = 0.75e-3;
    s.mass_kg[i] = 4.0e-6;
    s.orientation[i] = Quat{1, 0, 0, 0};
  }
  return s;
}

TEST(DemObservables, MeanChargeIsTheMeanOfAbsoluteNetGrainCharges) {
  // Net charges +3, −1 (domains cancel within a grain), 0: q̄ = (3 + 1 + 0)/3.
  const GrainState s = scene({{0, 0, 1e-3}, {2e-3, 0, 1e-3}, {4e-3, 0, 1e-3}},
                             {{1, 2, 0, 0, 0, 0}, {-5, 4, 0, 0, 0, 0}, {1, -1, 2, -2, 0, 0}});
  EXPECT_DOUBLE_EQ(mean_abs_charge_C(s), 4.0 / 3.0);
}

TEST(DemObservables, ChargeBySliceSumsAbsoluteNetChargesOfTheGrainsInEachSlice) {
  const double w = 1.5e-3;
  const GrainState s = scene({{0, 0, 0.2e-3}, {0, 0, 1.4e-3}, {0, 0, 1.6e-3}, {0, 0, 9e-3}},
                             {{2, 0, 0, 0, 0, 0}, {-1, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 4}, {0, 7, 0, 0, 0, 0}});
  const auto c = charge_by_height_C(s, w, 3);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_DOUBLE_EQ(c[0], 3.0);  // |2| + |−1|
  EXPECT_DOUBLE_EQ(c[1], 4.0);
  EXPECT_DOUBLE_EQ(c[2], 7.0);  // above the top slice: counted in it
  const auto in1 = grains_in_slices(s, w, 1, 1);
  ASSERT_EQ(in1.size(), 1u);
  EXPECT_EQ(in1[0], 2u);
}

TEST(DemObservables, CoulombGravityRatioOfTwoGrainsIsKeQSquaredOverDSquaredMg) {
  const double q = 2e-12, d = 3e-3, g = 9.81;
  const GrainState s = scene({{1e-3, 1e-3, 1e-3}, {1e-3 + d, 1e-3, 1e-3}},
                             {{q, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, -q}});
  EXPECT_NEAR(mean_nearest_distance_m(s, 0, 0), d, 1e-15);
  const double expected = constants::coulomb_k_Nm2_C2 * q * q / (d * d * 4.0e-6 * g);
  EXPECT_NEAR(coulomb_gravity_ratio(s, 0, 0, g), expected, 1e-12 * expected);
}

TEST(DemObservables, NearestNeighbourUsesThePeriodicImage) {
  // 0.5 mm apart through the periodic face of a 10 mm cell.
  const GrainState s = scene({{0.25e-3, 5e-3, 1e-3}, {9.75e-3, 5e-3, 1e-3}}, {{}, {}});
  EXPECT_NEAR(mean_nearest_distance_m(s, 10e-3, 10e-3), 0.5e-3, 1e-15);
}

TEST(DemObservables, PermanentPolarisationRotatesWithTheGrain) {
  GrainState s = scene({{0, 0, 0}}, {{1e-12, -1e-12, 0, 0, 0, 0}});
  const std::vector<double> rd{0.5e-3};
  Vec3 p = permanent_polarisation_Cm(s, rd);
  EXPECT_NEAR(p.x, 2 * 0.5e-3 * 1e-12, 1e-27);
  EXPECT_NEAR(p.y, 0, 1e-27);
  // 90° about z: body +x points along space +y.
  const double h = std::sqrt(0.5);
  s.orientation[0] = Quat{h, 0, 0, h};
  p = permanent_polarisation_Cm(s, rd);
  EXPECT_NEAR(p.x, 0, 1e-27);
  EXPECT_NEAR(p.y, 2 * 0.5e-3 * 1e-12, 1e-27);
}

TEST(DemObservables, SpectrumOfASineFindsItsFrequencyAndPower) {
  const double dt = 1e-3, f0 = 7.0, amp = 3.0;
  std::vector<double> y;
  for (int i = 0; i < 2000; ++i) y.push_back(5.0 + amp * std::sin(2 * constants::pi * f0 * i * dt));
  const Spectrum sp = power_spectrum(y, dt);
  EXPECT_NEAR(sp.peak_frequency_Hz, f0, 0.5);  // bin width 0.5 Hz
  EXPECT_GT(sp.peak_fraction, 0.4);
  double total = 0;
  for (double p : sp.power) total += p;
  EXPECT_NEAR(total, amp * amp / 2, 0.05 * amp * amp / 2);  // Parseval: the variance
}

TEST(DemObservables, BreathingIsACommonOscillationNotATrend) {
  // Over a 0.25 s window sampled at 1 ms: a q̄ that grows by three decades
  // then saturates, and a bed expanding linearly, is no breathing (the trend
  // fills the lowest bins); the same with a common 20 Hz oscillation on top
  // is, with its period and relative amplitude.
  const double dt = 1e-3;
  std::vector<double> q, z, q2, z2;
  for (int i = 0; i < 250; ++i) {
    const double t = i * dt;
    const double trend = 1e-14 * std::pow(10.0, 3.0 * std::min(t, 0.1) / 0.1);
    q.push_back(trend);
    z.push_back(1e-3 + 2e-3 * t);
    const double osc = std::sin(2 * constants::pi * 20.0 * t);
    q2.push_back(1e-11 * (1 + 0.2 * osc));
    z2.push_back(1e-3 + 2e-3 * t + 5e-5 * osc);
  }
  EXPECT_FALSE(detect_breathing(q, z, dt).detected);
  // A step (growth then plateau) leaves power in the low bins after the
  // line is taken out, falling with frequency: still no breathing.
  std::vector<double> qs, zs;
  for (int i = 0; i < 250; ++i) {
    qs.push_back(i < 100 ? 1e-14 * std::pow(10.0, 3.0 * i / 100.0) : 1e-11 * (1 + 0.3 * (i - 100) / 150.0));
    zs.push_back(1e-3 * (1 + 0.5 * std::tanh((i - 80) / 20.0)));
  }
  EXPECT_FALSE(detect_breathing(qs, zs, dt).detected);
  const Breathing b = detect_breathing(q2, z2, dt);
  ASSERT_TRUE(b.detected);
  EXPECT_NEAR(b.period_s, 0.05, 0.05 * 0.05 * 4.0 / 1.0);  // one bin (4 Hz) around 20 Hz
  EXPECT_NEAR(b.relative_amplitude, 0.2, 0.05);
}

}  // namespace
}  // namespace selfcharge::analysis
