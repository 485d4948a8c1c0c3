#include "selfcharge/turing/dispersion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "selfcharge/core/constants.hpp"

namespace selfcharge::turing {

Mat2 mode_matrix(const Parameters& p, double k2) {
  Mat2 m;
  m.a = p.A - p.Dp * k2;
  m.b = p.A;
  m.c = -p.B;
  m.d = -p.B - p.Dc * k2;
  // a·d − b·c = (A − Dp κ²)(−B − Dc κ²) + A B: the ±AB cancel exactly here.
  m.det = k2 * (p.B * p.Dp - p.A * p.Dc + p.Dp * p.Dc * k2);
  m.half_diff = 0.5 * (p.A + p.B + (p.Dc - p.Dp) * k2);
  return m;
}

Mat2 make_mat2(double a, double b, double c, double d) {
  Mat2 m;
  m.a = a;
  m.b = b;
  m.c = c;
  m.d = d;
  m.det = a * d - b * c;
  m.half_diff = 0.5 * (a - d);
  return m;
}

Eigen2 eigenvalues(const Mat2& m) {
  // λ = μ ± sqrt(q), μ = tr/2, q = ((a − d)/2)² + b c.
  const double mu = 0.5 * (m.a + m.d);
  const double q = m.half_diff * m.half_diff + m.b * m.c;
  Eigen2 e;
  if (q >= 0) {
    const double s = std::sqrt(q);
    // The root of larger modulus has no cancellation; the other is det/root
    // (Vieta). This keeps the slow Turing root ~1e−4 accurate next to a fast
    // root ~−4 (relative error ε instead of ε·4/1e−4).
    const double big = mu >= 0 ? mu + s : mu - s;
    const double small = big != 0 ? m.det / big + 0.0 : 0.0;  // + 0.0: no "-0" in outputs
    const double l1 = std::max(big, small), l2 = std::min(big, small);
    e.lambda1 = {l1, 0.0};
    e.lambda2 = {l2, 0.0};
  } else {
    const double beta = std::sqrt(-q);
    e.lambda1 = {mu, beta};
    e.lambda2 = {mu, -beta};
  }
  return e;
}

namespace {
// φ1(z) = (e^z − 1)/z for z ≤ 0, with φ1(0) = 1; expm1 keeps it accurate near 0.
double phi1(double z) { return z == 0 ? 1.0 : std::expm1(z) / z; }
}  // namespace

Mat2Value expm2(const Mat2& m, double t) {
  const double mu = 0.5 * (m.a + m.d);
  const double q = m.half_diff * m.half_diff + m.b * m.c;
  if (q >= 0) {
    const Eigen2 e = eigenvalues(m);
    const double l1 = e.lambda1.real(), l2 = e.lambda2.real();
    const double g = std::exp(l1 * t);
    const double h = t * phi1((l2 - l1) * t);  // ≤ t, never overflows
    return {g * (1.0 + h * (m.a - l1)), g * h * m.b, g * h * m.c, g * (1.0 + h * (m.d - l1))};
  }
  const double beta = std::sqrt(-q);
  const double g = std::exp(mu * t);
  const double bt = beta * t;
  const double cs = std::cos(bt);
  // sin(βt)/β, with its Taylor series where βt is tiny.
  const double sb = std::fabs(bt) < 1e-4 ? t * (1.0 - bt * bt / 6.0) : std::sin(bt) / beta;
  return {g * (cs + sb * (m.a - mu)), g * sb * m.b, g * sb * m.c, g * (cs + sb * (m.d - mu))};
}

double kappa2(const Grid& g, int mx, int my, int mz) {
  const double pi = constants::pi;
  const double sx = std::sin(pi * mx / g.nx), sy = std::sin(pi * my / g.ny);
  const double zden = g.z_boundary == ZBoundary::kCellMirror ? 2.0 * g.nz : 2.0 * (g.nz - 1);
  const double sz = std::sin(pi * mz / zden);
  return 4.0 / (g.dx * g.dx) * (sx * sx + sy * sy + sz * sz);
}

bool onset_predicate(const Parameters& p) {
  return p.A * p.Dc - p.B * p.Dp > 0 || p.A > p.B;
}

std::vector<ModeRate> dispersion_modes(const Parameters& p, const Grid& g) {
  // Every distinct mode class once: positions m and n − m of a periodic
  // direction share κ² and J, so m = 0 … n/2 covers them all.
  std::vector<ModeRate> modes;
  for (int mx = 0; mx <= g.nx / 2; ++mx)
    for (int my = 0; my <= g.ny / 2; ++my)
      for (int mz = 0; mz < g.nz; ++mz) {
        const double k2 = kappa2(g, mx, my, mz);
        const Eigen2 e = eigenvalues(mode_matrix(p, k2));
        modes.push_back({mx, my, mz, k2, e.lambda1.real(), e.lambda1.imag() != 0});
      }
  return modes;
}

Dispersion dispersion(const Parameters& p, const Grid& g) {
  Dispersion d;
  d.onset_paper = onset_predicate(p);
  std::vector<ModeRate> modes = dispersion_modes(p, g);
  // The k = 0 mode has eigenvalues 0 (the conserved B·P + A·C) and A − B;
  // the non-trivial rate is A − B.
  modes[0].rate = p.A - p.B;
  modes[0].oscillatory = false;
  using Mode = ModeRate;
  const Mode* best = &modes[0];
  for (const Mode& m : modes)
    if (m.rate > best->rate) best = &m;
  d.rate_nontrivial = best->rate;
  d.rate = std::max(0.0, best->rate);
  d.mx = best->mx;
  d.my = best->my;
  d.mz = best->mz;
  d.kappa2 = best->kappa2;
  d.oscillatory = best->oscillatory;
  d.onset_discrete = d.rate_nontrivial > 0;
  d.rate_next = -std::numeric_limits<double>::infinity();
  for (const Mode& m : modes)
    if (std::fabs(m.kappa2 - best->kappa2) > 1e-12 * (1.0 + best->kappa2)) d.rate_next = std::max(d.rate_next, m.rate);
  return d;
}

double euler_dt_limit(const Parameters& p, const Grid& g) {
  double lim = std::numeric_limits<double>::infinity();
  auto consider = [&](std::complex<double> l) {
    if (l.real() < 0) lim = std::min(lim, -2.0 * l.real() / std::norm(l));
  };
  for (int mx = 0; mx <= g.nx / 2; ++mx)
    for (int my = 0; my <= g.ny / 2; ++my)
      for (int mz = 0; mz < g.nz; ++mz) {
        const Eigen2 e = eigenvalues(mode_matrix(p, kappa2(g, mx, my, mz)));
        consider(e.lambda1);
        consider(e.lambda2);
      }
  return lim;
}

}  // namespace selfcharge::turing
