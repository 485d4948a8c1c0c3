#pragma once
// Test oracle: the whole discretised Eq. (4) as one dense matrix, assembled
// here from the stencil definition (periodic x/y, the mirror rule in z),
// independently of the library's FFT/DCT code. Unknowns ordered
// [P(0..N−1), C(0..N−1)] in Grid::index order.
#include <Eigen/Dense>

#include "selfcharge/turing/model.hpp"

namespace selfcharge::turing::test {

using MatrixL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
using VectorL = Eigen::Matrix<long double, Eigen::Dynamic, 1>;

// 7-point discrete Laplacian. Cell mirror: ghost u[−1] = u[0] (the face term
// vanishes); node mirror: ghost u[−1] = u[1] (the neighbour counts twice).
inline MatrixL laplacian(const Grid& g) {
  const int n = static_cast<int>(g.cells());
  MatrixL L = MatrixL::Zero(n, n);
  const long double h2 = static_cast<long double>(g.dx) * g.dx;
  auto zref = [&](int iz) {
    if (iz >= 0 && iz < g.nz) return iz;
    if (g.z_boundary == ZBoundary::kCellMirror) return iz < 0 ? 0 : g.nz - 1;
    return iz < 0 ? 1 : g.nz - 2;
  };
  for (int ix = 0; ix < g.nx; ++ix)
    for (int iy = 0; iy < g.ny; ++iy)
      for (int iz = 0; iz < g.nz; ++iz) {
        const int i = static_cast<int>(g.index(ix, iy, iz));
        const int nb[6] = {static_cast<int>(g.index((ix + 1) % g.nx, iy, iz)),
                           static_cast<int>(g.index((ix + g.nx - 1) % g.nx, iy, iz)),
                           static_cast<int>(g.index(ix, (iy + 1) % g.ny, iz)),
                           static_cast<int>(g.index(ix, (iy + g.ny - 1) % g.ny, iz)),
                           static_cast<int>(g.index(ix, iy, zref(iz + 1))),
                           static_cast<int>(g.index(ix, iy, zref(iz - 1)))};
        for (int j : nb) {
          L(i, j) += 1.0L / h2;
          L(i, i) -= 1.0L / h2;
        }
      }
  return L;
}

inline MatrixL system_matrix(const Parameters& p, const Grid& g) {
  const int n = static_cast<int>(g.cells());
  const MatrixL L = laplacian(g);
  const MatrixL I = MatrixL::Identity(n, n);
  MatrixL M(2 * n, 2 * n);
  const long double A = p.A, B = p.B, Dp = p.Dp, Dc = p.Dc;
  M.topLeftCorner(n, n) = Dp * L + A * I;
  M.topRightCorner(n, n) = A * I;
  M.bottomLeftCorner(n, n) = -B * I;
  M.bottomRightCorner(n, n) = Dc * L - B * I;
  return M;
}

inline VectorL stack(const Fields& f) {
  const auto n = static_cast<Eigen::Index>(f.P.size());
  VectorL v(2 * n);
  for (Eigen::Index i = 0; i < n; ++i) {
    v(i) = f.P[static_cast<std::size_t>(i)];
    v(n + i) = f.C[static_cast<std::size_t>(i)];
  }
  return v;
}

}  // namespace selfcharge::turing::test
