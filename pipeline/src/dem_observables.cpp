#include "dem_observables.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "selfcharge/core/constants.hpp"

namespace selfcharge::pipeline {

using dem::GrainState;
using dem::Vec3;

double net_charge_C(const std::array<double, 6>& q) {
  return ((q[0] + q[1]) + (q[2] + q[3])) + (q[4] + q[5]);
}

double mean_abs_charge_C(const GrainState& s) {
  if (s.size() == 0) return 0.0;
  double sum = 0;
  for (const auto& q : s.charges_C) sum += std::fabs(net_charge_C(q));
  return sum / static_cast<double>(s.size());
}

std::vector<double> charge_by_height_C(const GrainState& s, double slice_m, std::size_t n) {
  std::vector<double> out(n, 0.0);
  if (n == 0) return out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double z = std::max(0.0, s.position_m[i].z);
    const auto k = std::min(n - 1, static_cast<std::size_t>(z / slice_m));
    out[k] += std::fabs(net_charge_C(s.charges_C[i]));
  }
  return out;
}

namespace {
double wrap(double d, double l) {
  if (l <= 0) return d;
  return d - l * std::round(d / l);
}
}  // namespace

std::vector<double> nearest_distances_m(const GrainState& s, double lx, double ly) {
  const std::size_t n = s.size();
  std::vector<double> out(n, std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < n; ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const Vec3 d = s.position_m[j] - s.position_m[i];
      const double dx = wrap(d.x, lx), dy = wrap(d.y, ly);
      best = std::min(best, dx * dx + dy * dy + d.z * d.z);
    }
    out[i] = std::sqrt(best);
  }
  return out;
}

double mean_nearest_distance_m(const GrainState& s, double lx, double ly,
                               std::span<const std::size_t> select) {
  const std::size_t n = s.size();
  if (n < 2) return std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> r = nearest_distances_m(s, lx, ly);
  double sum = 0;
  std::size_t count = 0;
  if (select.empty()) {
    for (double v : r) sum += v;
    count = n;
  } else {
    for (std::size_t i : select) sum += r[i];
    count = select.size();
  }
  return sum / static_cast<double>(count);
}

double coulomb_gravity_ratio(const GrainState& s, double lx, double ly, double g,
                             std::span<const std::size_t> select) {
  std::vector<std::size_t> all;
  if (select.empty()) {
    all.resize(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) all[i] = i;
    select = all;
  }
  if (select.empty() || !(g > 0)) return std::numeric_limits<double>::quiet_NaN();
  double q = 0, m = 0;
  for (std::size_t i : select) {
    q += std::fabs(net_charge_C(s.charges_C[i]));
    m += s.mass_kg[i];
  }
  q /= static_cast<double>(select.size());
  m /= static_cast<double>(select.size());
  const double r = mean_nearest_distance_m(s, lx, ly, select);
  return constants::coulomb_k_Nm2_C2 * q * q / (r * r * m * g);
}

Vec3 permanent_polarisation_Cm(const GrainState& s, std::span<const double> rd_m) {
  // Body axes +x −x +y −y +z −z rotated to space: domain k sits at
  // x_i + R_d R(q_i) e_k, so its dipole contribution is q_ik R_d R e_k.
  Vec3 p{};
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto& c = s.charges_C[i];
    const Vec3 body{c[0] - c[1], c[2] - c[3], c[4] - c[5]};
    p += rd_m[i] * dem::rotate(s.orientation[i], body);
  }
  return p;
}

std::vector<std::size_t> grains_in_slices(const GrainState& s, double slice_m, std::size_t k0,
                                          std::size_t k1) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto k = static_cast<std::size_t>(std::max(0.0, s.position_m[i].z) / slice_m);
    if (k >= k0 && k <= k1) out.push_back(i);
  }
  return out;
}

Spectrum power_spectrum(std::span<const double> y, double dt) {
  Spectrum sp;
  const std::size_t n = y.size();
  if (n < 4 || !(dt > 0)) return sp;
  double mean = 0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(n);
  std::vector<double> w(n);
  double wsum2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double h = 0.5 - 0.5 * std::cos(2 * constants::pi * static_cast<double>(i) / static_cast<double>(n - 1));
    w[i] = (y[i] - mean) * h;
    wsum2 += h * h;
  }
  const std::size_t half = n / 2;
  double total = 0;
  for (std::size_t k = 0; k <= half; ++k) {
    double re = 0, im = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double a = -2 * constants::pi * static_cast<double>(k * i % n) / static_cast<double>(n);
      re += w[i] * std::cos(a);
      im += w[i] * std::sin(a);
    }
    // One-sided: double every bin but DC and Nyquist; Hann power restored by 1/Σh².
    const double f = (k == 0 || (n % 2 == 0 && k == half)) ? 1.0 : 2.0;
    const double pw = f * (re * re + im * im) / (static_cast<double>(n) * wsum2);
    sp.frequency_Hz.push_back(static_cast<double>(k) / (static_cast<double>(n) * dt));
    sp.power.push_back(pw);
    total += pw;
  }
  std::size_t best = 0;
  for (std::size_t k = 2; k < sp.power.size(); ++k)
    if (best == 0 || sp.power[k] > sp.power[best]) best = k;
  if (best > 0 && total > 0) {
    sp.peak_frequency_Hz = sp.frequency_Hz[best];
    sp.peak_fraction = sp.power[best] / total;
  }
  return sp;
}

namespace {
std::vector<double> detrended(std::span<const double> y) {
  const std::size_t n = y.size();
  double mt = 0, my = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mt += static_cast<double>(i);
    my += y[i];
  }
  mt /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double ctt = 0, cty = 0;
  for (std::size_t i = 0; i < n; ++i) {
    ctt += (static_cast<double>(i) - mt) * (static_cast<double>(i) - mt);
    cty += (static_cast<double>(i) - mt) * (y[i] - my);
  }
  const double b = ctt > 0 ? cty / ctt : 0.0;
  std::vector<double> r(n);
  for (std::size_t i = 0; i < n; ++i) r[i] = y[i] - my - b * (static_cast<double>(i) - mt);
  return r;
}
// The strongest bin from k = 3 on and its share of the total power; none
// (0) when it does not stand above the bin below it (being the largest from
// k = 3 on, it already stands above those after it): the tail of a trend's
// low-frequency power falls monotonically and has no line of its own.
std::pair<std::size_t, double> peak_from_three(const Spectrum& sp) {
  double total = 0;
  for (double p : sp.power) total += p;
  std::size_t best = 0;
  for (std::size_t k = 3; k < sp.power.size(); ++k)
    if (best == 0 || sp.power[k] > sp.power[best]) best = k;
  if (best == 0 || !(sp.power[best] > sp.power[best - 1])) return {0, 0.0};
  return {best, total > 0 ? sp.power[best] / total : 0.0};
}
}  // namespace

Breathing detect_breathing(std::span<const double> q_bar, std::span<const double> delta_z, double dt_s) {
  Breathing b;
  if (q_bar.size() < 8 || q_bar.size() != delta_z.size() || !(dt_s > 0)) return b;
  const Spectrum sq = power_spectrum(detrended(q_bar), dt_s), sz = power_spectrum(detrended(delta_z), dt_s);
  const auto [kq, fq] = peak_from_three(sq);
  const auto [kz, fz] = peak_from_three(sz);
  if (kq == 0 || kz == 0 || fq < 0.1 || fz < 0.1 || (kq > kz ? kq - kz : kz - kq) > 1) return b;
  double mean = 0;
  for (double v : q_bar) mean += v;
  mean /= static_cast<double>(q_bar.size());
  b.detected = true;
  b.period_s = 1.0 / sq.frequency_Hz[kq];
  b.relative_amplitude = mean > 0 ? std::sqrt(2 * sq.power[kq]) / mean : 0.0;
  return b;
}

}  // namespace selfcharge::pipeline
