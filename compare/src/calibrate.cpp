// The Turing time scale calibrated on DEM rates (calibrate.hpp).
#include "selfcharge/compare/calibrate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "selfcharge/core/error.hpp"
#include "selfcharge/io/h5.hpp"
#include "selfcharge/io/json.hpp"

namespace selfcharge::compare {

namespace fs = std::filesystem;

const char* to_string(CorrespondenceMode m) { return m == CorrespondenceMode::kPaper ? "paper" : "linear"; }
CorrespondenceMode correspondence_mode_from_string(const std::string& s) {
  if (s == "paper") return CorrespondenceMode::kPaper;
  if (s == "linear") return CorrespondenceMode::kFitLinear;
  throw InputError("{calibrate_correspondence} must be 'paper' or 'linear' (got '" + s + "')");
}

namespace {
constexpr double kMinStderr = 1e-9;  // decades/s
}  // namespace

std::vector<DemPoint> dem_points(const RateMap& m) {
  if (m.simulator != "dem") throw InputError("{calibrate_on} " + m.source.string() + " is not a DEM map");
  std::vector<DemPoint> v;
  for (std::size_t iy = 0; iy < m.ny(); ++iy)
    for (std::size_t ix = 0; ix < m.nx(); ++ix) {
      const std::size_t i = m.index(ix, iy);
      if (!m.done.empty() && !m.done[i]) continue;
      const double r = m.rate_log10[i], se = m.rate_log10_stderr[i];
      // A rate with a vanishing error (a flat q-bar: 0 ± 1e-12) carries no
      // information about a rate, only about a fit that found nothing to fit;
      // left out like a point without a rate.
      if (!std::isfinite(r) || !std::isfinite(se) || !(se > kMinStderr)) continue;
      char b[64];
      std::snprintf(b, sizeof b, " (chi_e %g, eta %g)", m.x[ix], m.y[iy]);
      v.push_back({m.x[ix], m.y[iy], r, se, m.source.string() + b});
    }
  return v;
}

std::vector<DemPoint> read_dem_points(const fs::path& p) {
  if (fs::is_directory(p)) {
    const fs::path s = p / "summary.json";
    if (!fs::exists(s)) throw InputError("{calibrate_on} " + p.string() + " holds no summary.json (give a dem run directory or a DEM rate_map.h5)");
    const io::Json j = io::read_json(s);
    auto num = [&](const io::Json& o, const char* k) {
      return o.contains(k) && o[k].is_number() ? o[k].get<double>() : std::nan("");
    };
    if (!j.contains("charging") || !j["charging"].is_object())
      throw InputError("{calibrate_on} " + s.string() + " is not a dem summary with charging (no \"charging\")");
    DemPoint d{num(j["charging"], "chi_e"), num(j["charging"], "eta"), num(j, "rate_log10_per_s"),
               num(j, "rate_log10_stderr_per_s"), p.string()};
    if (!std::isfinite(d.chi_e) || !std::isfinite(d.eta) || !std::isfinite(d.rate_log10_per_s) ||
        !(d.rate_log10_stderr_per_s > kMinStderr))
      throw InputError("{calibrate_on} " + s.string() +
                       " has no charging rate with a standard error (rate_log10_per_s, rate_log10_stderr_per_s)");
    return {d};
  }
  return dem_points(read_rate_map(p));
}

double interpolate_rate(const RateMap& m, double x, double y) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto locate = [](const std::vector<double>& a, double v, std::size_t* i, double* f) {
    if (a.size() == 1) {
      if (std::fabs(v - a[0]) > 1e-12 * (1 + std::fabs(a[0]))) return false;
      *i = 0, *f = 0;
      return true;
    }
    const double tol = 1e-9 * (a.back() - a.front());
    if (v < a.front() - tol || v > a.back() + tol) return false;
    std::size_t k = static_cast<std::size_t>(std::upper_bound(a.begin(), a.end(), v) - a.begin());
    k = std::clamp<std::size_t>(k, 1, a.size() - 1);
    *i = k - 1;
    *f = std::clamp((v - a[k - 1]) / (a[k] - a[k - 1]), 0.0, 1.0);
    return true;
  };
  std::size_t ix = 0, iy = 0;
  double fx = 0, fy = 0;
  if (!locate(m.x, x, &ix, &fx) || !locate(m.y, y, &iy, &fy)) return nan;
  const std::size_t ix1 = std::min(ix + 1, m.nx() - 1), iy1 = std::min(iy + 1, m.ny() - 1);
  const double v00 = m.rate_log10[m.index(ix, iy)], v10 = m.rate_log10[m.index(ix1, iy)];
  const double v01 = m.rate_log10[m.index(ix, iy1)], v11 = m.rate_log10[m.index(ix1, iy1)];
  return (1 - fy) * ((1 - fx) * v00 + fx * v10) + fy * ((1 - fx) * v01 + fx * v11);
}

namespace {

constexpr double kOutsidePenalty = 1e6;  // χ² per point mapped outside the Turing map

struct Solve {
  double k = 0, k_var = 0, chi2 = 0;  // k = 1/τ
  std::size_t used = 0, outside = 0;
};

// Fixed correspondence: k = Σ w R r / Σ w R² over the points (except `skip`).
Solve solve_k(const std::vector<DemPoint>& d, const RateMap& t, const Correspondence& c, std::size_t skip) {
  Solve s;
  double swr = 0, sww = 0;
  std::vector<double> R(d.size(), std::nan(""));
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (i == skip) continue;
    R[i] = interpolate_rate(t, c.A(d[i].chi_e), c.AmB(d[i].eta));
    if (!std::isfinite(R[i])) {
      ++s.outside;
      continue;
    }
    const double w = 1 / (d[i].rate_log10_stderr_per_s * d[i].rate_log10_stderr_per_s);
    swr += w * R[i] * d[i].rate_log10_per_s;
    sww += w * R[i] * R[i];
    ++s.used;
  }
  s.k = sww > 0 ? swr / sww : std::nan("");
  s.k_var = sww > 0 ? 1 / sww : std::nan("");
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (i == skip || !std::isfinite(R[i])) continue;
    const double e = (d[i].rate_log10_per_s - s.k * R[i]) / d[i].rate_log10_stderr_per_s;
    s.chi2 += e * e;
  }
  return s;
}

// Nelder–Mead over (a_A, b_0, b_η) in units of the start's scale.
Correspondence fit_linear(const std::vector<DemPoint>& d, const RateMap& t, const Correspondence& c0, std::size_t skip) {
  const double sa = std::fabs(c0.a_A) > 0 ? std::fabs(c0.a_A) : 1e-4;
  const double sb = std::max(std::fabs(c0.b_0), std::fabs(c0.b_eta)) > 0 ? std::max(std::fabs(c0.b_0), std::fabs(c0.b_eta)) : 1e-4;
  auto make = [&](const double* x) { return Correspondence{c0.a_A + sa * x[0], c0.b_0 + sb * x[1], c0.b_eta + sb * x[2]}; };
  auto f = [&](const double* x) {
    const Solve s = solve_k(d, t, make(x), skip);
    return (std::isfinite(s.chi2) ? s.chi2 : 1e300) + kOutsidePenalty * static_cast<double>(s.outside);
  };
  double X[4][3] = {{0, 0, 0}, {0.2, 0, 0}, {0, 0.2, 0}, {0, 0, 0.2}}, F[4];
  for (int i = 0; i < 4; ++i) F[i] = f(X[i]);
  for (int it = 0; it < 2000; ++it) {
    int o[4] = {0, 1, 2, 3};
    std::sort(o, o + 4, [&](int a, int b) { return F[a] < F[b]; });
    const int best = o[0], worst = o[3], second = o[2];
    if (std::fabs(F[worst] - F[best]) <= 1e-12 * (1 + std::fabs(F[best]))) break;
    double cen[3] = {0, 0, 0};
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) cen[k] += X[o[i]][k] / 3;
    auto along = [&](double s, double* out) {
      for (int k = 0; k < 3; ++k) out[k] = cen[k] + s * (X[worst][k] - cen[k]);
    };
    double xr[3], xe[3], xc[3];
    along(-1, xr);
    const double fr = f(xr);
    if (fr < F[best]) {
      along(-2, xe);
      const double fe = f(xe);
      if (fe < fr) std::copy(xe, xe + 3, X[worst]), F[worst] = fe;
      else std::copy(xr, xr + 3, X[worst]), F[worst] = fr;
    } else if (fr < F[second]) {
      std::copy(xr, xr + 3, X[worst]), F[worst] = fr;
    } else {
      along(0.5, xc);
      const double fc = f(xc);
      if (fc < F[worst]) std::copy(xc, xc + 3, X[worst]), F[worst] = fc;
      else
        for (int i = 1; i < 4; ++i) {
          for (int k = 0; k < 3; ++k) X[o[i]][k] = X[best][k] + 0.5 * (X[o[i]][k] - X[best][k]);
          F[o[i]] = f(X[o[i]]);
        }
    }
  }
  int b = 0;
  for (int i = 1; i < 4; ++i)
    if (F[i] < F[b]) b = i;
  return make(X[b]);
}

}  // namespace

Calibration calibrate_time_scale(const std::vector<DemPoint>& dem, const RateMap& turing, CorrespondenceMode mode,
                                 const Correspondence& start) {
  Calibration c;
  c.mode = mode;
  const std::size_t none = std::numeric_limits<std::size_t>::max();
  const int n_par = mode == CorrespondenceMode::kPaper ? 1 : 4;
  c.correspondence = mode == CorrespondenceMode::kPaper ? start : fit_linear(dem, turing, start, none);
  const Solve s = solve_k(dem, turing, c.correspondence, none);
  c.points_used = s.used;
  c.points_outside = s.outside;
  c.dof = static_cast<int>(s.used) - n_par;
  char b[600];
  if (c.dof < 1) {
    c.status = "too_few_points";
    std::snprintf(b, sizeof b,
                  "The Turing time scale could not be calibrated: %zu DEM point(s) with a rate and an error inside the "
                  "Turing map (%zu outside), at least %d needed.",
                  s.used, s.outside, n_par + 1);
    c.sentence = b;
    return c;
  }
  if (!(s.k > 0)) {
    c.status = "no_positive_scale";
    std::snprintf(b, sizeof b,
                  "The Turing time scale could not be calibrated: the best scale 1/tau = %.3g is not positive (the "
                  "DEM rates do not grow where the Turing rates do).",
                  s.k);
    c.sentence = b;
    return c;
  }
  c.chi2 = s.chi2;
  c.chi2_per_dof = s.chi2 / c.dof;
  const double k_se = std::sqrt(s.k_var * std::max(1.0, c.chi2_per_dof));
  if (s.k < 2 * k_se) {
    c.status = "scale_not_determined";
    std::snprintf(b, sizeof b,
                  "The Turing time scale could not be calibrated: 1/tau = %.3g +- %.2g per s is within 2 standard "
                  "errors of 0 (%zu DEM points; chi2/dof = %.3g), so the DEM rates do not determine a time scale.",
                  s.k, k_se, s.used, c.chi2_per_dof);
    c.sentence = b;
    return c;
  }
  c.ok = true;
  c.status = "ok";
  c.fits = c.chi2_per_dof <= 1 + 3 * std::sqrt(2.0 / c.dof);
  c.tau_s = 1 / s.k;
  c.tau_stderr_s = k_se / (s.k * s.k);
  std::vector<double> zs, rel;
  for (std::size_t i = 0; i < dem.size(); ++i) {
    CalibratedPoint p;
    p.dem = dem[i];
    p.A = c.correspondence.A(dem[i].chi_e);
    p.AmB = c.correspondence.AmB(dem[i].eta);
    p.turing_rate_log10_per_unit = interpolate_rate(turing, p.A, p.AmB);
    p.predicted_log10_per_s = s.k * p.turing_rate_log10_per_unit;
    p.z = (dem[i].rate_log10_per_s - p.predicted_log10_per_s) / dem[i].rate_log10_stderr_per_s;
    p.held_out_predicted_log10_per_s = p.held_out_z = std::nan("");
    if (std::isfinite(p.turing_rate_log10_per_unit) && s.used >= static_cast<std::size_t>(n_par) + 2) {
      const Correspondence ci =
          mode == CorrespondenceMode::kPaper ? start : fit_linear(dem, turing, c.correspondence, i);
      const Solve si = solve_k(dem, turing, ci, i);
      const double Ri = interpolate_rate(turing, ci.A(dem[i].chi_e), ci.AmB(dem[i].eta));
      if (std::isfinite(si.k) && std::isfinite(Ri)) {
        p.held_out_predicted_log10_per_s = si.k * Ri;
        // The held-out prediction's own error (from the other points' fit) adds to the point's.
        const double pv = si.k_var * std::max(1.0, si.chi2 / std::max(1.0, static_cast<double>(si.used) - n_par)) * Ri * Ri;
        p.held_out_z = (dem[i].rate_log10_per_s - p.held_out_predicted_log10_per_s) /
                       std::sqrt(dem[i].rate_log10_stderr_per_s * dem[i].rate_log10_stderr_per_s + pv);
        zs.push_back(p.held_out_z);
        if (dem[i].rate_log10_per_s != 0)
          rel.push_back(std::fabs(p.held_out_predicted_log10_per_s / dem[i].rate_log10_per_s - 1));
      }
    }
    c.points.push_back(p);
  }
  double ss = 0;
  for (double z : zs) ss += z * z;
  c.held_out_rms_z = zs.empty() ? std::nan("") : std::sqrt(ss / static_cast<double>(zs.size()));
  if (rel.empty()) {
    c.held_out_median_rel_err = std::nan("");
  } else {
    std::sort(rel.begin(), rel.end());
    c.held_out_median_rel_err = rel.size() % 2 ? rel[rel.size() / 2] : 0.5 * (rel[rel.size() / 2 - 1] + rel[rel.size() / 2]);
  }
  std::snprintf(b, sizeof b,
                "tau = %.4g +- %.2g s per model time unit from %zu DEM points (%s correspondence A = %.4g chi_e, "
                "A - B = %.4g + %.4g eta); chi2/dof = %.3g (dof %d): %s; held out (leave-one-out): rms z = %.3g, "
                "median relative error %.3g.",
                c.tau_s, c.tau_stderr_s, s.used, to_string(mode), c.correspondence.a_A, c.correspondence.b_0,
                c.correspondence.b_eta, c.chi2_per_dof, c.dof,
                c.fits ? "the Turing model with one time scale reproduces the DEM rates within their errors"
                       : "the Turing model with one time scale does NOT reproduce the DEM rates (chi2/dof >> 1): the "
                         "paper's analogy fails here",
                c.held_out_rms_z, c.held_out_median_rel_err);
  c.sentence = b;
  return c;
}

}  // namespace selfcharge::compare
