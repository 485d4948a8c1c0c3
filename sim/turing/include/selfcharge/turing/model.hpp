#pragma once
// The linear reaction–diffusion ("Turing") model of Yoshimatsu et al.,
// Sci. Rep. 7, 39996 (2017), Eq. (4):
//
//   dP/dt = Dp ∇²P + A (P + C)
//   dC/dt = Dc ∇²C − B (P + C)
//
// P: polarisation per length, C: charge, both in arbitrary units (the paper
// starts them uniform in [−0.025, 0.025]); time in model time units (the
// paper gives none). Discretised on a cell grid nx × ny × nz with spacing dx,
// periodic in x and y, no-flux ("free") at the bottom and top in z.
//
// Everything here is a value type; solvers live in solvers.hpp.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace selfcharge::turing {

// How the paper's "free" top and bottom are discretised. Both are no-flux
// (homogeneous Neumann) rules; the paper does not say which one it used.
enum class ZBoundary {
  // Default. Cell-centred grid, ghost cell mirrors the boundary cell
  // (u[−1] = u[0], u[nz] = u[nz−1]): the flux through the boundary face is
  // exactly zero, Σ u is conserved, and the eigenvectors are DCT-II
  // (FFTW REDFT10 / REDFT01). Eigenvalues of −∇²: 4/dx² sin²(π m / (2 nz)).
  kCellMirror,
  // Node-centred grid, ghost mirrors across the boundary node
  // (u[−1] = u[1], u[nz] = u[nz−2]); eigenvectors DCT-I (FFTW REDFT00),
  // eigenvalues 4/dx² sin²(π m / (2 (nz − 1))); needs nz ≥ 2. Conserves the
  // trapezoid-weighted sum (end layers weighted ½).
  kNodeMirror,
};

const char* to_string(ZBoundary b);
// "cell" or "node"; throws InputError otherwise.
ZBoundary z_boundary_from_string(const std::string& s);

struct Grid {
  // Cells in x, y (periodic) and z (no-flux). Default: the paper's 20 × 20 × 10.
  int nx = 20;
  int ny = 20;
  int nz = 10;
  // Grid spacing, model length units, the same in x, y, z. The paper gives
  // none; 1 is the natural reading of "20 × 20 horizontal elements".
  double dx = 1.0;
  ZBoundary z_boundary = ZBoundary::kCellMirror;

  bool IsValid(std::string* error) const;
  std::size_t cells() const {
    return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) *
           static_cast<std::size_t>(nz);
  }
  // Row-major, z fastest (the FFTW layout of solvers.cpp).
  std::size_t index(int ix, int iy, int iz) const {
    return (static_cast<std::size_t>(ix) * static_cast<std::size_t>(ny) +
            static_cast<std::size_t>(iy)) *
               static_cast<std::size_t>(nz) +
           static_cast<std::size_t>(iz);
  }
  // Weight of layer iz in the conserved sum (1, or ½ at the end layers for kNodeMirror).
  double layer_weight(int iz) const;
};

struct Parameters {
  // Polarisation growth rate A (per time unit), paper Eq. (4). Default
  // 0.0005 with A − B = −0.0001: the Turing pattern of the paper's Fig. 5b.
  double A = 0.0005;
  // Neutralisation rate B (per time unit).
  double B = 0.0006;
  // Diffusivities of P and C (length²/time), the paper's Dp = 1e−5, Dc = 4e−5
  // (Fig. 6 and text: "charged grains diffuse faster than polarized ones").
  double Dp = 1e-5;
  double Dc = 4e-5;

  // A, B, Dp, Dc finite and ≥ 0.
  bool IsValid(std::string* error) const;
};

struct Fields {
  std::vector<double> P, C;  // Grid::index layout
};

// The paper's initial condition: P and C independent and uniform in
// [−amplitude, amplitude] (amplitude 0.025). Counter-based (SplitMix64 of
// seed, field and cell index), so the field does not depend on the platform's
// <random> distributions, on thread count or on the order cells are visited.
Fields random_initial_fields(const Grid& grid, std::uint64_t seed, double amplitude = 0.025);

// Observables of the paper's Fig. 6: C̄ = (1/N) Σ |C_i| and the same for P;
// and the conserved mean of B·P + A·C (layer-weighted, see Grid::layer_weight).
// Fixed summation order.
double mean_abs(const std::vector<double>& u);
double conserved_mean(const Parameters& p, const Grid& grid, const Fields& f);

}  // namespace selfcharge::turing
