// Power spectra and breathing (spectrum.hpp).
#include "selfcharge/analysis/spectrum.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "selfcharge/core/constants.hpp"

namespace selfcharge::analysis {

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

std::vector<double> block_mean(std::span<const double> y, std::size_t max_points, std::size_t* block) {
  *block = std::max<std::size_t>(1, (y.size() + max_points - 1) / max_points);
  std::vector<double> out;
  for (std::size_t i = 0; i + *block <= y.size(); i += *block) {
    double s = 0;
    for (std::size_t k = 0; k < *block; ++k) s += y[i + k];
    out.push_back(s / static_cast<double>(*block));
  }
  return out;
}

}  // namespace selfcharge::analysis
