// Marching squares on a rectilinear grid (bilinear interpolation along the
// cell edges; the saddle case takes the cell-centre mean to decide).
#include <cmath>

#include "selfcharge/compare/compare.hpp"

namespace selfcharge::compare {

std::vector<Segment> iso_line(const std::vector<double>& x, const std::vector<double>& y,
                              const std::vector<double>& f, double level) {
  std::vector<Segment> out;
  const std::size_t nx = x.size(), ny = y.size();
  if (nx < 2 || ny < 2 || f.size() != nx * ny || !std::isfinite(level)) return out;
  auto at = [&](std::size_t i, std::size_t j) { return f[j * nx + i] - level; };
  struct P {
    double x, y;
  };
  auto cross = [](double xa, double ya, double va, double xb, double yb, double vb) {
    const double t = va / (va - vb);
    return P{xa + t * (xb - xa), ya + t * (yb - ya)};
  };
  for (std::size_t j = 0; j + 1 < ny; ++j)
    for (std::size_t i = 0; i + 1 < nx; ++i) {
      // Corners counter-clockwise: 0 (i,j), 1 (i+1,j), 2 (i+1,j+1), 3 (i,j+1).
      const double v[4] = {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)};
      const double cx[4] = {x[i], x[i + 1], x[i + 1], x[i]};
      const double cy[4] = {y[j], y[j], y[j + 1], y[j + 1]};
      if (!(std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]) && std::isfinite(v[3]))) continue;
      std::vector<P> pts;  // crossings on edges 0-1, 1-2, 2-3, 3-0
      std::vector<int> edge;
      for (int e = 0; e < 4; ++e) {
        const int a = e, b = (e + 1) % 4;
        const bool sa = v[a] >= 0, sb = v[b] >= 0;
        if (sa != sb) {
          pts.push_back(cross(cx[a], cy[a], v[a], cx[b], cy[b], v[b]));
          edge.push_back(e);
        }
      }
      if (pts.size() == 2) {
        out.push_back({pts[0].x, pts[0].y, pts[1].x, pts[1].y});
      } else if (pts.size() == 4) {
        const double centre = 0.25 * (v[0] + v[1] + v[2] + v[3]);
        // Corner 0's sign equals the centre's: corner 0 is joined to corner 2's
        // region, so cut off corners 1 and 3.
        if ((centre >= 0) == (v[0] >= 0)) {
          out.push_back({pts[0].x, pts[0].y, pts[1].x, pts[1].y});
          out.push_back({pts[2].x, pts[2].y, pts[3].x, pts[3].y});
        } else {
          out.push_back({pts[3].x, pts[3].y, pts[0].x, pts[0].y});
          out.push_back({pts[1].x, pts[1].y, pts[2].x, pts[2].y});
        }
      }
    }
  return out;
}

}  // namespace selfcharge::compare
