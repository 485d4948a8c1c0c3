// The analysis of a charging run (charging.hpp).
#include "selfcharge/analysis/charging.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace selfcharge::analysis {

namespace {

double nan() { return std::numeric_limits<double>::quiet_NaN(); }

// Slope of log10 y over t where y > 0 (least squares; NaN with < 3 points).
double log_slope(std::span<const double> t, std::span<const double> y) {
  std::vector<double> tt, ly;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (y[i] > 0) {
      tt.push_back(t[i]);
      ly.push_back(std::log10(y[i]));
    }
  if (tt.size() < 3) return nan();
  double mt = 0, my = 0;
  for (std::size_t i = 0; i < tt.size(); ++i) {
    mt += tt[i];
    my += ly[i];
  }
  mt /= static_cast<double>(tt.size());
  my /= static_cast<double>(tt.size());
  double stt = 0, sty = 0;
  for (std::size_t i = 0; i < tt.size(); ++i) {
    stt += (tt[i] - mt) * (tt[i] - mt);
    sty += (tt[i] - mt) * (ly[i] - my);
  }
  return stt > 0 ? sty / stt : nan();
}

}  // namespace

// The linear region that changes log10 q̄ most, not the longest: a bed that
// charges up does so in a short steep phase, then drifts slowly and
// straight (measured on the paper's bed, docs/dem.md: the longest rule took
// the drift, 2.1 decades/s, after the growth at tens of decades/s).
ChargeGrowth fit_charge_growth(const std::vector<double>& t, const std::vector<double>& ly) {
  ChargeGrowth cg;
  cg.rule =
      "the linear region of log10 q_bar (within 0.02 decades RMS) over which it changes most "
      "(fit::fit_growth_rate, select = largest change)";
  fit::GrowthRateOptions go;
  go.select = fit::GrowthRateOptions::Select::kLargestChange;
  fit::GrowthRate& g = cg.rate;
  if (t.size() >= 5) g = fit::fit_growth_rate(t, ly, go);
  if (!g.found && t.size() >= 3) {
    // No region passes the linearity and minimum-change rules (short runs,
    // decaying or saturated charge): the slope over the whole window, said so.
    fit::GrowthRateOptions all;
    all.tolerance_log10 = 1e9;
    all.min_change_log10 = 0;
    all.min_points = 3;
    all.length_slack = 0;
    g = fit::fit_growth_rate(t, ly, all);
    cg.rule = "no linear region within 0.02 decades RMS: least squares over the whole charging window";
    cg.fallback = true;
  }
  if (g.found) {
    cg.line_t = {g.t_begin, g.t_end};
    cg.line_log10 = {g.intercept_log10 + g.rate_log10 * g.t_begin, g.intercept_log10 + g.rate_log10 * g.t_end};
  }
  return cg;
}

TouchDecomposition touch_decomposition(std::span<const dem::Sample> samples, double t_begin, double t_end,
                                       double rate_log10_per_s, std::size_t grains) {
  TouchDecomposition d;
  const dem::Sample* first = nullptr;
  const dem::Sample* last = nullptr;
  for (const auto& r : samples)
    if (r.phase == 1 && r.t_s >= t_begin && r.t_s <= t_end) {
      if (!first) first = &r;
      last = &r;
    }
  if (!first || last == first || grains == 0) return d;
  const double dt = last->t_s - first->t_s;
  const auto ft = static_cast<double>(last->first_touches - first->first_touches);
  const auto rt = static_cast<double>(last->retouches - first->retouches);
  d.found = dt > 0;
  if (!d.found) return d;
  d.touches_per_grain_per_s = 2.0 * ft / (static_cast<double>(grains) * dt);
  d.retouch_fraction = ft + rt > 0 ? rt / (ft + rt) : nan();
  d.log10_gain_per_touch = d.touches_per_grain_per_s > 0 ? rate_log10_per_s / d.touches_per_grain_per_s : nan();
  return d;
}

ChargingAnalysis analyse_charging(std::span<const dem::Sample> samples, std::span<const FrameObservables> frames,
                                  double sample_interval_s, double gravity_m_s2, double slice_m, std::size_t grains) {
  ChargingAnalysis a;
  // ---- the growth rate of log10 q̄ over the charging window (agitation)
  std::vector<double> t, ly, dz, qb;
  for (const auto& r : samples)
    if (r.phase == 1) {
      qb.push_back(r.q_bar_C);
      dz.push_back(r.delta_z_m);
      if (r.q_bar_C > 0) {
        t.push_back(r.t_s);
        ly.push_back(std::log10(r.q_bar_C));
      }
    }
  a.growth = fit_charge_growth(t, ly);
  if (a.growth.rate.found)
    a.touches = touch_decomposition(samples, a.growth.rate.t_begin, a.growth.rate.t_end, a.growth.rate.rate_log10,
                                    grains);
  // ---- spectra of q̄ and Δz, breathing (paper Fig. 4)
  std::size_t block = 1;
  const auto qs = block_mean(qb, 2048, &block);
  const auto zs = block_mean(dz, 2048, &block);
  const double dts = sample_interval_s * static_cast<double>(block);
  a.q_bar_spectrum = power_spectrum(qs, dts);
  a.delta_z_spectrum = power_spectrum(zs, dts);
  a.spectrum_resolution_Hz = a.q_bar_spectrum.frequency_Hz.size() > 1 ? a.q_bar_spectrum.frequency_Hz[1] : 0.0;
  a.breathing = detect_breathing(qs, zs, dts);
  // ---- the bed by height over the charging window
  std::vector<const FrameObservables*> ag;
  for (const auto& f : frames)
    if (f.phase == 1) ag.push_back(&f);
  if (ag.empty() || frames.empty()) return a;
  a.has_bed = true;
  BedByHeight& b = a.bed;
  const std::size_t ns = frames.front().abs_q_C.size();
  b.slice_m = slice_m;
  for (auto* v : {&b.abs_charge_C, &b.grains, &b.granular_temperature_m2_s2, &b.solid_fraction, &b.contacts})
    v->assign(ns, 0.0);
  b.charge_growth_log10_per_s.assign(ns, nan());
  double dense = 0, p99 = 0;
  for (const auto* f : ag) {
    for (std::size_t k = 0; k < ns; ++k) {
      b.abs_charge_C[k] += f->abs_q_C[k] / static_cast<double>(ag.size());
      b.grains[k] += f->grains[k] / static_cast<double>(ag.size());
      b.granular_temperature_m2_s2[k] += f->temperature_m2_s2[k] / static_cast<double>(ag.size());
      b.solid_fraction[k] += f->solid_fraction[k] / static_cast<double>(ag.size());
      b.contacts[k] += f->contacts[k] / static_cast<double>(ag.size());
    }
    dense += f->dense_top_m / static_cast<double>(ag.size());
    p99 += f->p99_top_m / static_cast<double>(ag.size());
  }
  b.dense_top_m = dense;
  b.p99_height_m = p99;
  std::vector<double>& slope = b.charge_growth_log10_per_s;
  std::size_t most = 0, fastest = 0;
  for (std::size_t k = 0; k < ns; ++k) {
    if (b.abs_charge_C[k] > b.abs_charge_C[most]) most = k;
    std::vector<double> tk, yk;
    for (const auto* f : ag) {
      tk.push_back(f->t_s);
      yk.push_back(f->abs_q_C[k]);
    }
    if (b.grains[k] >= 1.0) slope[k] = log_slope(tk, yk);
    if (std::isfinite(slope[k]) && (!std::isfinite(slope[fastest]) || slope[k] > slope[fastest])) fastest = k;
  }
  b.most_charged_slice = most;
  b.fastest_slice = fastest;
  b.fastest_found = std::isfinite(slope[fastest]);
  // R_cg of the whole bed and of the fastest-charging layers (three slices
  // centred on the fastest one, as the paper's layers 14–16) per frame.
  a.layers_lo = fastest > 0 ? fastest - 1 : 0;
  a.layers_hi = std::min(ns - 1, fastest + 1);
  for (const auto& f : frames) {
    a.r_cg_bed.push_back(layers_coulomb_gravity_ratio(f, 0, ns - 1, gravity_m_s2));
    a.r_cg_layers.push_back(layers_coulomb_gravity_ratio(f, a.layers_lo, a.layers_hi, gravity_m_s2));
  }
  return a;
}

CoarseSeries coarse_log10_q_bar(std::span<const dem::Sample> samples, double first_kick_s, double interval_s) {
  CoarseSeries c;
  c.interval_s = interval_s;
  if (!(interval_s > 0)) return c;
  double next = 0;  // the next multiple of interval_s to take, from the first kick
  for (const dem::Sample& r : samples) {
    if (r.phase != 1) continue;
    const double t = r.t_s - first_kick_s;
    // A sample within a rounding of a multiple belongs to it (the sample
    // clock and the multiples are both sums of steps).
    if (t < next - 1e-9 * interval_s) continue;
    c.t_s.push_back(t);
    c.log10_q_bar_C.push_back(r.q_bar_C > 0 ? std::log10(r.q_bar_C) : nan());
    next = (std::floor(t / interval_s + 1e-9) + 1) * interval_s;
  }
  return c;
}

}  // namespace selfcharge::analysis
