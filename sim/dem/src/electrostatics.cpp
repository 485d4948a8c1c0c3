// Electrostatics of the charge model: kernels, the direct reference, and the
// near_far method with its measured error (see electrostatics.hpp for the
// model, its energy and the derivation of the forces).
//
// Determinism: every loop runs over target grains, and each target sums its
// sources in a fixed order (source grain, then image) into its own outputs,
// so results do not depend on the number of OpenMP threads.
#include "selfcharge/dem/electrostatics.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "selfcharge/core/constants.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/dem/charge.hpp"
#include "field_kernels.hpp"

namespace selfcharge::dem {

namespace {

constexpr double kE = constants::coulomb_k_Nm2_C2;
// Targets per OpenMP team below which loops stay serial (never changes results).
constexpr std::size_t kParallelTargets = 128;

// Symmetric 3×3 tensor (field gradients ∂_a E_b, symmetric as E is curl-free).
struct Sym3 {
  double xx = 0, yy = 0, zz = 0, xy = 0, xz = 0, yz = 0;
  Sym3& operator+=(const Sym3& o) {
    xx += o.xx; yy += o.yy; zz += o.zz; xy += o.xy; xz += o.xz; yz += o.yz;
    return *this;
  }
};
inline Vec3 mul(const Sym3& g, const Vec3& v) {
  return {g.xx * v.x + g.xy * v.y + g.xz * v.z, g.xy * v.x + g.yy * v.y + g.yz * v.z,
          g.xz * v.x + g.yz * v.y + g.zz * v.z};
}

// A grain's sources about its centre as a multipole: k_e Q, k_e D and the
// traceless second moment k_e S (S_ab = Σ q s_a s_b − δ_ab tr/3); the
// potential is kQ/r + kD·r/r³ + 3/2 r·S·r/r⁵ (r = target − centre).
// Traceless symmetric third moment (octupole): xxx yyy zzz xxy xxz xyy yyz xzz yzz xyz.
struct Oct {
  double c[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
};
constexpr int kOctIdx[10][3] = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {0, 0, 1}, {0, 0, 2},
                                {0, 1, 1}, {1, 1, 2}, {0, 2, 2}, {1, 2, 2}, {0, 1, 2}};
inline double comp(const Vec3& v, int k) { return k == 0 ? v.x : (k == 1 ? v.y : v.z); }
inline double comp(const Sym3& s, int a, int b) {
  if (a == b) return a == 0 ? s.xx : (a == 1 ? s.yy : s.zz);
  const int m = a + b;  // 1: xy, 2: xz, 3: yz
  return m == 1 ? s.xy : (m == 2 ? s.xz : s.yz);
}
// Traceless projection O_abc = M_abc − (δ_ab T_c + δ_ac T_b + δ_bc T_a)/5, T_c = M_cdd.
inline Oct traceless(const Oct& m) {
  const double tx = m.c[0] + m.c[5] + m.c[7], ty = m.c[3] + m.c[1] + m.c[8], tz = m.c[4] + m.c[6] + m.c[2];
  Oct o = m;
  o.c[0] -= 0.6 * tx; o.c[1] -= 0.6 * ty; o.c[2] -= 0.6 * tz;
  o.c[3] -= 0.2 * ty; o.c[4] -= 0.2 * tz; o.c[5] -= 0.2 * tx;
  o.c[6] -= 0.2 * tz; o.c[7] -= 0.2 * tx; o.c[8] -= 0.2 * ty;
  return o;
}
struct Multipole {
  double q = 0;
  Vec3 d{};
  Sym3 s{};
  Oct o{};
};
// Field Hessian H_abc = ∂_a ∂_b E_c (fully symmetric), in kOctIdx order.
using Hess = Oct;
// (H·v)_ab = Σ_c H_abc v_c.
inline Sym3 hdot(const Hess& h, const Vec3& v) {
  const double* c = h.c;
  return Sym3{c[0] * v.x + c[3] * v.y + c[4] * v.z, c[5] * v.x + c[1] * v.y + c[6] * v.z,
              c[7] * v.x + c[8] * v.y + c[2] * v.z, c[3] * v.x + c[5] * v.y + c[9] * v.z,
              c[4] * v.x + c[9] * v.y + c[7] * v.z, c[9] * v.x + c[6] * v.y + c[8] * v.z};
}
// Σ_ab H_abc s_a s_b.
inline Vec3 hss(const Hess& h, const Vec3& s) { return mul(hdot(h, s), s); }
// Field, gradient and potential of a multipole at r = target − centre:
//   E = A r − D/r³ − 3 S r/r⁵,  A = Q/r³ + 3 (D·r)/r⁵ + 15/2 (r·S·r)/r⁷,
//   ∂_d E_c = A δ − B r_c r_d + w_c r_d + w_d r_c − 3 S_cd/r⁵,
//   B = 3Q/r⁵ + 15 (D·r)/r⁷ + 105/2 (r·S·r)/r⁹,  w = 3 D/r⁵ + 15 S r/r⁷.
//   With the traceless octupole O (potential 5/2 O:rrr/r⁷), v = O:rr:
//   A += 35/2 O:rrr/r⁹, B += 315/2 O:rrr/r¹¹, w += 105/2 v/r⁹,
//   E −= 15/2 v/r⁷, ∂_d E_c −= 15 (O·r)_cd/r⁷.
// (kernels::add_multipole_field_grad, field_kernels.cpp, sums these over a batch.)

std::string num(double v) {
  std::ostringstream os;
  os.precision(3);
  os << v;
  return os.str();
}

// Per-evaluation geometry: centres, space-frame charge offsets, charges.
struct Geometry {
  std::size_t n = 0;
  std::vector<Vec3> x;                    // centres (unwrapped for near_far)
  std::vector<std::array<Vec3, 6>> off;   // R_d a_ik
  std::vector<std::array<double, 6>> kq;  // k_e q_ik
  std::vector<Vec3> ksum_dip;             // k_e Σ_k q_k off_k (permanent dipole × k_e)
  std::vector<double> kQ;                 // k_e Σ_k q_k
};

Geometry make_geometry(const GrainState& s, const ElectrostaticsModel& m,
                       const std::vector<Vec3>* centres = nullptr) {
  Geometry g;
  g.n = s.size();
  g.x = centres ? *centres : s.position_m;
  g.off.resize(g.n);
  g.kq.resize(g.n);
  g.ksum_dip.resize(g.n);
  g.kQ.resize(g.n);
  const long n = static_cast<long>(g.n);
#pragma omp parallel for schedule(static) if (g.n >= kParallelTargets)
  for (long li = 0; li < n; ++li) {
    const auto i = static_cast<std::size_t>(li);
    Vec3 d{};
    double q = 0;
    // Domains 2a and 2a + 1 lie on opposite body axes (+x −x +y −y +z −z):
    // rotate() is linear, so the second is the first negated, bit for bit.
    for (int a = 0; a < 3; ++a) {
      g.off[i][2 * a] = m.rd_m[i] * rotate(s.orientation[i], domain_axis_body(2 * a));
      g.off[i][2 * a + 1] = -g.off[i][2 * a];
    }
    for (int k = 0; k < 6; ++k) {
      g.kq[i][k] = kE * s.charges_C[i][k];
      d += g.kq[i][k] * g.off[i][k];
      q += g.kq[i][k];
    }
    g.ksum_dip[i] = d;
    g.kQ[i] = q;
  }
  return g;
}

bool any_charge(const GrainState& s) {
  for (const auto& q : s.charges_C)
    for (double v : q)
      if (v != 0.0) return true;
  return false;
}


// Sources seen by a target: a list of (source grain, source centre).
struct Source {
  std::uint32_t j;
  Vec3 c;
};

// A near-list entry j · 25 + (tx + 2) · 5 + (ty + 2) as the source it names:
// grain j at its centre shifted by the lattice vector (tx Lx, ty Ly).
inline Source near_entry(std::int64_t code, const Geometry& g, double lx, double ly) {
  const auto j = static_cast<std::uint32_t>(code / 25);
  const int tx = static_cast<int>((code % 25) / 5) - 2, ty = static_cast<int>(code % 5) - 2;
  return Source{j, g.x[j] + Vec3{tx * lx, ty * ly, 0.0}};
}

// Source j's six domain charges (k_e q, nonzero ones) at src.c + offsets,
// appended to a kernel batch.
inline void push_charges(kernels::ChargeBatch& cb, const std::array<double, 6>& kq,
                         const std::array<Vec3, 6>& off, const Vec3& centre) {
  for (int l = 0; l < 6; ++l) {
    if (kq[l] == 0.0) continue;
    const Vec3 c = centre + off[l];
    cb.push(c.x, c.y, c.z, kq[l]);
  }
}

// All sources of target i for the direct sum: each grain j at the nearest
// image plus the nine shifts; i's own copies, not i itself.
template <class Emit>
void for_all_sources(const Geometry& g, double lx, double ly, std::size_t i, Emit&& emit) {
  for (std::size_t j = 0; j < g.n; ++j) {
    const Vec3 base = g.x[i] + min_image(g.x[j] - g.x[i], lx, ly);
    for (int sx = -1; sx <= 1; ++sx)
      for (int sy = -1; sy <= 1; ++sy) {
        if (j == i && sx == 0 && sy == 0) continue;
        emit(Source{static_cast<std::uint32_t>(j), base + Vec3{sx * lx, sy * ly, 0.0}});
      }
  }
}

// m's quadrupole and octupole from the raw second and third moments.
inline void set_traceless(Multipole& m, Sym3 s, const Oct& o3) {
  const double tr3 = (s.xx + s.yy + s.zz) / 3.0;
  s.xx -= tr3; s.yy -= tr3; s.zz -= tr3;
  m.s = s;
  m.o = traceless(o3);
}

// Multipole (×k_e) of six domain charges kq at offsets off about the centre.
Multipole multipole_of(const std::array<double, 6>& kq, const std::array<Vec3, 6>& off) {
  Multipole m;
  Sym3 s{};
  Oct o3;
  for (int k = 0; k < 6; ++k) {
    const double q = kq[k];
    if (q == 0.0) continue;
    const Vec3& v = off[k];
    m.q += q;
    m.d += q * v;
    s.xx += q * v.x * v.x; s.yy += q * v.y * v.y; s.zz += q * v.z * v.z;
    s.xy += q * v.x * v.y; s.xz += q * v.x * v.z; s.yz += q * v.y * v.z;
    for (int c = 0; c < 10; ++c)
      o3.c[c] += q * comp(v, kOctIdx[c][0]) * comp(v, kOctIdx[c][1]) * comp(v, kOctIdx[c][2]);
  }
  set_traceless(m, s, o3);
  return m;
}

// Time derivative of multipole_of's moments (about the grain's centre held
// fixed) when each charge moves with u_k = v + ω × s_k: ḋ = Σ q u,
// Ṡ = tl Σ q (u s + s u), Ȯ = tl Σ q (u s s + s u s + s s u) (traceless
// projections are linear, so they commute with d/dt). The centre's own
// translation is in u: a monopole moving with v is a dipole rate Q v.
Multipole multipole_rate_of(const std::array<double, 6>& kq, const std::array<Vec3, 6>& off, const Vec3& v,
                            const Vec3& omega) {
  Multipole m;
  Sym3 s{};
  Oct o3;
  for (int k = 0; k < 6; ++k) {
    const double q = kq[k];
    if (q == 0.0) continue;
    const Vec3& p = off[k];
    const Vec3 u = v + cross(omega, p);
    m.d += q * u;
    s.xx += 2 * q * u.x * p.x; s.yy += 2 * q * u.y * p.y; s.zz += 2 * q * u.z * p.z;
    s.xy += q * (u.x * p.y + u.y * p.x); s.xz += q * (u.x * p.z + u.z * p.x); s.yz += q * (u.y * p.z + u.z * p.y);
    for (int c = 0; c < 10; ++c) {
      const int a = kOctIdx[c][0], b = kOctIdx[c][1], e = kOctIdx[c][2];
      o3.c[c] += q * (comp(u, a) * comp(p, b) * comp(p, e) + comp(p, a) * comp(u, b) * comp(p, e) +
                      comp(p, a) * comp(p, b) * comp(u, e));
    }
  }
  set_traceless(m, s, o3);
  return m;
}

// Charge multipoles of every grain (about its centre).
std::vector<Multipole> charge_multipoles(const Geometry& g) {
  std::vector<Multipole> mp(g.n);
  for (std::size_t i = 0; i < g.n; ++i) {
    mp[i] = multipole_of(g.kq[i], g.off[i]);
    // Net charge and dipole as the geometry sums them (same order, same bits).
    mp[i].q = g.kQ[i];
    mp[i].d = g.ksum_dip[i];
  }
  return mp;
}

// Multipole of m about a centre displaced by −δ from the grain (the source
// sits at δ from the new centre): q, d + q δ, S + traceless(d δᵀ + δ dᵀ + q δ δᵀ).
inline Multipole shifted(const Multipole& m, const Vec3& dl) {
  Multipole o;
  o.q = m.q;
  o.d = m.d + m.q * dl;
  Sym3 s{};
  s.xx = 2 * m.d.x * dl.x + m.q * dl.x * dl.x;
  s.yy = 2 * m.d.y * dl.y + m.q * dl.y * dl.y;
  s.zz = 2 * m.d.z * dl.z + m.q * dl.z * dl.z;
  s.xy = m.d.x * dl.y + m.d.y * dl.x + m.q * dl.x * dl.y;
  s.xz = m.d.x * dl.z + m.d.z * dl.x + m.q * dl.x * dl.z;
  s.yz = m.d.y * dl.z + m.d.z * dl.y + m.q * dl.y * dl.z;
  const double tr3 = (s.xx + s.yy + s.zz) / 3.0;
  s.xx -= tr3; s.yy -= tr3; s.zz -= tr3;
  s += m.s;
  o.s = s;
  // Third moment: O + tl(q δδδ + Σ₃ δδd + Σ₃ δS) (S traceless suffices: pure
  // traces project to zero).
  Oct t;
  for (int c = 0; c < 10; ++c) {
    const int a = kOctIdx[c][0], b = kOctIdx[c][1], k = kOctIdx[c][2];
    const double da = comp(dl, a), db = comp(dl, b), dk = comp(dl, k);
    t.c[c] = m.q * da * db * dk + da * db * comp(m.d, k) + da * comp(m.d, b) * dk + comp(m.d, a) * db * dk +
             da * comp(m.s, b, k) + db * comp(m.s, a, k) + dk * comp(m.s, a, b);
  }
  t = traceless(t);
  for (int c = 0; c < 10; ++c) o.o.c[c] = m.o.c[c] + t.c[c];
  return o;
}
inline void add_to(Multipole& a, const Multipole& b) {
  a.q += b.q;
  a.d += b.d;
  a.s += b.s;
  for (int c = 0; c < 10; ++c) a.o.c[c] += b.o.c[c];
}
inline Multipole minus(const Multipole& a, const Multipole& b) {
  Multipole o;
  o.q = a.q - b.q;
  o.d = a.d - b.d;
  o.s = Sym3{a.s.xx - b.s.xx, a.s.yy - b.s.yy, a.s.zz - b.s.zz,
             a.s.xy - b.s.xy, a.s.xz - b.s.xz, a.s.yz - b.s.yz};
  for (int c = 0; c < 10; ++c) o.o.c[c] = a.o.c[c] - b.o.c[c];
  return o;
}

// A multipole as the kernels take it: q, d, s (xx yy zz xy xz yz), o.
inline std::array<double, 20> moments(const Multipole& m) {
  return {m.q,      m.d.x,    m.d.y,    m.d.z,    m.s.xx,   m.s.yy,   m.s.zz,
          m.s.xy,   m.s.xz,   m.s.yz,   m.o.c[0], m.o.c[1], m.o.c[2], m.o.c[3],
          m.o.c[4], m.o.c[5], m.o.c[6], m.o.c[7], m.o.c[8], m.o.c[9]};
}
// Appends m at r (target − centre, or the centre itself for GrainSources).
inline void push(kernels::MultipoleBatch& b, const Vec3& r, const Multipole& m) {
  const double rv[3] = {r.x, r.y, r.z};
  b.push(rv, moments(m).data());
}

// A cell grid over the (wrapped) grain centres at a refresh. Each cell keeps
// its grains sorted by x and, separately, by y, with prefix sums of their
// multipoles about the cell centre, so that the part of a cell on either
// side of the seam of a target's 3×3 window (x_i ± L/2 in the wrapped frame)
// is one multipole too.
struct CellGrid {
  int nx = 1, ny = 1, nz = 1;
  double hx = 0, hy = 0, hz = 0, z0 = 0;
  std::vector<Vec3> centre;            // per cell
  std::vector<double> radius;          // largest |δ| of its grains
  std::vector<double> dmin_x, dmax_x, dmin_y, dmax_y;
  std::vector<std::uint32_t> start;    // per cell, into the orders (n_cells + 1)
  std::vector<std::uint32_t> by_x, by_y;  // grain indices
  std::vector<double> dx_sorted, dy_sorted;  // δ.x along by_x, δ.y along by_y
};

// Grid of (nfx/div) × (nfy/div) × (nfz/div) cells over the box (x, y) and
// the centres' z range [z0, z0 + nfz·hzf); the index is computed on the fine
// grid (div = 1) and divided, so that coarse cells are exact unions of fine
// ones.
CellGrid make_cell_grid(const std::vector<Vec3>& x, double lx, double ly, int nfx, int nfy, int nfz,
                        double z0, double hzf, int div) {
  CellGrid cg;
  const std::size_t n = x.size();
  const double hfx = lx / nfx, hfy = ly / nfy;
  cg.nx = nfx / div;
  cg.ny = nfy / div;
  cg.nz = nfz / div;
  cg.hx = hfx * div;
  cg.hy = hfy * div;
  cg.hz = hzf * div;
  cg.z0 = z0;
  const double zlo = z0;
  const std::size_t nc = static_cast<std::size_t>(cg.nx) * static_cast<std::size_t>(cg.ny) * static_cast<std::size_t>(cg.nz);
  std::vector<std::uint32_t> cell(n);
  std::vector<Vec3> w(n);
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 v = x[i];
    v.x -= lx * std::floor(v.x / lx);
    v.y -= ly * std::floor(v.y / ly);
    w[i] = v;
    const int cx = std::clamp(static_cast<int>(std::floor(v.x / hfx)), 0, nfx - 1) / div;
    const int cy = std::clamp(static_cast<int>(std::floor(v.y / hfy)), 0, nfy - 1) / div;
    const int cz = std::clamp(static_cast<int>(std::floor((v.z - zlo) / hzf)), 0, nfz - 1) / div;
    cell[i] = static_cast<std::uint32_t>((cz * cg.ny + cy) * cg.nx + cx);
  }
  cg.centre.resize(nc);
  for (int cz = 0; cz < cg.nz; ++cz)
    for (int cy = 0; cy < cg.ny; ++cy)
      for (int cx = 0; cx < cg.nx; ++cx)
        cg.centre[static_cast<std::size_t>((cz * cg.ny + cy) * cg.nx + cx)] =
            Vec3{(cx + 0.5) * cg.hx, (cy + 0.5) * cg.hy, zlo + (cz + 0.5) * cg.hz};
  cg.by_x.resize(n);
  for (std::size_t i = 0; i < n; ++i) cg.by_x[i] = static_cast<std::uint32_t>(i);
  cg.by_y = cg.by_x;
  std::sort(cg.by_x.begin(), cg.by_x.end(), [&](std::uint32_t a, std::uint32_t b) {
    return cell[a] != cell[b] ? cell[a] < cell[b] : (w[a].x != w[b].x ? w[a].x < w[b].x : a < b);
  });
  std::sort(cg.by_y.begin(), cg.by_y.end(), [&](std::uint32_t a, std::uint32_t b) {
    return cell[a] != cell[b] ? cell[a] < cell[b] : (w[a].y != w[b].y ? w[a].y < w[b].y : a < b);
  });
  cg.start.assign(nc + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++cg.start[cell[i] + 1];
  for (std::size_t c = 0; c < nc; ++c) cg.start[c + 1] += cg.start[c];
  cg.radius.assign(nc, 0.0);
  cg.dmin_x.assign(nc, 0.0); cg.dmax_x.assign(nc, 0.0); cg.dmin_y.assign(nc, 0.0); cg.dmax_y.assign(nc, 0.0);
  cg.dx_sorted.resize(n);
  cg.dy_sorted.resize(n);
  for (std::size_t c = 0; c < nc; ++c) {
    for (std::uint32_t k = cg.start[c]; k < cg.start[c + 1]; ++k) {
      const Vec3 dl = w[cg.by_x[k]] - cg.centre[c];
      cg.dx_sorted[k] = dl.x;
      cg.radius[c] = std::max(cg.radius[c], norm(dl));
      cg.dy_sorted[k] = (w[cg.by_y[k]] - cg.centre[c]).y;
    }
    if (cg.start[c + 1] > cg.start[c]) {
      cg.dmin_x[c] = cg.dx_sorted[cg.start[c]];
      cg.dmax_x[c] = cg.dx_sorted[cg.start[c + 1] - 1];
      cg.dmin_y[c] = cg.dy_sorted[cg.start[c]];
      cg.dmax_y[c] = cg.dy_sorted[cg.start[c + 1] - 1];
    }
  }
  return cg;
}

// Multipoles of a grid's cells: prefix sums along both orders about the
// cell centres, and each cell's total.
struct CellMoments {
  std::vector<Multipole> px, py, total;
};
CellMoments cell_moments(const CellGrid& cg, const std::vector<Vec3>& w, const std::vector<Multipole>& mp) {
  const std::size_t n = w.size(), nc = cg.centre.size();
  CellMoments cm;
  cm.px.resize(n);
  cm.py.resize(n);
  cm.total.resize(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    Multipole ax{}, ay{};
    for (std::uint32_t k = cg.start[c]; k < cg.start[c + 1]; ++k) {
      cm.px[k] = ax;
      cm.py[k] = ay;
      const std::uint32_t jx = cg.by_x[k], jy = cg.by_y[k];
      add_to(ax, shifted(mp[jx], w[jx] - cg.centre[c]));
      add_to(ay, shifted(mp[jy], w[jy] - cg.centre[c]));
    }
    cm.total[c] = ax;
  }
  return cm;
}

// The far zone of every target on a two-level grid (`coarse` cells are unions
// of 2×2×2 `fine` ones). A cell is cut, if needed, into its parts on either
// side of the target's 3×3 window seam (x_i ± L/2 in the wrapped frame), each
// with one wrap of its grains' nearest images; a part's copy acts through its
// multipole (to octupole) when it is at least max(radius/θ, cutoff + radius)
// away. A coarse copy that fails for any part is taken fine cell by fine
// cell; a fine copy that fails, grain by grain with each grain's own nearest
// image exactly as in the direct sum, keeping the copies at least the cutoff
// away (the complement of the near list). Cells cut along both axes go grain
// by grain.
void far_pass_cells(const std::vector<CellGrid>& levels, const std::vector<Vec3>& x,
                    const std::vector<Multipole>& mp, bool dipoles_only, double lx, double ly, double cut,
                    double theta, std::vector<Vec3>& e, std::vector<Sym3>& gr, std::vector<double>* phi,
                    std::vector<Hess>& hess) {
  const std::size_t n = x.size();
  const double cut2 = cut * cut;
  std::vector<Vec3> w(n);
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 v = x[i];
    v.x -= lx * std::floor(v.x / lx);
    v.y -= ly * std::floor(v.y / ly);
    w[i] = v;
  }
  std::vector<CellMoments> cms;
  for (const CellGrid& lv : levels) cms.push_back(cell_moments(lv, w, mp));
  const int nlev = static_cast<int>(levels.size());
  e.assign(n, Vec3{});
  gr.assign(n, Sym3{});
  if (phi) phi->assign(n, 0.0);
  hess.assign(n, Hess{});
  struct Part {
    const std::uint32_t* order;
    std::uint32_t k0, k1;
    int mx, my;
    Multipole m;
  };
  // Parts of cell c of grid g seen from xi (returns false when cut along both axes).
  // Round to nearest, ties to even, as std::nearbyint in the default mode (|v| < 2^51).
  auto rnd = [](double v) { return static_cast<int>((v + 6755399441055744.0) - 6755399441055744.0); };
  auto parts_of = [&](const CellGrid& g, const CellMoments& cm, std::size_t c, const Vec3& oc, Part* out,
                      int& np) {
    const std::uint32_t k0 = g.start[c], k1 = g.start[c + 1];
    np = 0;
    const int nlx = rnd((oc.x + g.dmin_x[c]) / lx),
              nhx = rnd(((oc.x + g.dmax_x[c]) / lx)),
              nly = rnd(((oc.y + g.dmin_y[c]) / ly)),
              nhy = rnd(((oc.y + g.dmax_y[c]) / ly));
    if (nlx == nhx && nly == nhy) {
      out[np++] = Part{g.by_x.data(), k0, k1, nlx, nly, cm.total[c]};
    } else if (nly == nhy) {
      std::uint32_t k = k0;
      while (k < k1 && rnd(((oc.x + g.dx_sorted[k]) / lx)) == nlx) ++k;
      const Multipole left = k == k1 ? cm.total[c] : cm.px[k];
      if (k > k0) out[np++] = Part{g.by_x.data(), k0, k, nlx, nly, left};
      if (k1 > k) out[np++] = Part{g.by_x.data(), k, k1, nhx, nly, minus(cm.total[c], left)};
    } else if (nlx == nhx) {
      std::uint32_t k = k0;
      while (k < k1 && rnd(((oc.y + g.dy_sorted[k]) / ly)) == nly) ++k;
      const Multipole left = k == k1 ? cm.total[c] : cm.py[k];
      if (k > k0) out[np++] = Part{g.by_y.data(), k0, k, nlx, nly, left};
      if (k1 > k) out[np++] = Part{g.by_y.data(), k, k1, nlx, nhy, minus(cm.total[c], left)};
    } else {
      return false;
    }
    return true;
  };
  // The nearest image of every grain: each grain's own multipole, summed by
  // a SIMD kernel over all grains (at the default θ nearly every cell of the
  // nearest-image window would open anyway); only the eight other copies go
  // through the cell tree.
  kernels::GrainSources src;
  for (std::size_t j = 0; j < n; ++j) push(src, x[j], mp[j]);
  const long ln = static_cast<long>(n);
  // Each target's walk collects its interactions into two batches (full
  // multipoles, plain dipoles), then the SIMD kernels sum them.
#pragma omp parallel if (n >= kParallelTargets)
  {
  kernels::MultipoleBatch mb;
  kernels::DipoleBatch db;
#pragma omp for schedule(static)
  for (long li = 0; li < ln; ++li) {
    const auto i = static_cast<std::size_t>(li);
    const Vec3 xi = x[i];
    mb.clear();
    db.clear();
    // Grain j's copies (sx, sy) with bit (sx + 1) * 3 + (sy + 1) set in mask.
    auto grain_copies = [&](std::uint32_t j, unsigned mask) {
      const Vec3 d0 = min_image(x[j] - xi, lx, ly);
      for (int sx = -1; sx <= 1; ++sx)
        for (int sy = -1; sy <= 1; ++sy) {
          if (!(mask >> ((sx + 1) * 3 + (sy + 1)) & 1u)) continue;
          if (j == i && sx == 0 && sy == 0) continue;
          const Vec3 d = d0 + Vec3{sx * lx, sy * ly, 0.0};
          if (dot(d, d) < cut2) continue;
          if (dipoles_only) db.push(-d.x, -d.y, -d.z, mp[j].d.x, mp[j].d.y, mp[j].d.z);
          else push(mb, -1.0 * d, mp[j]);
        }
    };
    auto rmin2 = [&](double rad) {
      const double r = std::max(rad / theta, cut + rad * (1.0 + 1e-12) + 1e-12 * cut);
      return r * r;
    };
    // Cell c of level l, the grain copies in mask: a copy acts through the
    // cell's parts when all pass the opening test; otherwise the children
    // (the next level) take it, and on the finest level each part that
    // fails goes grain by grain.
    auto visit = [&](auto&& self, int l, std::size_t c, unsigned mask) -> void {
      const CellGrid& lv = levels[static_cast<std::size_t>(l)];
      if (lv.start[c + 1] == lv.start[c]) return;
      const bool finest = l + 1 == nlev;
      const Vec3 oc = min_image(lv.centre[c] - xi, lx, ly);
      Part pt[2];
      int np = 0;
      const bool whole = parts_of(lv, cms[static_cast<std::size_t>(l)], c, oc, pt, np);
      unsigned open = 0;
      if (!whole) {
        open = mask;
      } else {
        const double r2min = rmin2(lv.radius[c]);
        if (finest) {
          for (int a = 0; a < np; ++a) {
            unsigned rest = 0;
            for (int sx = -1; sx <= 1; ++sx)
              for (int sy = -1; sy <= 1; ++sy) {
                const unsigned bit = 1u << ((sx + 1) * 3 + (sy + 1));
                if (!(mask & bit)) continue;
                const Vec3 rc = oc + Vec3{(sx - pt[a].mx) * lx, (sy - pt[a].my) * ly, 0.0};
                if (dot(rc, rc) >= r2min) push(mb, -1.0 * rc, pt[a].m);
                else rest |= bit;
              }
            if (rest)
              for (std::uint32_t k = pt[a].k0; k < pt[a].k1; ++k) grain_copies(pt[a].order[k], rest);
          }
          return;
        }
        for (int sx = -1; sx <= 1; ++sx)
          for (int sy = -1; sy <= 1; ++sy) {
            const unsigned bit = 1u << ((sx + 1) * 3 + (sy + 1));
            if (!(mask & bit)) continue;
            bool ok = true;
            Vec3 rc[2];
            for (int a = 0; a < np && ok; ++a) {
              rc[a] = oc + Vec3{(sx - pt[a].mx) * lx, (sy - pt[a].my) * ly, 0.0};
              ok = dot(rc[a], rc[a]) >= r2min;
            }
            if (ok)
              for (int a = 0; a < np; ++a) push(mb, -1.0 * rc[a], pt[a].m);
            else
              open |= bit;
          }
      }
      if (!open) return;
      if (finest) {
        for (std::uint32_t k = lv.start[c]; k < lv.start[c + 1]; ++k) grain_copies(lv.by_x[k], open);
        return;
      }
      const CellGrid& ch = levels[static_cast<std::size_t>(l) + 1];
      const std::size_t nxl = static_cast<std::size_t>(lv.nx), nyl = static_cast<std::size_t>(lv.ny);
      const int cx = static_cast<int>(c % nxl), cy = static_cast<int>((c / nxl) % nyl),
                cz = static_cast<int>(c / (nxl * nyl));
      for (int dz = 0; dz < 2; ++dz)
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx)
            self(self, l + 1,
                 static_cast<std::size_t>(((2 * cz + dz) * ch.ny + (2 * cy + dy)) * ch.nx + (2 * cx + dx)), open);
    };
    // Copy bit (sx + 1) · 3 + (sy + 1) = 4 is the grains' nearest image.
    for (std::size_t c = 0; c < levels[0].centre.size(); ++c) visit(visit, 0, c, 0x1FFu & ~(1u << 4));
    double o[20] = {};
    const double at[3] = {xi.x, xi.y, xi.z};
    kernels::add_nearest_images(at, src, i, lx, ly, cut2, dipoles_only, o);
    kernels::add_multipole_field_grad(mb, o);
    kernels::add_dipole_field_grad_hess(db, o);
    e[i] = Vec3{o[0], o[1], o[2]};
    gr[i] = Sym3{o[3], o[4], o[5], o[6], o[7], o[8]};
    if (phi) (*phi)[i] = o[9];
    for (int c = 0; c < 10; ++c) hess[i].c[c] = o[10 + c];
  }
  }
}

// The cached far field (one grain's row of the far cache from the totals on:
// E, ∇E, φ⁰, H) acting on charges q_k (C) at offsets s_k from a centre that
// moved by dx since the refresh: Taylor about the cached centre, to the
// target's dipole (first order) or quadrupole (second order).
struct FarOnCharges {
  Vec3 f, t, e_at;  // force, torque, field at the centre
  double q = 0;     // net charge
  Vec3 d;           // dipole Σ q s
};
inline FarOnCharges far_on_charges(const double* row, const std::array<double, 6>& q,
                                   const std::array<Vec3, 6>& off, const Vec3& dx, bool quadrupole) {
  const Vec3 e{row[0], row[1], row[2]};
  const Sym3 gr{row[3], row[4], row[5], row[6], row[7], row[8]};
  FarOnCharges r;
  for (int k = 0; k < 6; ++k) {
    r.q += q[k];
    r.d += q[k] * off[k];
  }
  if (!quadrupole) {
    r.e_at = e + mul(gr, dx);
    r.f = r.q * r.e_at + mul(gr, r.d);
    r.t = cross(r.d, r.e_at);
    for (int k = 0; k < 6; ++k)
      if (q[k] != 0.0) r.t += q[k] * cross(off[k], mul(gr, off[k]));
    return r;
  }
  Hess h;
  for (int c = 0; c < 10; ++c) h.c[c] = row[10 + c];
  r.e_at = e + mul(gr, dx) + 0.5 * hss(h, dx);
  Sym3 g_at = gr;
  g_at += hdot(h, dx);
  r.f = r.q * r.e_at + mul(g_at, r.d);
  r.t = cross(r.d, r.e_at);
  for (int k = 0; k < 6; ++k)
    if (q[k] != 0.0) {
      const Vec3 hk = hss(h, off[k]);
      r.f += (0.5 * q[k]) * hk;
      r.t += q[k] * cross(off[k], mul(g_at, off[k]) + 0.5 * hk);
    }
  return r;
}

// −½ Σ_k q_k s_k·∇E⁰ s_k: the target quadrupole's share of ½ Σ_k q_k φ⁰(r_k)
// (g0: the cached ∇E⁰, xx yy zz xy xz yz).
inline double far_quadrupole_energy(const double* g0, const std::array<double, 6>& q,
                                    const std::array<Vec3, 6>& off) {
  const Sym3 gr{g0[0], g0[1], g0[2], g0[3], g0[4], g0[5]};
  double u = 0;
  for (int k = 0; k < 6; ++k)
    if (q[k] != 0.0) u -= 0.5 * q[k] * dot(off[k], mul(gr, off[k]));
  return u;
}


// Field and gradient at every target's centre: fill(i, batch) gathers the
// target's sources, sum(i, batch, out) runs the kernel (E, then ∇E).
template <class Batch, class Fill, class Sum>
void centre_fields(const Geometry& g, std::vector<Vec3>& e, std::vector<Sym3>& gr, Fill&& fill, Sum&& sum) {
  e.assign(g.n, Vec3{});
  gr.assign(g.n, Sym3{});
  const long ln = static_cast<long>(g.n);
#pragma omp parallel if (g.n >= kParallelTargets)
  {
    Batch b;
#pragma omp for schedule(static)
    for (long li = 0; li < ln; ++li) {
      const auto i = static_cast<std::size_t>(li);
      b.clear();
      fill(i, b);
      double o[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
      sum(i, b, o);
      e[i] = Vec3{o[0], o[1], o[2]};
      gr[i] = Sym3{o[3], o[4], o[5], o[6], o[7], o[8]};
    }
  }
}

// The chain of induction (centre fields) for one set of sources per target,
// given the dipole increments; `sources(i, emit)` enumerates them.
template <class Sources>
void centre_field_from_charges(const Geometry& g, Sources&& sources, std::vector<Vec3>& e,
                               std::vector<Sym3>& gr) {
  centre_fields<kernels::ChargeBatch>(
      g, e, gr,
      [&](std::size_t i, kernels::ChargeBatch& cb) {
        sources(i, [&](const Source& src) { push_charges(cb, g.kq[src.j], g.off[src.j], src.c); });
      },
      [&](std::size_t i, const kernels::ChargeBatch& cb, double* o) {
        const double at[3] = {g.x[i].x, g.x[i].y, g.x[i].z};
        kernels::add_charge_field_grad(at, cb, o);
      });
}

template <class Sources>
void centre_field_from_dipoles(const Geometry& g, const std::vector<Vec3>& p, Sources&& sources,
                               std::vector<Vec3>& e, std::vector<Sym3>& gr) {
  centre_fields<kernels::DipoleBatch>(
      g, e, gr,
      [&](std::size_t i, kernels::DipoleBatch& db) {
        sources(i, [&](const Source& src) {
          const Vec3 kp = kE * p[src.j], r = g.x[i] - src.c;
          db.push(r.x, r.y, r.z, kp.x, kp.y, kp.z);
        });
      },
      [&](std::size_t, const kernels::DipoleBatch& db, double* o) { kernels::add_dipole_field_grad(db, o); });
}

// Pass C: forces and torques on the permanent charges, and ½ Σ q φ_qq. The
// sources of a target are gathered into flat arrays first and the kernels are
// SIMD reductions (field_kernels.hpp).
template <class Sources>
void charge_forces(const Geometry& g, const std::vector<Vec3>& p, double eps2, Sources&& sources,
                   std::vector<Vec3>& f, std::vector<Vec3>& t, std::vector<double>& u) {
  f.assign(g.n, Vec3{});
  t.assign(g.n, Vec3{});
  u.assign(g.n, 0.0);
  const long ln = static_cast<long>(g.n);
#pragma omp parallel if (g.n >= kParallelTargets)
  {
    kernels::ChargeBatch cb;
    kernels::DipoleBatch db;
#pragma omp for schedule(static)
    for (long li = 0; li < ln; ++li) {
      const auto i = static_cast<std::size_t>(li);
      int active[6], na = 0;
      for (int k = 0; k < 6; ++k)
        if (g.kq[i][k] != 0.0) active[na++] = k;
      if (na == 0) continue;
      cb.clear();
      db.clear();
      sources(i, [&](const Source& src) {
        push_charges(cb, g.kq[src.j], g.off[src.j], src.c);
        const Vec3 kp = kE * p[src.j];
        if (kp.x != 0.0 || kp.y != 0.0 || kp.z != 0.0) db.push(src.c.x, src.c.y, src.c.z, kp.x, kp.y, kp.z);
      });
      Vec3 fi{}, ti{};
      double ui = 0;
      for (int a = 0; a < na; ++a) {
        const int k = active[a];
        const Vec3 atv = g.x[i] + g.off[i][k];
        const double at[3] = {atv.x, atv.y, atv.z};
        double o[4] = {0, 0, 0, 0};
        kernels::add_soft_charge_and_dipole_field(at, cb, eps2, db, o);
        const double q = g.kq[i][k] / kE;
        const Vec3 fk = q * Vec3{o[0], o[1], o[2]};
        fi += fk;
        ti += cross(g.off[i][k], fk);
        ui += 0.5 * q * o[3];
      }
      f[i] = fi;
      t[i] = ti;
      u[i] = ui;
    }
  }
}

// p'_0 = α E⁰, p'_{m+1} = α E_dip[p'_m]; returns the increments.
struct Induction {
  std::vector<std::vector<Vec3>> inc;  // p'_0 .. p'_n
  std::vector<Vec3> total;             // p = Σ p'_m
};

// Dipole forces: G⁰ p + Σ_b G_b (Σ_{a ≤ n−1−b} p'_a), added to f.
void add_dipole_forces(const std::vector<Sym3>& g0, const std::vector<std::vector<Sym3>>& gm,
                       const Induction& ind, std::vector<Vec3>& f) {
  const std::size_t n = f.size();
  const int nit = static_cast<int>(gm.size());
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 fi = mul(g0[i], ind.total[i]);
    for (int b = 0; b < nit; ++b) {
      Vec3 partial{};
      for (int a = 0; a <= nit - 1 - b; ++a) partial += ind.inc[static_cast<std::size_t>(a)][i];
      fi += mul(gm[static_cast<std::size_t>(b)][i], partial);
    }
    f[i] += fi;
  }
}

}  // namespace

// ---------------------------------------------------------------- model
ElectrostaticsModel make_electrostatics_model(const DemConfig& cfg, const GrainState& s,
                                              double radius_mean_m) {
  ElectrostaticsModel m;
  m.lx_m = cfg.box.lx_m;
  m.ly_m = cfg.box.ly_m;
  m.rd_m = domain_radii_m(s, cfg.charging, radius_mean_m);
  m.alpha.resize(s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
    m.alpha[i] = cfg.charging.chi_e * m.rd_m[i] * m.rd_m[i] * m.rd_m[i] / kE;
  m.softening_m = cfg.charging.softening_rel * radius_mean_m;
  m.dipole_iterations = cfg.charging.dipole_iterations;
  return m;
}

double rms_relative_error(std::span<const Vec3> f, std::span<const Vec3> f_ref) {
  double num2 = 0, den2 = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const Vec3 d = f[i] - f_ref[i];
    num2 += dot(d, d);
    den2 += dot(f_ref[i], f_ref[i]);
  }
  return den2 > 0 ? std::sqrt(num2 / den2) : 0.0;
}

namespace {

bool polarisable(const ElectrostaticsModel& m) {
  for (double a : m.alpha)
    if (a > 0) return true;
  return false;
}

// The induction chain over one source set: E⁰, G⁰ then n sweeps.
template <class Sources, class AddFarE0, class AddFarEm>
Induction induce(const Geometry& g, const ElectrostaticsModel& m, Sources&& sources,
                 std::vector<Vec3>& e0, std::vector<Sym3>& g0, std::vector<std::vector<Sym3>>& gm,
                 AddFarE0&& add_far_e0, AddFarEm&& add_far_em) {
  const std::size_t n = g.n;
  const int nit = m.dipole_iterations;
  centre_field_from_charges(g, sources, e0, g0);
  add_far_e0(e0, g0);
  Induction ind;
  ind.inc.assign(static_cast<std::size_t>(nit) + 1, std::vector<Vec3>(n));
  for (std::size_t i = 0; i < n; ++i) ind.inc[0][i] = m.alpha[i] * e0[i];
  gm.assign(static_cast<std::size_t>(nit), {});
  for (int b = 0; b < nit; ++b) {
    std::vector<Vec3> eb;
    centre_field_from_dipoles(g, ind.inc[static_cast<std::size_t>(b)], sources, eb,
                              gm[static_cast<std::size_t>(b)]);
    add_far_em(b, eb, gm[static_cast<std::size_t>(b)]);
    for (std::size_t i = 0; i < n; ++i) ind.inc[static_cast<std::size_t>(b) + 1][i] = m.alpha[i] * eb[i];
  }
  ind.total.assign(n, Vec3{});
  for (const auto& v : ind.inc)
    for (std::size_t i = 0; i < n; ++i) ind.total[i] += v[i];
  return ind;
}

}  // namespace

ElectrostaticsResult evaluate_direct(const GrainState& s, const ElectrostaticsModel& m) {
  const std::size_t n = s.size();
  ElectrostaticsResult r;
  r.force_N.assign(n, Vec3{});
  r.torque_Nm.assign(n, Vec3{});
  r.dipole_Cm.assign(n, Vec3{});
  r.field_V_m.assign(n, Vec3{});
  if (!any_charge(s)) return r;
  const Geometry g = make_geometry(s, m);
  const double lx = m.lx_m, ly = m.ly_m;
  auto all = [&](std::size_t i, auto&& emit) { for_all_sources(g, lx, ly, i, emit); };
  std::vector<Vec3> e0;
  std::vector<Sym3> g0;
  std::vector<std::vector<Sym3>> gm;
  Induction ind;
  const bool pol = polarisable(m);
  if (pol) {
    ind = induce(g, m, all, e0, g0, gm, [](auto&, auto&) {}, [](int, auto&, auto&) {});
  } else {
    ind.total.assign(n, Vec3{});
  }
  std::vector<double> u;
  charge_forces(g, ind.total, m.softening_m * m.softening_m, all, r.force_N, r.torque_Nm, u);
  double energy = 0;
  for (double v : u) energy += v;
  if (pol) {
    add_dipole_forces(g0, gm, ind, r.force_N);
    for (std::size_t i = 0; i < n; ++i) energy -= 0.5 * dot(ind.total[i], e0[i]);
    r.field_V_m = e0;
    r.dipole_Cm = ind.total;
  }
  r.energy_J = energy;
  return r;
}

// ---------------------------------------------------------------- term
struct ElectrostaticsTerm::Impl {
  ElectrostaticsModel model;
  ElectrostaticsOptions opt;
  ElectrostaticsMethod method = ElectrostaticsMethod::kDirect;
  double radius_mean = 0, dt = 0, max_disp = 0;
  std::uint64_t check_every = 1;
  ElectrostaticsState st;  // the exportable state (far cache, near list, counters)
  std::vector<Vec3> dipoles;
  double energy = 0;
  ElectrostaticsTerm::Timings timings;

  void update_far_for_charge_changes(const Geometry& g, const std::vector<Vec3>& u,
                                     const std::vector<char>& changed,
                                     const std::vector<std::array<double, 6>>& dkq);
  // Sources (grain, moments ×k_e about its present centre) added to every
  // far target's cache and held forces; permanent: charges (also E⁰, φ⁰),
  // else induced dipoles (the totals and the first induction stage).
  // points: per source, its point charges {k_e q, offset from the centre}
  // to take exactly instead of the moments (the charges changed by a
  // neutralisation: one or two domains).
  void add_far_sources(const std::vector<Vec3>& u, const Geometry& g,
                       const std::vector<std::pair<std::size_t, std::array<double, 20>>>& src, bool permanent,
                       const std::vector<std::vector<std::array<double, 4>>>* points = nullptr);
  // Far cache row: x, E⁰ and ∇E⁰ far, per induction stage E and ∇E far, then
  // the totals: E, ∇E, φ⁰ and the Hessian H (far_target_quadrupole).
  std::size_t stride() const { return 32 + 9 * static_cast<std::size_t>(model.dipole_iterations); }

  // Positions unwrapped relative to the refresh (near lists keep their images).
  std::vector<Vec3> unwrapped(const GrainState& s) const {
    std::vector<Vec3> u(s.size());
    const std::size_t w = stride();
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Vec3 ref{st.far[w * i], st.far[w * i + 1], st.far[w * i + 2]};
      u[i] = ref + min_image(s.position_m[i] - ref, model.lx_m, model.ly_m);
    }
    return u;
  }

  void refresh(const GrainState& s, std::uint64_t step);
  void build_near_list(const Geometry& g);
  // Forces from the near zone now + the far cache.
  // tau: seconds since the refresh (the far cache applied with its rate, far_rate).
  void evaluate_near_far(const GrainState& s, std::vector<Vec3>& f, std::vector<Vec3>& t, double tau = 0.0);
  // Far-cache rows [i0, i1) as applied tau after the refresh, cache + rate · τ
  // (far_rate): into scratch, or st.far itself when there is nothing to add.
  const double* far_rows_now(double tau, std::size_t i0, std::size_t i1, std::vector<double>& scratch) const {
    const std::size_t w = stride();
    if (tau == 0.0 || st.far_rate.size() != st.far.size()) return st.far.data() + w * i0;
    scratch.assign(st.far.begin() + static_cast<long>(w * i0), st.far.begin() + static_cast<long>(w * i1));
    for (std::size_t k = 0; k < scratch.size(); ++k) scratch[k] += tau * st.far_rate[w * i0 + k];
    return scratch.data();
  }
  double tau_at(std::uint64_t step) const {
    return st.far_rate.empty() || step < st.last_refresh_step ? 0.0
                                                                : static_cast<double>(step - st.last_refresh_step) * dt;
  }
  bool refresh_due(const GrainState& s, std::uint64_t step) const;
  // The forces, torques and energy applied at `step` from the held near
  // evaluations (extrapolated linearly from the last two when allowed).
  double applied(std::uint64_t step, std::size_t n, std::span<Vec3> f, std::span<Vec3> t, bool add) const;
  void check_and_adapt(const GrainState& s, std::uint64_t step, double t_s, double sum_abs_q);
  // A measurement is due at this refresh: by time, or by the change of the
  // bed's Σ|q| since the last one (error_check_charge_factor).
  bool check_due(std::uint64_t step, double sum_abs_q) const;
  // Held forces: the change of the charge–charge forces since the charges
  // they were made with (near_charge_updates).
  // far_only: only the far cache learns the changes (before a near
  // evaluation, which sees the new charges itself).
  void correct_for_charge_changes(const GrainState& s, bool far_only = false, double tau = 0.0);
  void follow_dipoles(const Geometry& g, const std::vector<std::pair<std::size_t, Vec3>>& dps);
  void hold_charges(const GrainState& s);
  // near_inner_rel: the inner pairs and the geometry of the near evaluation
  // just made, and the change of their forces since (charges and held
  // dipoles, electrostatics.hpp).
  bool inner_on() const { return opt.near_inner_rel > 0 && !st.inner_offset.empty(); }
  void hold_inner(const GrainState& s);
  double add_inner_change(const GrainState& s, std::span<Vec3> f, std::span<Vec3> t) const;
  struct InnerForces {
    Vec3 f{}, t{};
    double u = 0;
  };
  InnerForces inner_target(const Geometry& g, std::size_t i, const std::vector<Vec3>& p, kernels::ChargeBatch& cb,
                           kernels::DipoleBatch& db) const;
  // The evaluation's side of add_inner_change per target, with the charges
  // and dipoles it was made with (derived from the state: not checkpointed,
  // rebuilt in full after a resume, with the same result).
  struct InnerCache {
    std::vector<InnerForces> then;
    std::vector<std::array<double, 6>> q;
    std::vector<Vec3> p;
  };
  mutable InnerCache inner_cache;
};

ElectrostaticsTerm::ElectrostaticsTerm(const DemConfig& cfg, ElectrostaticsModel model,
                                       double radius_mean_m, double dt_s)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.model = std::move(model);
  m.opt = cfg.electrostatics;
  m.radius_mean = radius_mean_m;
  m.dt = dt_s;
  const std::size_t n = m.model.rd_m.size();
  m.method = m.opt.method;
  if (m.method == ElectrostaticsMethod::kAuto)
    m.method = static_cast<long>(n) <= m.opt.direct_max_grains ? ElectrostaticsMethod::kDirect
                                                                : ElectrostaticsMethod::kNearFar;
  m.check_every = static_cast<std::uint64_t>(
      std::max<long long>(1, std::llround(m.opt.error_check_interval_s / dt_s)));
  m.max_disp = m.opt.far_max_displacement_rel * radius_mean_m;
  m.st.method = static_cast<std::int64_t>(m.method);
  m.st.interval_steps = m.opt.far_interval_steps;
  m.st.near_cutoff_m = m.opt.near_cutoff_rel * 2.0 * radius_mean_m;
  m.st.next_check_step = m.check_every;  // reset at the first refresh (add_forces_at_step)
  m.st.near_interval_steps = std::min(m.opt.near_interval_steps, m.opt.far_interval_steps);
  m.dipoles.assign(n, Vec3{});
}

ElectrostaticsTerm::~ElectrostaticsTerm() = default;

// Near list: (j, image) with centre distance below the cutoff, in the order
// of the direct sum, images stored as total lattice shifts so that the list
// stays valid while grains cross cell faces; the far zone is its complement.
void ElectrostaticsTerm::Impl::build_near_list(const Geometry& g) {
  const std::size_t n = g.n;
  const double lx = model.lx_m, ly = model.ly_m, cut2 = st.near_cutoff_m * st.near_cutoff_m;
  st.near_offset.assign(n + 1, 0);
  st.near_source.clear();
  // With the cutoff below half a box length only the nearest image itself can
  // be near (every other copy is at least L/2 away in x or y): one test per
  // pair, the same expression and order as the general loop below.
  const bool nearest_only = st.near_cutoff_m < 0.5 * std::min(lx, ly);
  if (nearest_only) {
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        const Vec3 raw = g.x[j] - g.x[i];
        const Vec3 d = min_image(raw, lx, ly);
        const Vec3 r = d + Vec3{0 * lx, 0 * ly, 0.0};
        if (!(dot(r, r) < cut2)) continue;
        const int wx = static_cast<int>(std::lround((d.x - raw.x) / lx)),
                  wy = static_cast<int>(std::lround((d.y - raw.y) / ly));
        st.near_source.push_back(static_cast<std::int64_t>(j) * 25 + (wx + 2) * 5 + (wy + 2));
      }
      st.near_offset[i + 1] = static_cast<std::int64_t>(st.near_source.size());
    }
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const Vec3 raw = g.x[j] - g.x[i];
      const Vec3 d = min_image(raw, lx, ly);
      const int wx = static_cast<int>(std::lround((d.x - raw.x) / lx)),
                wy = static_cast<int>(std::lround((d.y - raw.y) / ly));
      for (int sx = -1; sx <= 1; ++sx)
        for (int sy = -1; sy <= 1; ++sy) {
          if (j == i && sx == 0 && sy == 0) continue;
          const Vec3 r = d + Vec3{sx * lx, sy * ly, 0.0};
          if (dot(r, r) < cut2)
            st.near_source.push_back(static_cast<std::int64_t>(j) * 25 + (wx + sx + 2) * 5 + (wy + sy + 2));
        }
    }
    st.near_offset[i + 1] = static_cast<std::int64_t>(st.near_source.size());
  }
}

void ElectrostaticsTerm::Impl::refresh(const GrainState& s, std::uint64_t step) {
  const std::size_t n = s.size(), w = stride();
  const double lx = model.lx_m, ly = model.ly_m;
  const int nit = model.dipole_iterations;
  const Geometry g = make_geometry(s, model);
  build_near_list(g);
  auto near = [&](std::size_t i, auto&& emit) {
    for (auto e = st.near_offset[i]; e < st.near_offset[i + 1]; ++e) {
      emit(near_entry(st.near_source[static_cast<std::size_t>(e)], g, lx, ly));
    }
  };
  // The full chain at the refresh, split into near (exact sources) and far
  // (per-grain multipoles: charges to quadrupole, induced dipoles exact)
  // parts; the far parts are cached.
  st.far.assign(w * n, 0.0);
  auto put3 = [&](std::size_t i, std::size_t o, const Vec3& v) {
    st.far[w * i + o] = v.x; st.far[w * i + o + 1] = v.y; st.far[w * i + o + 2] = v.z;
  };
  auto put6 = [&](std::size_t i, std::size_t o, const Sym3& v) {
    double* p = &st.far[w * i + o];
    p[0] = v.xx; p[1] = v.yy; p[2] = v.zz; p[3] = v.xy; p[4] = v.xz; p[5] = v.yz;
  };
  for (std::size_t i = 0; i < n; ++i) put3(i, 0, g.x[i]);
  const std::vector<Multipole> mp = charge_multipoles(g);
  std::vector<Vec3> e0_far, etot_far;
  std::vector<Sym3> g0_far, gtot_far;
  std::vector<double> phi_far;
  // Cell hierarchy: kLevels levels, each cell 2×2×2 of the next; the finest
  // cells about far_cell_rel · D̄ (or larger, to fit the box).
  constexpr int kLevels = 3;
  const double h = opt.far_cell_rel * 2.0 * radius_mean;
  double zlo = g.x.empty() ? 0.0 : g.x[0].z, zhi = zlo;
  for (const Vec3& v : g.x) { zlo = std::min(zlo, v.z); zhi = std::max(zhi, v.z); }
  const int span = 1 << (kLevels - 1);
  const int ncx = std::max(1, static_cast<int>(std::floor(lx / (span * h)))),
            ncy = std::max(1, static_cast<int>(std::floor(ly / (span * h)))),
            ncz = std::max(1, static_cast<int>(std::ceil((zhi - zlo) / (span * h))));
  const double hzf = std::max((zhi - zlo) * (1.0 + 1e-12) / (span * ncz), 1e-300);
  std::vector<CellGrid> levels;
  for (int l = 0; l < kLevels; ++l)
    levels.push_back(make_cell_grid(g.x, lx, ly, span * ncx, span * ncy, span * ncz, zlo, hzf, span >> l));
  const double cut = st.near_cutoff_m, theta = opt.far_theta;
  std::vector<Hess> htot_far, hf;
  far_pass_cells(levels, g.x, mp, false, lx, ly, cut, theta, e0_far, g0_far, &phi_far, htot_far);
  etot_far = e0_far;
  gtot_far = g0_far;
  for (std::size_t i = 0; i < n; ++i) {
    put3(i, 3, e0_far[i]);
    put6(i, 6, g0_far[i]);
  }
  if (polarisable(model)) {
    std::vector<Vec3> e0n;
    std::vector<Sym3> g0n;
    centre_field_from_charges(g, near, e0n, g0n);
    std::vector<Vec3> inc(n), ef;
    std::vector<Sym3> gf;
    for (std::size_t i = 0; i < n; ++i) inc[i] = model.alpha[i] * (e0n[i] + e0_far[i]);
    // Far field of the total dipole p = Σ_b p'_b: the sweeps' far fields
    // plus that of the last increment (the secondary increments are not
    // small: touching neighbours make αT ~ 0.1–0.3, and leaving their far
    // fields out measured 2e-2 against the direct sum).
    for (int b = 0; b <= nit; ++b) {
      const auto ub = static_cast<std::size_t>(b);
      {
        std::vector<Multipole> dp(n);
        for (std::size_t i = 0; i < n; ++i) dp[i].d = kE * inc[i];
        // The secondary increments are smaller (αT ~ 0.1–0.3): a wider opening;
        // the primary dipoles' opening is an option (far_dipole_theta_rel).
        const double th = std::min(1.0, (b == 0 ? opt.far_dipole_theta_rel : 2.0) * theta);
        far_pass_cells(levels, g.x, dp, true, lx, ly, cut, th, ef, gf, nullptr, hf);
      }
      for (std::size_t i = 0; i < n; ++i) {
        etot_far[i] += ef[i];
        gtot_far[i] += gf[i];
        for (int c = 0; c < 10; ++c) htot_far[i].c[c] += hf[i].c[c];
      }
      if (b == nit) break;
      std::vector<Vec3> en;
      std::vector<Sym3> gn;
      centre_field_from_dipoles(g, inc, near, en, gn);
      for (std::size_t i = 0; i < n; ++i) {
        put3(i, 12 + 9 * ub, ef[i]);
        put6(i, 15 + 9 * ub, gf[i]);
        inc[i] = model.alpha[i] * (en[i] + ef[i]);
      }
    }
  }
  const std::size_t o = 12 + 9 * static_cast<std::size_t>(nit);
  for (std::size_t i = 0; i < n; ++i) {
    put3(i, o, etot_far[i]);
    put6(i, o + 3, gtot_far[i]);
    st.far[w * i + o + 9] = phi_far[i];
    for (std::size_t c = 0; c < 10; ++c) st.far[w * i + o + 10 + c] = htot_far[i].c[c];
  }
  st.far_rate.clear();
  if (opt.far_rate) {
    // The same far pass over the charges' moment rates (v and ω of the
    // state: velocity Verlet's half-step values, O(dt) off) gives ∂/∂t of
    // E⁰, ∇E⁰, φ⁰ and H far at the fixed centres; the targets' own motion is
    // the Taylor step. The dipoles' far fields keep no rate.
    std::vector<Multipole> mr(n);
    for (std::size_t i = 0; i < n; ++i)
      mr[i] = multipole_rate_of(g.kq[i], g.off[i], s.velocity_m_s[i], s.angular_velocity_rad_s[i]);
    std::vector<Vec3> er;
    std::vector<Sym3> gr;
    std::vector<double> phr;
    std::vector<Hess> hr;
    far_pass_cells(levels, g.x, mr, false, lx, ly, cut, std::min(1.0, opt.far_rate_theta_rel * theta), er, gr,
                   &phr, hr);
    st.far_rate.assign(w * n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      double* r = &st.far_rate[w * i];
      const double e3[3] = {er[i].x, er[i].y, er[i].z};
      const double g6[6] = {gr[i].xx, gr[i].yy, gr[i].zz, gr[i].xy, gr[i].xz, gr[i].yz};
      for (std::size_t k = 0; k < 3; ++k) r[3 + k] = r[o + k] = e3[k];
      for (std::size_t k = 0; k < 6; ++k) r[6 + k] = r[o + 3 + k] = g6[k];
      r[o + 9] = phr[i];
      for (std::size_t c = 0; c < 10; ++c) r[o + 10 + c] = hr[i].c[c];
    }
  }
  st.cache_valid = 1;
  st.last_refresh_step = step;
  ++st.refreshes;
}

void ElectrostaticsTerm::Impl::evaluate_near_far(const GrainState& s, std::vector<Vec3>& f,
                                                 std::vector<Vec3>& t, double tau) {
  const std::size_t n = s.size(), w = stride();
  // The far cache as applied now (with its rate).
  std::vector<double> far_now;
  const double* F = far_rows_now(tau, 0, n, far_now);
  const int nit = model.dipole_iterations;
  const double lx = model.lx_m, ly = model.ly_m;
  const std::vector<Vec3> u = unwrapped(s);
  const Geometry g = make_geometry(s, model, &u);
  auto near = [&](std::size_t i, auto&& emit) {
    for (auto e = st.near_offset[i]; e < st.near_offset[i + 1]; ++e) {
      emit(near_entry(st.near_source[static_cast<std::size_t>(e)], g, lx, ly));
    }
  };
  auto get3 = [&](std::size_t i, std::size_t o) {
    return Vec3{F[w * i + o], F[w * i + o + 1], F[w * i + o + 2]};
  };
  auto get6 = [&](std::size_t i, std::size_t o) {
    const double* p = &F[w * i + o];
    return Sym3{p[0], p[1], p[2], p[3], p[4], p[5]};
  };
  std::vector<Vec3> dx(n);
  for (std::size_t i = 0; i < n; ++i) dx[i] = u[i] - get3(i, 0);
  std::vector<Vec3> e0;
  std::vector<Sym3> g0;
  std::vector<std::vector<Sym3>> gm;
  Induction ind;
  const bool pol = polarisable(model);
  if (pol) {
    ind = induce(
        g, model, near, e0, g0, gm,
        [&](std::vector<Vec3>& e, std::vector<Sym3>& gr) {
          for (std::size_t i = 0; i < n; ++i) {
            const Sym3 gf = get6(i, 6);
            e[i] += get3(i, 3) + mul(gf, dx[i]);
            gr[i] += gf;
          }
        },
        [&](int b, std::vector<Vec3>& e, std::vector<Sym3>& gr) {
          const auto ub = static_cast<std::size_t>(b);
          for (std::size_t i = 0; i < n; ++i) {
            const Sym3 gf = get6(i, 15 + 9 * ub);
            e[i] += get3(i, 12 + 9 * ub) + mul(gf, dx[i]);
            gr[i] += gf;
          }
        });
  } else {
    ind.total.assign(n, Vec3{});
  }
  std::vector<double> uq;
  charge_forces(g, ind.total, model.softening_m * model.softening_m, near, f, t, uq);
  double en = 0;
  const std::size_t o = 12 + 9 * static_cast<std::size_t>(nit);
  for (std::size_t i = 0; i < n; ++i) {
    // Far zone on the target's charges (Taylor about the cached centre).
    std::array<double, 6> qi;
    for (int k = 0; k < 6; ++k) qi[k] = g.kq[i][k] / kE;
    const FarOnCharges fc = far_on_charges(&F[w * i + o], qi, g.off[i], dx[i], opt.far_target_quadrupole);
    f[i] += fc.f;
    t[i] += fc.t;
    // ½ Σ_k q φ_far(r_k) ≈ ½ (Q (φ − E⁰_far·Δx) − d·E⁰_far [− ½ Σ_k q s_k·∇E⁰_far s_k]).
    const Vec3 e0f = get3(i, 3);
    double uf = fc.q * (F[w * i + o + 9] - dot(e0f, dx[i])) - dot(fc.d, e0f);
    if (opt.far_target_quadrupole) uf += far_quadrupole_energy(&F[w * i + 6], qi, g.off[i]);
    en += uq[i] + 0.5 * uf;
  }
  if (pol) {
    add_dipole_forces(g0, gm, ind, f);
    for (std::size_t i = 0; i < n; ++i) en -= 0.5 * dot(ind.total[i], e0[i]);
    st.near_fields.resize(9 * n);
    for (std::size_t i = 0; i < n; ++i) {
      Sym3 gt = g0[i];
      for (const auto& gb : gm) gt += gb[i];
      const double v[9] = {e0[i].x, e0[i].y, e0[i].z, gt.xx, gt.yy, gt.zz, gt.xy, gt.xz, gt.yz};
      std::copy(v, v + 9, st.near_fields.begin() + static_cast<long>(9 * i));
    }
  } else {
    st.near_fields.clear();
  }
  dipoles = ind.total;
  energy = en;
}

double ElectrostaticsTerm::Impl::applied(std::uint64_t step, std::size_t n, std::span<Vec3> f,
                                        std::span<Vec3> t, bool add) const {
  const double* h = st.held.data();
  // held + a · slope per grain (the held forces' rate, or the difference of
  // the last two evaluations), or the held forces alone (slope null).
  auto apply = [&](double a, auto&& slope, bool sloped) {
    double v[6];
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t k = 0; k < 6; ++k) v[k] = sloped ? h[6 * i + k] + a * slope(6 * i + k) : h[6 * i + k];
      const Vec3 fi{v[0], v[1], v[2]}, ti{v[3], v[4], v[5]};
      if (add) { f[i] += fi; t[i] += ti; } else { f[i] = fi; t[i] = ti; }
    }
  };
  if (!st.held_rate.empty() && step >= st.last_near_step) {
    const double a = static_cast<double>(step - st.last_near_step);
    apply(a, [&](std::size_t c) { return st.held_rate[c]; }, true);
    return st.held_energy_J + a * st.held_rate_energy_J;
  }
  const bool ex = opt.near_extrapolate && st.prev_valid && step > st.last_near_step &&
                  st.last_near_step > st.prev_near_step;
  if (!ex) {
    apply(0.0, [](std::size_t) { return 0.0; }, false);
    return st.held_energy_J;
  }
  const double a = static_cast<double>(step - st.last_near_step) /
                   static_cast<double>(st.last_near_step - st.prev_near_step);
  apply(a, [&](std::size_t c) { return st.held[c] - st.held_prev[c]; }, true);
  return st.held_energy_J + a * (st.held_energy_J - st.held_prev_energy_J);
}

bool ElectrostaticsTerm::Impl::refresh_due(const GrainState& s, std::uint64_t step) const {
  if (!st.cache_valid) return true;
  if (step < st.last_refresh_step) return true;
  if (step - st.last_refresh_step >= static_cast<std::uint64_t>(st.interval_steps)) return true;
  const std::size_t w = stride();
  const double lim2 = max_disp * max_disp;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3 ref{st.far[w * i], st.far[w * i + 1], st.far[w * i + 2]};
    const Vec3 d = min_image(s.position_m[i] - ref, model.lx_m, model.ly_m);
    if (dot(d, d) > lim2) return true;
  }
  return false;
}

namespace {
double sum_abs_charge(const GrainState& s) {
  double a = 0;
  for (const auto& q : s.charges_C)
    for (double v : q) a += std::abs(v);
  return a;
}
}  // namespace

bool ElectrostaticsTerm::Impl::check_due(std::uint64_t step, double sum_abs_q) const {
  if (step >= st.next_check_step) return true;
  const double c = opt.error_check_charge_factor;
  if (c <= 0 || st.checks.empty()) return false;
  const double last = st.checks[st.checks.size() - kCheckColumns + kCheckSumAbsCharge];
  if (!(last > 0)) return sum_abs_q > 0;
  const double r = sum_abs_q / last;
  return r >= 1 + c || r * (1 + c) <= 1;
}

Intervals adapt_intervals_apart(Intervals now, double before_fresh_near, double before_held, double after,
                                double tol, double far_widen_rel, std::int64_t max_far_steps,
                                std::int64_t max_near_steps) {
  Intervals next = now;
  if (std::max(before_fresh_near, before_held) > tol) {
    // The held forces carry the stale far cache too: their error is read
    // as far² + near², the near part (linear in the near interval)
    // halving with it. When halving the near interval alone would bring
    // them back within 0.9 of the tolerance, the far interval stays:
    // halving it buys little (with its rate the stale cache's error grows
    // slower than its age: 2.6e-3 at 64 steps, 3.4e-3 at 128 on the
    // saturated bed) and, once halved, it did not widen again
    // (docs/charging.md, "Halving the far interval only when it helps").
    const double near_part2 = std::max(0.0, before_held * before_held - before_fresh_near * before_fresh_near);
    const bool near_alone = before_held > tol &&
                            before_fresh_near * before_fresh_near + 0.25 * near_part2 <= 0.81 * tol * tol &&
                            before_fresh_near <= 0.9 * tol;
    if (before_fresh_near > 0.5 * tol && !near_alone) next.far_steps = std::max<std::int64_t>(1, now.far_steps / 2);
    if (before_held > tol) next.near_steps = std::max<std::int64_t>(1, now.near_steps / 2);
  } else {
    if (before_fresh_near < far_widen_rel * tol && after < 0.5 * tol)
      next.far_steps = std::min<std::int64_t>(max_far_steps, 2 * now.far_steps);
    if (before_held < 0.5 * tol && after < 0.5 * tol)
      next.near_steps = std::min(max_near_steps, 2 * now.near_steps);
  }
  next.near_steps = std::min(next.near_steps, next.far_steps);
  return next;
}

void ElectrostaticsTerm::Impl::check_and_adapt(const GrainState& s, std::uint64_t step, double t_s,
                                               double sum_abs_q) {
  // Called at a due refresh: the stale cache gives the worst error of the
  // interval, the fresh one the error of the near/far split itself.
  const ElectrostaticsResult ref = evaluate_direct(s, model);
  std::vector<Vec3> f, t;
  // Two stale errors: the near zone evaluated now over the stale far cache,
  // and the held forces (near zone as old as its interval, extrapolated).
  // Both as the run would apply them at this step without the refresh: with
  // the charges changed since the last evaluation already followed.
  if (st.near_valid && opt.near_charge_updates) correct_for_charge_changes(s, false, tau_at(step));
  double before_fresh_near = 0, before_held = 0;
  if (st.near_valid) {
    std::vector<Vec3> held(s.size()), held_t(s.size());
    applied(step, s.size(), held, held_t, false);
    add_inner_change(s, held, held_t);
    before_held = rms_relative_error(held, ref.force_N);
  }
  if (st.cache_valid) {
    evaluate_near_far(s, f, t, tau_at(step));
    before_fresh_near = rms_relative_error(f, ref.force_N);
  }
  const double before = std::max(before_fresh_near, before_held);
  refresh(s, step);
  evaluate_near_far(s, f, t);
  const double after = rms_relative_error(f, ref.force_N);
  st.error_before_refresh = before;
  st.error_after_refresh = after;
  st.error_max = std::max({st.error_max, before, after});
  ++st.error_checks;
  const double tol = opt.tolerance;
  if (after > tol) {
    // The split itself is too coarse: widen the near zone, refresh again.
    const double cap = 0.5 * std::min(model.lx_m, model.ly_m) * 3.0;
    if (st.near_cutoff_m * 1.5 > cap)
      throw RuntimeError("electrostatics.tolerance = " + num(tol) +
                         " cannot be met: the near_far force error right after a refresh is " +
                         num(after) + " with a near zone of " + num(st.near_cutoff_m) +
                         " m; raise electrostatics.tolerance or use electrostatics.method = direct");
    st.near_cutoff_m *= 1.5;
    refresh(s, step);
  } else if (opt.adapt_intervals_apart) {
    // Each interval by its own error (adapt_intervals_apart, electrostatics.hpp).
    const std::int64_t near_cap =
        std::min<std::int64_t>(opt.max_far_interval_steps, 2 * std::max<std::int64_t>(1, opt.near_interval_steps));
    const Intervals next = adapt_intervals_apart({st.interval_steps, st.near_interval_steps}, before_fresh_near,
                                                 before_held, after, tol, opt.far_widen_rel,
                                                 opt.max_far_interval_steps, near_cap);
    st.interval_steps = next.far_steps;
    st.near_interval_steps = next.near_steps;
  } else if (before > tol) {
    st.interval_steps = std::max<std::int64_t>(1, st.interval_steps / 2);
    st.near_interval_steps = std::max<std::int64_t>(1, st.near_interval_steps / 2);
  } else if (before < 0.5 * tol && after < 0.5 * tol) {
    st.interval_steps = std::min<std::int64_t>(opt.max_far_interval_steps, 2 * st.interval_steps);
    st.near_interval_steps = std::min<std::int64_t>(
        std::min<std::int64_t>(st.interval_steps, 2 * std::max<std::int64_t>(1, opt.near_interval_steps)),
        2 * st.near_interval_steps);
  }
  // While tightened, the next measurement comes error_check_refreshes_when_
  // tightened far intervals later, doubling with every measurement that
  // leaves the intervals as they were (up to error_check_interval_s): soon
  // after a change, rarely once the intervals have settled.
  const bool tightened = st.interval_steps < opt.far_interval_steps ||
                         st.near_interval_steps < std::min(opt.near_interval_steps, opt.far_interval_steps);
  std::uint64_t spacing = check_every;
  if (tightened) {
    int same = 0;
    for (std::size_t r = st.checks.size() / kCheckColumns; r-- > 0 && same < 40;) {
      const double* row = &st.checks[r * kCheckColumns];
      if (row[kCheckFarInterval] != static_cast<double>(st.interval_steps) ||
          row[kCheckNearInterval] != static_cast<double>(st.near_interval_steps))
        break;
      ++same;
    }
    const double sp = static_cast<double>(opt.error_check_refreshes_when_tightened) *
                      static_cast<double>(st.interval_steps) * std::ldexp(1.0, same);
    spacing = sp < static_cast<double>(check_every) ? static_cast<std::uint64_t>(sp) : check_every;
  }
  st.next_check_step = step + spacing;
  st.checks.insert(st.checks.end(),
                   {static_cast<double>(step), t_s, before, after, before_fresh_near, before_held, static_cast<double>(st.interval_steps),
                    static_cast<double>(st.near_interval_steps), st.near_cutoff_m, sum_abs_q});
}

void ElectrostaticsTerm::add_forces(const GrainState& state, double t_s, std::span<Vec3> force_N,
                                    std::span<Vec3> torque_Nm) {
  (void)t_s;
  Impl& m = *impl_;
  if (!any_charge(state)) {
    m.dipoles.assign(state.size(), Vec3{});
    m.energy = 0;
    return;
  }
  if (m.method == ElectrostaticsMethod::kDirect) {
    const ElectrostaticsResult r = evaluate_direct(state, m.model);
    for (std::size_t i = 0; i < state.size(); ++i) {
      force_N[i] += r.force_N[i];
      torque_Nm[i] += r.torque_Nm[i];
    }
    m.dipoles = r.dipole_Cm;
    m.energy = r.energy_J;
    return;
  }
  m.refresh(state, m.st.last_refresh_step);
  std::vector<Vec3> f, t;
  m.evaluate_near_far(state, f, t);
  for (std::size_t i = 0; i < state.size(); ++i) {
    force_N[i] += f[i];
    torque_Nm[i] += t[i];
  }
}

void ElectrostaticsTerm::add_forces_at_step(const GrainState& state, std::uint64_t step, double t_s,
                                            std::span<Vec3> force_N, std::span<Vec3> torque_Nm) {
  Impl& m = *impl_;
  if (m.method == ElectrostaticsMethod::kDirect || !any_charge(state)) {
    add_forces(state, t_s, force_N, torque_Nm);
    return;
  }
  // Purity: a second call at the same step finds the refresh and the near
  // evaluation done and adds the same held forces; adaptation only changes
  // later decisions.
  // The first measurement one initial far interval (or one check interval,
  // if sooner) after the term's first refresh, wherever the run starts
  // charging: so that "before" has a stale cache to measure and a run
  // shorter than a check interval still measures.
  if (!m.st.cache_valid && m.st.refreshes == 0)
    m.st.next_check_step = step + std::min<std::uint64_t>(
        m.check_every, static_cast<std::uint64_t>(std::max(1, m.opt.far_interval_steps)));
  const bool far_due = m.refresh_due(state, step);
  const bool near_due = far_due || !m.st.near_valid || step < m.st.last_near_step ||
                        step - m.st.last_near_step >= static_cast<std::uint64_t>(m.st.near_interval_steps);
  double t0 = omp_get_wtime();
  auto lap = [&t0](double& acc) {
    const double t1 = omp_get_wtime();
    acc += t1 - t0;
    t0 = t1;
  };
  if (far_due) {
    const double sq = sum_abs_charge(state);
    if (m.check_due(step, sq)) {
      m.check_and_adapt(state, step, t_s, sq);
      lap(m.timings.check_s);
    } else {
      m.refresh(state, step);
      lap(m.timings.refresh_s);
    }
  }
  const std::size_t n = state.size();
  if (near_due) {
    // The far cache must learn the charges changed since the last
    // evaluation here too (a refresh rebuilds it): otherwise every change
    // that falls just before a near evaluation stays unseen by far targets
    // until the next refresh, and shorter near intervals would miss more.
    if (!far_due && m.st.near_valid && m.opt.near_charge_updates) {
      m.correct_for_charge_changes(state, true);
      lap(m.timings.charge_updates_s);
      ++m.timings.charge_update_calls;
    }
    std::vector<Vec3> f, t;
    // near_rate: the predicted configuration first (its evaluation leaves
    // dipoles, energy and near fields behind; the present one overwrites them).
    std::vector<Vec3> fp, tp;
    double ep = 0;
    const std::int64_t rate_steps = m.opt.near_rate ? m.st.near_interval_steps / 2 : 0;
    if (rate_steps > 0) {
      const double h = static_cast<double>(rate_steps) * m.dt;
      GrainState pred = state;
      for (std::size_t i = 0; i < n; ++i) {
        pred.position_m[i] += h * state.velocity_m_s[i];
        pred.orientation[i] = advance(state.orientation[i], state.angular_velocity_rad_s[i], h);
      }
      m.evaluate_near_far(pred, fp, tp, m.tau_at(step + static_cast<std::uint64_t>(rate_steps)));
      ep = m.energy;
    }
    m.evaluate_near_far(state, f, t, m.tau_at(step));
    // The last evaluation becomes the previous one, kept for the
    // extrapolation (near_extrapolate) only, and only when both saw the same
    // far cache.
    m.st.prev_valid = m.opt.near_extrapolate && m.st.near_valid && !far_due && step > m.st.last_near_step &&
                      m.st.last_near_step >= m.st.last_refresh_step;
    if (m.st.prev_valid) {
      m.st.held_prev = m.st.held;
      m.st.held_prev_energy_J = m.st.held_energy_J;
      m.st.prev_near_step = m.st.last_near_step;
    } else {
      m.st.held_prev.clear();
    }
    m.st.held.resize(6 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const double v[6] = {f[i].x, f[i].y, f[i].z, t[i].x, t[i].y, t[i].z};
      std::copy(v, v + 6, m.st.held.begin() + static_cast<long>(6 * i));
    }
    m.st.held_energy_J = m.energy;
    m.st.held_rate.clear();
    m.st.held_rate_energy_J = 0;
    if (rate_steps > 0) {
      const double inv = 1.0 / static_cast<double>(rate_steps);
      m.st.held_rate.resize(6 * n);
      for (std::size_t i = 0; i < n; ++i) {
        const Vec3 df = inv * (fp[i] - f[i]), dtq = inv * (tp[i] - t[i]);
        const double v[6] = {df.x, df.y, df.z, dtq.x, dtq.y, dtq.z};
        std::copy(v, v + 6, m.st.held_rate.begin() + static_cast<long>(6 * i));
      }
      m.st.held_rate_energy_J = inv * (ep - m.energy);
    }
    m.st.near_valid = 1;
    m.st.last_near_step = step;
    m.hold_charges(state);
    m.hold_inner(state);
    lap(m.timings.near_s);
    ++m.timings.near_evaluations;
  } else if (m.opt.near_charge_updates) {
    m.correct_for_charge_changes(state, false, m.tau_at(step));
    lap(m.timings.charge_updates_s);
    ++m.timings.charge_update_calls;
  }
  m.energy = m.applied(step, n, force_N, torque_Nm, true);
  if (!near_due) m.energy += m.add_inner_change(state, force_N, torque_Nm);
  lap(m.timings.apply_s);
}

const ElectrostaticsTerm::Timings& ElectrostaticsTerm::timings() const { return impl_->timings; }

void ElectrostaticsTerm::Impl::hold_inner(const GrainState& s) {
  inner_cache = InnerCache{};
  st.inner_offset.clear();
  st.inner_source.clear();
  st.inner_geometry.clear();
  if (!(opt.near_inner_rel > 0)) return;
  const std::size_t n = s.size();
  const double lx = model.lx_m, ly = model.ly_m;
  const double r2 = std::pow(opt.near_inner_rel * 2.0 * radius_mean, 2);
  const std::vector<Vec3> u = unwrapped(s);
  const Geometry g = make_geometry(s, model, &u);
  st.inner_offset.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    for (auto e = st.near_offset[i]; e < st.near_offset[i + 1]; ++e) {
      const std::int64_t code = st.near_source[static_cast<std::size_t>(e)];
      const Vec3 d = near_entry(code, g, lx, ly).c - g.x[i];
      if (dot(d, d) < r2) st.inner_source.push_back(code);
    }
    st.inner_offset[i + 1] = static_cast<std::int64_t>(st.inner_source.size());
  }
  st.inner_geometry.resize(21 * n);
  for (std::size_t i = 0; i < n; ++i) {
    double* r = &st.inner_geometry[21 * i];
    r[0] = g.x[i].x; r[1] = g.x[i].y; r[2] = g.x[i].z;
    for (int k = 0; k < 6; ++k) {
      r[3 + 3 * k] = g.off[i][k].x; r[4 + 3 * k] = g.off[i][k].y; r[5 + 3 * k] = g.off[i][k].z;
    }
  }
}

// One target's inner forces in geometry g with dipoles p: on its charges
// from the inner sources' charges and dipoles (force, torque, ½ Σ q φ), and
// on its dipole from their charges ((p·∇)E⁰ and E⁰ at the centre).
ElectrostaticsTerm::Impl::InnerForces ElectrostaticsTerm::Impl::inner_target(
    const Geometry& g, std::size_t i, const std::vector<Vec3>& p, kernels::ChargeBatch& cb,
    kernels::DipoleBatch& db) const {
  const double lx = model.lx_m, ly = model.ly_m, eps2 = model.softening_m * model.softening_m;
  InnerForces o;
  cb.clear();
  db.clear();
  for (auto e = st.inner_offset[i]; e < st.inner_offset[i + 1]; ++e) {
    const Source src = near_entry(st.inner_source[static_cast<std::size_t>(e)], g, lx, ly);
    push_charges(cb, g.kq[src.j], g.off[src.j], src.c);
    const Vec3 kp = kE * p[src.j];
    if (kp.x != 0.0 || kp.y != 0.0 || kp.z != 0.0) db.push(src.c.x, src.c.y, src.c.z, kp.x, kp.y, kp.z);
  }
  if (cb.size() == 0 && db.size() == 0) return o;
  for (int k = 0; k < 6; ++k) {
    if (g.kq[i][k] == 0.0) continue;
    const Vec3 atv = g.x[i] + g.off[i][k];
    const double at[3] = {atv.x, atv.y, atv.z};
    double e[4] = {0, 0, 0, 0};
    kernels::add_soft_charge_and_dipole_field(at, cb, eps2, db, e);
    const double q = g.kq[i][k] / kE;
    const Vec3 fk = q * Vec3{e[0], e[1], e[2]};
    o.f += fk;
    o.t += cross(g.off[i][k], fk);
    o.u += 0.5 * q * e[3];
  }
  const Vec3 pi = p[i];
  if (cb.size() > 0 && (pi.x != 0.0 || pi.y != 0.0 || pi.z != 0.0)) {
    double fg[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    const double at[3] = {g.x[i].x, g.x[i].y, g.x[i].z};
    kernels::add_charge_field_grad(at, cb, fg);
    o.f += mul(Sym3{fg[3], fg[4], fg[5], fg[6], fg[7], fg[8]}, pi);
    o.u -= 0.5 * dot(pi, Vec3{fg[0], fg[1], fg[2]});
  }
  return o;
}

// F_inner(now) − F_inner(at the near evaluation), both with the present
// charges and dipoles: what the grains' motion since then changed in the
// inner pairs' forces (the held forces and their charge corrections already
// carry the present charges at the evaluation's positions, to first order
// in Δq's position). The evaluation's side is kept per target and redone
// only for targets whose own or inner sources' charges or dipoles changed.
// Returns the energy change of the same pairs.
double ElectrostaticsTerm::Impl::add_inner_change(const GrainState& s, std::span<Vec3> f,
                                                  std::span<Vec3> t) const {
  if (!inner_on()) return 0.0;
  const std::size_t n = s.size();
  const std::vector<Vec3> u = unwrapped(s);
  const Geometry now = make_geometry(s, model, &u);
  // The evaluation's side: redo the targets touched by a change since it was
  // last made (all of them after a new near evaluation).
  InnerCache& c = inner_cache;
  std::vector<std::uint32_t> redo;
  if (c.then.size() != n) {
    c.then.assign(n, InnerForces{});
    c.q.assign(n, {});
    c.p.assign(n, Vec3{});
    for (std::size_t i = 0; i < n; ++i) redo.push_back(static_cast<std::uint32_t>(i));
  } else {
    std::vector<char> mark(n, 0);
    for (std::size_t j = 0; j < n; ++j) {
      const Vec3& pj = dipoles[j];
      if (s.charges_C[j] == c.q[j] && pj.x == c.p[j].x && pj.y == c.p[j].y && pj.z == c.p[j].z) continue;
      mark[j] = 1;
      for (auto e = st.inner_offset[j]; e < st.inner_offset[j + 1]; ++e)
        mark[static_cast<std::size_t>(st.inner_source[static_cast<std::size_t>(e)] / 25)] = 1;
    }
    for (std::size_t i = 0; i < n; ++i)
      if (mark[i]) redo.push_back(static_cast<std::uint32_t>(i));
  }
  if (!redo.empty()) {
    Geometry then = now;
    for (std::size_t i = 0; i < n; ++i) {
      const double* r = &st.inner_geometry[21 * i];
      then.x[i] = {r[0], r[1], r[2]};
      for (int k = 0; k < 6; ++k) then.off[i][k] = {r[3 + 3 * k], r[4 + 3 * k], r[5 + 3 * k]};
    }
    const long lr = static_cast<long>(redo.size());
#pragma omp parallel if (redo.size() >= kParallelTargets)
    {
      kernels::ChargeBatch cb;
      kernels::DipoleBatch db;
#pragma omp for schedule(static)
      for (long li = 0; li < lr; ++li) {
        const std::size_t i = redo[static_cast<std::size_t>(li)];
        c.then[i] = inner_target(then, i, dipoles, cb, db);
      }
    }
    for (const std::uint32_t i : redo) {
      c.q[i] = s.charges_C[i];
      c.p[i] = dipoles[i];
    }
  }
  std::vector<double> du(n, 0.0);
  const long ln = static_cast<long>(n);
#pragma omp parallel if (n >= kParallelTargets)
  {
    kernels::ChargeBatch cb;
    kernels::DipoleBatch db;
#pragma omp for schedule(static)
    for (long li = 0; li < ln; ++li) {
      const auto i = static_cast<std::size_t>(li);
      if (st.inner_offset[i] == st.inner_offset[i + 1]) continue;
      const InnerForces a = inner_target(now, i, dipoles, cb, db), &b = c.then[i];
      f[i] += a.f - b.f;
      t[i] += a.t - b.t;
      du[i] = a.u - b.u;
    }
  }
  double sum = 0;
  for (double v : du) sum += v;
  return sum;
}

void ElectrostaticsTerm::Impl::hold_charges(const GrainState& s) {
  st.held_charges_C.resize(6 * s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int k = 0; k < 6; ++k) st.held_charges_C[6 * i + static_cast<std::size_t>(k)] = s.charges_C[i][k];
}

// ΔF_i = Σ_k [q'_ik E'(r_ik) − q_ik E(r_ik)] over i's near sources at the
// present positions, with E' − E the field of the changed sources' Δq:
// for a changed target, Δq_ik times the field of its sources as held (their
// old charges and the last induced dipoles) plus its far zone through ΔQ and
// Δd; for every target, q'_ik times the field of the changed sources' Δq.
// The same correction goes into the previous evaluation's forces so that
// the extrapolation's slope is unchanged. The energy gets the change of
// U_qq to the same order.
void ElectrostaticsTerm::Impl::correct_for_charge_changes(const GrainState& s, bool far_only, double tau) {
  const std::size_t n = s.size();
  if (st.held_charges_C.size() != 6 * n) return;
  std::vector<char> changed(n, 0);
  bool any = false;
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 6; ++k)
      if (s.charges_C[i][k] != st.held_charges_C[6 * i + static_cast<std::size_t>(k)]) changed[i] = any = true;
  if (!any) return;
  const int nit = model.dipole_iterations;
  const double lx = model.lx_m, ly = model.ly_m, eps2 = model.softening_m * model.softening_m;
  const std::vector<Vec3> u = unwrapped(s);
  const Geometry g = make_geometry(s, model, &u);  // new charges
  std::vector<std::array<double, 6>> dkq(n), okq(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 6; ++k) {
      okq[i][k] = kE * st.held_charges_C[6 * i + static_cast<std::size_t>(k)];
      dkq[i][k] = g.kq[i][k] - okq[i][k];
    }
  if (far_only) {
    if (st.cache_valid && opt.far_charge_updates) update_far_for_charge_changes(g, u, changed, dkq);
    hold_charges(s);
    return;
  }
  // Targets: the changed grains and every grain with a changed near source,
  // found through the changed grains' own near lists (the lists are
  // symmetric: j is in i's list at lattice shift w exactly when i is in j's
  // at −w).
  // i · span + the code of a changed source j as seen from i, and i · span +
  // 25 n marking a changed target itself.
  const std::int64_t span = 25 * static_cast<std::int64_t>(n) + 1;
  std::vector<std::int64_t> seen;
  for (std::size_t j = 0; j < n; ++j) {
    if (!changed[j]) continue;
    for (auto e = st.near_offset[j]; e < st.near_offset[j + 1]; ++e) {
      const std::int64_t code = st.near_source[static_cast<std::size_t>(e)];
      const std::int64_t i = code / 25, wx = (code % 25) / 5 - 2, wy = code % 5 - 2;
      const std::int64_t back = static_cast<std::int64_t>(j) * 25 + (2 - wx) * 5 + (2 - wy);
      seen.push_back(i * span + back);
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (changed[i]) seen.push_back(static_cast<std::int64_t>(i) * span + (span - 1));
  std::sort(seen.begin(), seen.end());
  const std::size_t o = 12 + 9 * static_cast<std::size_t>(nit);
  double du = 0;
  kernels::ChargeBatch old_q, dq_src;
  kernels::DipoleBatch old_p, no_p;
  // Dipoles that follow the changes (dipole_follow_rel), applied after the
  // loop so that every target above sees the dipoles as held.
  const bool follow = polarisable(model) && st.near_fields.size() == 9 * n;
  const double follow2 = std::pow(opt.dipole_follow_rel * 2.0 * radius_mean, 2);
  std::vector<std::pair<std::size_t, Vec3>> dps;
  for (std::size_t a = 0; a < seen.size();) {
    // One target i: its changed near sources are seen[a, b).
    const auto i = static_cast<std::size_t>(seen[a] / span);
    std::size_t b = a;
    while (b < seen.size() && static_cast<std::size_t>(seen[b] / span) == i) ++b;
    dq_src.clear();
    bool close = false;
    for (std::size_t m = a; m < b; ++m) {
      const std::int64_t code = seen[m] - static_cast<std::int64_t>(i) * span;
      if (code == span - 1) continue;  // the marker of a changed target
      const Source src = near_entry(code, g, lx, ly);
      push_charges(dq_src, dkq[src.j], g.off[src.j], src.c);
      const Vec3 d = src.c - g.x[i];
      close = close || dot(d, d) <= follow2;
    }
    if (changed[i]) {
      // Its near sources as held: old charges, the last induced dipoles.
      old_q.clear();
      old_p.clear();
      for (auto e = st.near_offset[i]; e < st.near_offset[i + 1]; ++e) {
        const Source src = near_entry(st.near_source[static_cast<std::size_t>(e)], g, lx, ly);
        push_charges(old_q, okq[src.j], g.off[src.j], src.c);
        const Vec3 kp = kE * dipoles[src.j];
        if (kp.x != 0.0 || kp.y != 0.0 || kp.z != 0.0) old_p.push(src.c.x, src.c.y, src.c.z, kp.x, kp.y, kp.z);
      }
    }
    Vec3 df{}, dtq{};
    for (int k = 0; k < 6; ++k) {
      const Vec3 atv = g.x[i] + g.off[i][k];
      const double at[3] = {atv.x, atv.y, atv.z};
      double e_old[4] = {0, 0, 0, 0}, e_d[4] = {0, 0, 0, 0};  // E and φ (the energy needs φ_Δ only)
      if (changed[i] && dkq[i][k] != 0.0) kernels::add_soft_charge_and_dipole_field(at, old_q, eps2, old_p, e_old);
      kernels::add_soft_charge_and_dipole_field(at, dq_src, eps2, no_p, e_d);
      const Vec3 fk = (dkq[i][k] / kE) * Vec3{e_old[0], e_old[1], e_old[2]} +
                      (g.kq[i][k] / kE) * Vec3{e_d[0], e_d[1], e_d[2]};
      df += fk;
      dtq += cross(g.off[i][k], fk);
      // ΔU_qq = ½ Σ (q'q' − qq) K = ½ Σ_a (q'_a + q_a) φ_Δ(a), φ_Δ the
      // potential of the changed sources' Δq (exact for the near pairs).
      du += 0.5 * (g.kq[i][k] + okq[i][k]) / kE * e_d[3];
    }
    if (changed[i] && st.cache_valid) {
      // Far zone on the changed charges Δq (as evaluate_near_far).
      // Its far row as applied now (with its rate).
      std::vector<double> scratch;
      const double* row = far_rows_now(tau, i, i + 1, scratch);
      const Vec3 ref{row[0], row[1], row[2]};
      const Vec3 dx = u[i] - ref;
      std::array<double, 6> dqi;
      for (int k = 0; k < 6; ++k) dqi[k] = dkq[i][k] / kE;
      const FarOnCharges fc = far_on_charges(&row[o], dqi, g.off[i], dx, opt.far_target_quadrupole);
      df += fc.f;
      dtq += fc.t;
      const Vec3 e0f{row[3], row[4], row[5]};
      du += fc.q * (row[o + 9] - dot(e0f, dx)) - dot(fc.d, e0f);
      if (opt.far_target_quadrupole) du += far_quadrupole_energy(&row[6], dqi, g.off[i]);
    }
    if (follow && dq_src.size() > 0) {
      // The changed charges' field ΔE⁰ and gradient ΔG at i's centre: the
      // force on i's dipole as held, ΔG p (the reaction of the Δq charges
      // feeling p above), and, for a grain close enough, Δp = α ΔE⁰ with
      // G Δp + ΔG Δp; U_pol = −½ p·E⁰ changes with both.
      double fg[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
      const double at[3] = {g.x[i].x, g.x[i].y, g.x[i].z};
      kernels::add_charge_field_grad(at, dq_src, fg);
      double* nf = &st.near_fields[9 * i];
      const Vec3 de{fg[0], fg[1], fg[2]}, e0{nf[0], nf[1], nf[2]};
      const Sym3 dg{fg[3], fg[4], fg[5], fg[6], fg[7], fg[8]}, gt{nf[3], nf[4], nf[5], nf[6], nf[7], nf[8]};
      const Vec3 p = dipoles[i];
      const Vec3 dp = close ? model.alpha[i] * de : Vec3{};
      df += mul(dg, p) + mul(gt, dp) + mul(dg, dp);
      du -= 0.5 * (dot(p + dp, e0 + de) - dot(p, e0));
      for (int c = 0; c < 9; ++c) nf[c] += fg[c];
      if (close) dps.emplace_back(i, dp);
    }
    const double v[6] = {df.x, df.y, df.z, dtq.x, dtq.y, dtq.z};
    for (int c = 0; c < 6; ++c) {
      st.held[6 * i + static_cast<std::size_t>(c)] += v[c];
      if (st.prev_valid) st.held_prev[6 * i + static_cast<std::size_t>(c)] += v[c];
    }
    a = b;
  }
  if (!dps.empty()) follow_dipoles(g, dps);
  if (st.cache_valid && opt.far_charge_updates) {
    update_far_for_charge_changes(g, u, changed, dkq);
    if (opt.far_dipole_updates && !dps.empty()) {
      std::vector<std::pair<std::size_t, std::array<double, 20>>> src;
      for (const auto& [j, dp] : dps) {
        std::array<double, 20> m{};
        m[1] = kE * dp.x;
        m[2] = kE * dp.y;
        m[3] = kE * dp.z;
        src.emplace_back(j, m);
      }
      add_far_sources(u, g, src, false);
    }
  }
  st.held_energy_J += du;
  if (st.prev_valid) st.held_prev_energy_J += du;
  hold_charges(s);
}

// The followed dipoles' Δp act on their near zones at once: on every near
// source's charges (as they are now, with their torques) and on its dipole
// (as now, Δp included); the same into the previous evaluation's forces.
// Δp's far zone and the secondary dipoles it induces follow at the next
// near evaluation and refresh.
void ElectrostaticsTerm::Impl::follow_dipoles(const Geometry& g,
                                              const std::vector<std::pair<std::size_t, Vec3>>& dps) {
  const double lx = model.lx_m, ly = model.ly_m;
  for (const auto& [i, dp] : dps) dipoles[i] += dp;
  // Each followed dipole's share on its near sources (force and torque,
  // gradient at the centre), computed apart — one SIMD pass over the six
  // charges and the centre of every near source — then added in the order
  // of dps, so that the sums do not depend on the thread count.
  struct Share {
    std::size_t j;
    double v[6];   // force, torque
    double gr[6];  // ∇E at the centre (xx yy zz xy xz yz)
  };
  std::vector<std::vector<Share>> shares(dps.size());
  const long nd = static_cast<long>(dps.size());
#pragma omp parallel if (nd >= 8 && g.n >= kParallelTargets)
  {
    kernels::TargetBatch tb;
    std::vector<double> out;
#pragma omp for schedule(dynamic, 1)
    for (long a = 0; a < nd; ++a) {
      const std::size_t i = dps[static_cast<std::size_t>(a)].first;
      const Vec3 kdp = kE * dps[static_cast<std::size_t>(a)].second;
      const double kp[3] = {kdp.x, kdp.y, kdp.z};
      tb.clear();
      for (auto e = st.near_offset[i]; e < st.near_offset[i + 1]; ++e) {
        const Source src = near_entry(st.near_source[static_cast<std::size_t>(e)], g, lx, ly);
        const Vec3 c = src.c - g.x[i];
        for (int k = 0; k < 6; ++k) {
          const Vec3 r = c + g.off[src.j][k];
          tb.push(r.x, r.y, r.z, 1.0);
        }
        tb.push(c.x, c.y, c.z, 1.0);
      }
      out.resize(9 * tb.cap);
      kernels::dipole_at_targets(kp, tb, out.data());
      const std::size_t cs = tb.cap;
      auto& sh = shares[static_cast<std::size_t>(a)];
      sh.reserve(static_cast<std::size_t>(st.near_offset[i + 1] - st.near_offset[i]));
      std::size_t row = 0;
      for (auto e = st.near_offset[i]; e < st.near_offset[i + 1]; ++e) {
        const std::size_t j = near_entry(st.near_source[static_cast<std::size_t>(e)], g, lx, ly).j;
        Vec3 fj{}, tj{};
        for (int k = 0; k < 6; ++k, ++row) {
          if (g.kq[j][k] == 0.0) continue;
          const Vec3 fk = (g.kq[j][k] / kE) * Vec3{out[row], out[cs + row], out[2 * cs + row]};
          fj += fk;
          tj += cross(g.off[j][k], fk);
        }
        const Sym3 gr{out[3 * cs + row], out[4 * cs + row], out[5 * cs + row],
                      out[6 * cs + row], out[7 * cs + row], out[8 * cs + row]};
        ++row;
        fj += mul(gr, dipoles[j]);
        sh.push_back(Share{j, {fj.x, fj.y, fj.z, tj.x, tj.y, tj.z}, {gr.xx, gr.yy, gr.zz, gr.xy, gr.xz, gr.yz}});
      }
    }
  }
  for (const auto& sh : shares)
    for (const Share& e : sh) {
      double* nf = st.near_fields.data() + 9 * e.j;
      for (int c = 0; c < 6; ++c) nf[3 + c] += e.gr[c];
      for (int c = 0; c < 6; ++c) {
        st.held[6 * e.j + static_cast<std::size_t>(c)] += e.v[c];
        if (st.prev_valid) st.held_prev[6 * e.j + static_cast<std::size_t>(c)] += e.v[c];
      }
    }
}

// The far zone of every target learns the changed grains' Δq at once: each
// changed grain's Δq (its changed domains as exact point charges, at its
// present centre and orientation) at every target's
// cached centre, over the nine copies of the 3×3 window that are not in the
// target's near list, goes into the target's cached E⁰, ∇E⁰, φ⁰ and total
// E, ∇E, H, and its far-zone force and torque into the held forces (and the
// previous evaluation's). Without it a far target sees a neutralisation only
// at the next far refresh, the largest part of the error just before one in
// a charging bed (1.5e-2 against 4.7e-3 at η = 0, docs/charging.md). The
// energy needs nothing here: the changed grain's own far coupling (above)
// already carries ΔU of its far pairs. The induced dipoles and their far
// fields follow at the next near evaluation and refresh.
void ElectrostaticsTerm::Impl::update_far_for_charge_changes(const Geometry& g, const std::vector<Vec3>& u,
                                                             const std::vector<char>& changed,
                                                             const std::vector<std::array<double, 6>>& dkq) {
  // A neutralisation changes one or two domains of a grain: taken as point
  // charges they are exact (their octupole about the centre is not), at
  // about the same cost (measured: the kernel's stores dominate).
  std::vector<std::pair<std::size_t, std::array<double, 20>>> src;
  std::vector<std::vector<std::array<double, 4>>> points;
  for (std::size_t j = 0; j < g.n; ++j) {
    if (!changed[j]) continue;
    src.emplace_back(j, std::array<double, 20>{});
    auto& pj = points.emplace_back();
    for (int k = 0; k < 6; ++k)
      if (dkq[j][k] != 0.0) pj.push_back({dkq[j][k], g.off[j][k].x, g.off[j][k].y, g.off[j][k].z});
  }
  add_far_sources(u, g, src, true, &points);
}

void ElectrostaticsTerm::Impl::add_far_sources(const std::vector<Vec3>& u, const Geometry& g,
                                               const std::vector<std::pair<std::size_t, std::array<double, 20>>>& src,
                                               bool permanent,
                                               const std::vector<std::vector<std::array<double, 4>>>* points) {
  const std::size_t n = g.n, w = stride();
  const double lx = model.lx_m, ly = model.ly_m;
  const std::size_t o = 12 + 9 * static_cast<std::size_t>(model.dipole_iterations);
  if (src.empty()) return;
  // Each source's near list, read backwards: target i sees j at u_j − w L
  // (the lists are symmetric), grouped by target.
  struct SourceNear {
    std::vector<std::pair<std::uint32_t, Vec3>> nl;
    std::vector<std::int64_t> first;
  };
  std::vector<SourceNear> sn(src.size());
  for (std::size_t a = 0; a < src.size(); ++a) {
    const std::size_t j = src[a].first;
    auto& nl = sn[a].nl;
    for (auto e = st.near_offset[j]; e < st.near_offset[j + 1]; ++e) {
      const std::int64_t code = st.near_source[static_cast<std::size_t>(e)];
      const auto i = static_cast<std::uint32_t>(code / 25);
      const int wx = static_cast<int>((code % 25) / 5) - 2, wy = static_cast<int>(code % 5) - 2;
      nl.emplace_back(i, u[j] - Vec3{wx * lx, wy * ly, 0.0});
    }
    std::sort(nl.begin(), nl.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    auto& first = sn[a].first;
    first.assign(n + 1, 0);
    for (const auto& e : nl) ++first[e.first + 1];
    for (std::size_t i = 0; i < n; ++i) first[i + 1] += first[i];
  }
  // Targets in fixed blocks of kBlock, the blocks shared among the threads:
  // a target's lane in its block, and so its sums, do not depend on the
  // thread count.
  constexpr std::size_t kBlock = 128;
  const long nblocks = static_cast<long>((n + kBlock - 1) / kBlock);
#pragma omp parallel for schedule(static) if (n >= kParallelTargets)
  for (long bl = 0; bl < nblocks; ++bl) {
    const std::size_t i0 = static_cast<std::size_t>(bl) * kBlock, i1 = std::min(n, i0 + kBlock);
    kernels::TargetBatch tb;
    std::vector<double> acc;
    std::array<Vec3, kBlock> d0;  // the source's nearest image seen from each target of the block
    for (std::size_t a = 0; a < src.size(); ++a) {
      const std::size_t j = src[a].first;
      const auto& nl = sn[a].nl;
      const auto& first = sn[a].first;
      for (std::size_t i = i0; i < i1; ++i)
        d0[i - i0] = min_image(u[j] - Vec3{st.far[w * i], st.far[w * i + 1], st.far[w * i + 2]}, lx, ly);
      for (int sx = -1; sx <= 1; ++sx)
        for (int sy = -1; sy <= 1; ++sy) {
          tb.clear();
          for (std::size_t i = i0; i < i1; ++i) {
            const Vec3 xi{st.far[w * i], st.far[w * i + 1], st.far[w * i + 2]};
            const Vec3 d = d0[i - i0] + Vec3{sx * lx, sy * ly, 0.0};
            bool far = !(i == j && sx == 0 && sy == 0);
            for (auto k = first[i]; far && k < first[i + 1]; ++k) {
              const Vec3 gap = nl[static_cast<std::size_t>(k)].second - (xi + d);
              far = std::abs(gap.x) > 0.5 * lx || std::abs(gap.y) > 0.5 * ly;
            }
            // A slot left out keeps a harmless offset (one box length).
            if (far) tb.push(-d.x, -d.y, -d.z, 1.0);
            else tb.push(lx, 0.0, 0.0, 0.0);
          }
          if (acc.size() != 20 * tb.cap) acc.assign(20 * tb.cap, 0.0);
          if (points) {
            for (const auto& pt : (*points)[a]) {
              const double off[3] = {pt[1], pt[2], pt[3]};
              kernels::add_charge_at_targets(pt[0], off, tb, acc.data());
            }
          } else {
            kernels::add_multipole_at_targets(src[a].second.data(), tb, acc.data());
          }
        }
    }
    const std::size_t c = tb.cap;
    for (std::size_t i = i0; i < i1; ++i) {
      double row[20];
      for (std::size_t k = 0; k < 20; ++k) row[k] = acc[k * c + (i - i0)];
      double* f = &st.far[w * i];
      // Charges: E⁰ and ∇E⁰ far (3..11, induction) and the totals with φ⁰;
      // dipoles: the first induction stage's far field (12..20) and the
      // totals without φ⁰ (the charge–charge potential of the energy).
      const std::size_t part = permanent ? 3 : 12;
      for (std::size_t k = 0; k < 3; ++k) {
        f[part + k] += row[k];
        f[o + k] += row[k];
      }
      for (std::size_t k = 0; k < 6; ++k) {
        f[part + 3 + k] += row[3 + k];
        f[o + 3 + k] += row[3 + k];
      }
      if (permanent) f[o + 9] += row[9];
      else row[9] = 0.0;
      for (std::size_t k = 0; k < 10; ++k) f[o + 10 + k] += row[10 + k];
      std::array<double, 6> qi;
      for (int k = 0; k < 6; ++k) qi[k] = g.kq[i][k] / kE;
      const Vec3 dx = u[i] - Vec3{f[0], f[1], f[2]};
      const FarOnCharges fc = far_on_charges(row, qi, g.off[i], dx, opt.far_target_quadrupole);
      const double v[6] = {fc.f.x, fc.f.y, fc.f.z, fc.t.x, fc.t.y, fc.t.z};
      for (std::size_t k = 0; k < 6; ++k) {
        st.held[6 * i + k] += v[k];
        if (st.prev_valid) st.held_prev[6 * i + k] += v[k];
      }
    }
  }
}

double ElectrostaticsTerm::energy(const GrainState& state) const {
  (void)state;
  return impl_->energy;
}

const std::vector<Vec3>& ElectrostaticsTerm::induced_dipoles_Cm() const { return impl_->dipoles; }
const ElectrostaticsModel& ElectrostaticsTerm::model() const { return impl_->model; }
ElectrostaticsMethod ElectrostaticsTerm::method() const { return impl_->method; }
double ElectrostaticsTerm::tolerance() const { return impl_->opt.tolerance; }
double ElectrostaticsTerm::error_after_refresh() const { return impl_->st.error_after_refresh; }
double ElectrostaticsTerm::error_before_refresh() const { return impl_->st.error_before_refresh; }
double ElectrostaticsTerm::measured_rel_force_error() const { return impl_->st.error_max; }
std::int64_t ElectrostaticsTerm::error_checks() const { return impl_->st.error_checks; }
std::span<const double> ElectrostaticsTerm::check_history() const { return impl_->st.checks; }
std::int64_t ElectrostaticsTerm::refreshes() const { return impl_->st.refreshes; }
std::int64_t ElectrostaticsTerm::interval_steps() const { return impl_->st.interval_steps; }
double ElectrostaticsTerm::near_cutoff_m() const { return impl_->st.near_cutoff_m; }

ElectrostaticsState ElectrostaticsTerm::export_state() const {
  ElectrostaticsState st = impl_->st;
  st.dipole_Cm.clear();
  st.energy_J = impl_->energy;
  for (const Vec3& p : impl_->dipoles) st.dipole_Cm.insert(st.dipole_Cm.end(), {p.x, p.y, p.z});
  return st;
}

void ElectrostaticsTerm::import_state(const ElectrostaticsState& st) {
  Impl& m = *impl_;
  const std::size_t n = m.model.rd_m.size();
  if (st.method != static_cast<std::int64_t>(m.method) || st.dipole_Cm.size() != 3 * n ||
      (st.cache_valid && (st.far.size() != m.stride() * n || st.near_offset.size() != n + 1)))
    throw InputError("electrostatics checkpoint state does not match this scene (grains, method "
                     "or charging.dipole_iterations differ, or the checkpoint was written by a build "
                     "with another far-cache layout)");
  if ((st.near_valid && st.held.size() != 6 * n) || (st.prev_valid && st.held_prev.size() != 6 * n) ||
      (st.near_valid && !st.held_charges_C.empty() && st.held_charges_C.size() != 6 * n))
    throw InputError("electrostatics checkpoint state: held forces do not match the grains");
  if (!st.inner_offset.empty() &&
      (st.inner_offset.size() != n + 1 || st.inner_geometry.size() != 21 * n ||
       static_cast<std::size_t>(st.inner_offset.back()) != st.inner_source.size()))
    throw InputError("electrostatics checkpoint state: the inner zone does not match the grains");
  // A rate is rebuilt at the next refresh; until then an absent one means none.
  if (!st.far_rate.empty() && st.far_rate.size() != st.far.size())
    throw InputError("electrostatics checkpoint state: the far-cache rate does not match the far cache");
  if (!st.held_rate.empty() && st.held_rate.size() != 6 * n)
    throw InputError("electrostatics checkpoint state: the held forces' rate does not match the grains");
  m.st = st;
  m.st.dipole_Cm.clear();
  m.inner_cache = Impl::InnerCache{};
  m.energy = st.energy_J;
  m.dipoles.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    m.dipoles[i] = {st.dipole_Cm[3 * i], st.dipole_Cm[3 * i + 1], st.dipole_Cm[3 * i + 2]};
}

}  // namespace selfcharge::dem
