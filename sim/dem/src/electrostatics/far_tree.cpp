// The cell grid, its cell multipoles and the far pass (far_tree.hpp).
#include "far_tree.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

namespace selfcharge::dem::es {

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
    const Vec3 v = wrapped_xy(x[i], lx, ly);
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

void far_pass_cells(const std::vector<CellGrid>& levels, const std::vector<Vec3>& x,
                    const std::vector<Multipole>& mp, bool dipoles_only, double lx, double ly, double cut,
                    double theta, std::vector<Vec3>& e, std::vector<Sym3>& gr, std::vector<double>* phi,
                    std::vector<Hess>& hess) {
  const std::size_t n = x.size();
  const double cut2 = cut * cut;
  std::vector<Vec3> w(n);
  for (std::size_t i = 0; i < n; ++i) w[i] = wrapped_xy(x[i], lx, ly);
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

}  // namespace selfcharge::dem::es
