#include "selfcharge/turing/pattern.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "selfcharge/core/constants.hpp"
#include "selfcharge/turing/dispersion.hpp"

namespace selfcharge::turing {

namespace {
double lambda1(const Parameters& p, double k2) { return eigenvalues(mode_matrix(p, k2)).lambda1.real(); }
}  // namespace

ContinuumFastest continuum_fastest(const Parameters& p) {
  ContinuumFastest f;
  f.wavelength = std::numeric_limits<double>::infinity();
  f.rate_ln = std::max(0.0, p.A - p.B);
  const double num = p.A * p.Dc - p.B * p.Dp;
  if (!(p.Dp > 0 && p.Dc > 0 && num > 0)) return f;
  f.band_kappa2 = num / (p.Dp * p.Dc);
  // Golden section on [0, κc²].
  const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = 0, hi = f.band_kappa2;
  double x1 = hi - gr * (hi - lo), x2 = lo + gr * (hi - lo);
  double f1 = lambda1(p, x1), f2 = lambda1(p, x2);
  for (int it = 0; it < 200 && hi - lo > 1e-14 * f.band_kappa2; ++it) {
    if (f1 < f2) {
      lo = x1, x1 = x2, f1 = f2, x2 = lo + gr * (hi - lo), f2 = lambda1(p, x2);
    } else {
      hi = x2, x2 = x1, f2 = f1, x1 = hi - gr * (hi - lo), f1 = lambda1(p, x1);
    }
  }
  const double k2 = 0.5 * (lo + hi);
  const double r = lambda1(p, k2);
  // The homogeneous mode (κ = 0, rate A − B) can outgrow the band's peak.
  if (!(k2 > 0) || r <= p.A - p.B) return f;
  f.finite = true;
  f.kappa2 = k2;
  f.wavelength = 2 * constants::pi / std::sqrt(k2);
  f.rate_ln = r;
  return f;
}

double resolved_dx(const Parameters& p, double cells_per_wavelength, double fallback) {
  const ContinuumFastest f = continuum_fastest(p);
  return f.finite && cells_per_wavelength > 0 ? f.wavelength / cells_per_wavelength : fallback;
}

namespace {
// One mode's weights and rates for the transient's energy split.
struct ModeSplit {
  double l1 = 0, l2 = 0;  // real parts
  double e1 = 0, e2 = 0;  // |v_C|² ‖w‖² of the growing and decaying parts (e2 = 0: no partner)
};

ModeSplit split(const Parameters& p, double k2, bool k0) {
  ModeSplit s;
  const Mat2 m = k0 ? make_mat2(p.A, p.A, -p.B, -p.B) : mode_matrix(p, k2);
  const Eigen2 e = eigenvalues(m);
  s.l1 = e.lambda1.real();
  s.l2 = e.lambda2.real();
  if (e.lambda1.imag() != 0 || s.l1 == s.l2) {
    s.e1 = 1;  // complex pair or a Jordan block: no decaying partner to wait for
    return s;
  }
  // Eigenvector of λ: (b, λ − a) or (λ − d, c), whichever is larger.
  auto vec = [&](double l, double* x, double* y) {
    const double ax = m.b, ay = l - m.a, bx = l - m.d, by = m.c;
    if (ax * ax + ay * ay >= bx * bx + by * by) *x = ax, *y = ay;
    else *x = bx, *y = by;
    const double n = std::hypot(*x, *y);
    *x /= n, *y /= n;
  };
  double v1x, v1y, v2x, v2y;
  vec(s.l1, &v1x, &v1y);
  vec(s.l2, &v2x, &v2y);
  const double det = v1x * v2y - v2x * v1y;
  if (!(std::fabs(det) > 1e-14)) {
    s.e1 = 1;
    return s;
  }
  // Rows of V⁻¹: w1 = (v2y, −v2x)/det, w2 = (−v1y, v1x)/det.
  const double w1 = (v2y * v2y + v2x * v2x) / (det * det), w2 = (v1y * v1y + v1x * v1x) / (det * det);
  s.e1 = v1y * v1y * w1;  // C is the second component
  s.e2 = v2y * v2y * w2;
  return s;
}

std::vector<ModeSplit> all_modes(const Parameters& p, const Grid& g) {
  std::vector<ModeSplit> v;
  v.reserve(g.cells());
  for (int mx = 0; mx < g.nx; ++mx)
    for (int my = 0; my < g.ny; ++my)
      for (int mz = 0; mz < g.nz; ++mz)
        v.push_back(split(p, kappa2(g, mx, my, mz), mx == 0 && my == 0 && mz == 0));
  return v;
}

double ratio_at(const std::vector<ModeSplit>& modes, double t) {
  double top = -std::numeric_limits<double>::infinity();
  for (const ModeSplit& m : modes) top = std::max(top, 2 * m.l1 * t);
  double e1 = 0, e2 = 0;
  for (const ModeSplit& m : modes) {
    e1 += m.e1 * std::exp(2 * m.l1 * t - top);
    if (m.e2 > 0) e2 += m.e2 * std::exp(2 * m.l2 * t - top);
  }
  return e1 > 0 ? e2 / e1 : std::numeric_limits<double>::infinity();
}
}  // namespace

double transient_energy_ratio(const Parameters& p, const Grid& g, double t) {
  return ratio_at(all_modes(p, g), t);
}

TransientEnd transient_end(const Parameters& p, const Grid& g, double energy_ratio) {
  TransientEnd r;
  r.energy_ratio = energy_ratio;
  const std::vector<ModeSplit> modes = all_modes(p, g);
  r.ratio_at_zero = ratio_at(modes, 0.0);
  // The slowest separation sets the scale: scan to 60 e-folds of it.
  double gap = std::numeric_limits<double>::infinity();
  for (const ModeSplit& m : modes)
    if (m.e2 > 0) gap = std::min(gap, m.l1 - m.l2);
  if (!std::isfinite(gap) || !(gap > 0)) return r;
  const double t_max = 60.0 / gap;
  // Last scan time above the bound, then bisection to the crossing after it.
  const int n = 1200;
  double last_above = -1;
  for (int i = 0; i <= n; ++i) {
    const double t = t_max * i / n;
    if (ratio_at(modes, t) > energy_ratio) last_above = t;
  }
  if (last_above < 0) return r;
  double lo = last_above, hi = std::min(t_max, last_above + t_max / n);
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (ratio_at(modes, mid) > energy_ratio ? lo : hi) = mid;
  }
  r.t = hi;
  return r;
}

double pattern_kappa2(const Grid& g, const std::vector<double>& u) {
  if (u.size() != g.cells() || u.empty()) return 0;
  double sw = 0, su = 0;
  for (int ix = 0; ix < g.nx; ++ix)
    for (int iy = 0; iy < g.ny; ++iy)
      for (int iz = 0; iz < g.nz; ++iz) {
        const double w = g.layer_weight(iz);
        sw += w;
        su += w * u[g.index(ix, iy, iz)];
      }
  const double mean = su / sw;
  // (u, −∇²u)_W as a sum over the stencil's edges: x and y edges weighted by
  // their layer, z edges by 1 (the node mirror's half-weight end layers make
  // −∇² self-adjoint in W; the cell mirror's weights are all 1).
  double form = 0, norm = 0;
  for (int ix = 0; ix < g.nx; ++ix)
    for (int iy = 0; iy < g.ny; ++iy)
      for (int iz = 0; iz < g.nz; ++iz) {
        const double w = g.layer_weight(iz);
        const double v = u[g.index(ix, iy, iz)] - mean;
        norm += w * v * v;
        const double dxv = u[g.index((ix + 1) % g.nx, iy, iz)] - u[g.index(ix, iy, iz)];
        const double dyv = u[g.index(ix, (iy + 1) % g.ny, iz)] - u[g.index(ix, iy, iz)];
        form += w * (dxv * dxv + dyv * dyv);
        if (iz + 1 < g.nz) {
          const double dzv = u[g.index(ix, iy, iz + 1)] - u[g.index(ix, iy, iz)];
          form += dzv * dzv;
        }
      }
  return norm > 0 ? form / (norm * g.dx * g.dx) : 0.0;
}

double pattern_wavelength(const Grid& g, const std::vector<double>& u) {
  const double k2 = pattern_kappa2(g, u);
  return k2 > 0 ? 2 * constants::pi / std::sqrt(k2) : std::numeric_limits<double>::infinity();
}

}  // namespace selfcharge::turing
