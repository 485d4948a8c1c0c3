// Batched field kernels of the electrostatics (internal to selfcharge_dem).
//
// Each kernel sums the field (and gradient, potential) of a batch of sources
// at one target, the sources in structure-of-arrays form, as an `omp simd`
// reduction. They are compiled for AVX-512 and AVX2 as well as the SSE2
// baseline (GCC target_clones, chosen at load time by the CPU): the sums are
// the same formulas in every version, but the lane partial sums, and so the
// last bits, follow the vector width. That width is fixed per machine, never
// by the number of threads, so results stay thread-count independent and
// resumes bit-identical.
#pragma once

#include <cstddef>
#include <vector>

namespace selfcharge::dem::kernels {

// K columns of doubles (structure of arrays) in one buffer; push is a plain
// store per column (the gathers run ~10⁶ times per far refresh).
template <int K>
struct Soa {
  static constexpr int kFields = K;
  std::vector<double> buf;
  std::size_t n = 0, cap = 0;
  Soa() { grow(); }  // never empty: col() is a real pointer even before the first push
  std::size_t size() const { return n; }
  void clear() { n = 0; }
  const double* col(int k) const { return buf.data() + static_cast<std::size_t>(k) * cap; }
  // A slot for one more row; its K values are written through the pointer
  // with stride cap (row(k) = first + k · cap).
  double* next() {
    if (n == cap) grow();
    return buf.data() + n++;
  }
  void grow() {
    // Columns 64 bytes apart modulo 4 KiB (an odd number of cache lines):
    // power-of-two strides put every column of a row in one cache set.
    const std::size_t nc = cap ? 2 * cap + 8 : 264;
    std::vector<double> nb(static_cast<std::size_t>(K) * nc);
    for (int k = 0; k < K; ++k)
      for (std::size_t m = 0; m < n; ++m)
        nb[static_cast<std::size_t>(k) * nc + m] = buf[static_cast<std::size_t>(k) * cap + m];
    buf.swap(nb);
    cap = nc;
  }
};

// Octupole-order multipoles (electrostatics/multipole.hpp's Multipole, flattened):
// r = target − centre, q, d, traceless s (xx yy zz xy xz yz), traceless o
// (xxx yyy zzz xxy xxz xyy yyz xzz yzz xyz), all already multiplied by k_e.
struct MultipoleBatch : Soa<23> {
  // m: q, d (3), s (6), o (10), the layout add_multipole_at_targets takes.
  void push(const double* r, const double* m) {
    double* p = next();
    const std::size_t c = cap;
    p[0] = r[0]; p[c] = r[1]; p[2 * c] = r[2];
    for (std::size_t k = 0; k < 20; ++k) p[(3 + k) * c] = m[k];
  }
};

// Point dipoles: r = target − source, k_e p.
struct DipoleBatch : Soa<6> {
  void push(double rx, double ry, double rz, double px, double py, double pz) {
    double* p = next();
    const std::size_t c = cap;
    p[0] = rx; p[c] = ry; p[2 * c] = rz; p[3 * c] = px; p[4 * c] = py; p[5 * c] = pz;
  }
};

// Point charges: position x, y, z and k_e q.
struct ChargeBatch : Soa<4> {
  void push(double x, double y, double z, double kq) {
    double* p = next();
    const std::size_t c = cap;
    p[0] = x; p[c] = y; p[2 * c] = z; p[3 * c] = kq;
  }
};

// Field Hessians H_abc = ∂_a ∂_b E_c (fully symmetric, traceless) are stored
// as xxx yyy zzz xxy xxz xyy yyz xzz yzz xyz. Of a charge q and dipole p at
// r (target − source), with pr = p·r:
//   H_abc = C1 r_a r_b r_c + C2 (δ_ab r_c + δ_ac r_b + δ_bc r_a)
//         + C3 (δ_bc p_a + δ_ac p_b + δ_ab p_c) + C4 (p_a r_b r_c + p_b r_a r_c + p_c r_a r_b),
//   C1 = 15 q/r⁷ + 105 pr/r⁹, C2 = −3 q/r⁵ − 15 pr/r⁷, C3 = 3/r⁵, C4 = −15/r⁷
// (the derivative of the dipole gradient below; checked against central
// differences of the gradient in tests/dem/electrostatics_test.cpp).

// Adds to out[0..2] the field, out[3..8] its gradient (xx yy zz xy xz yz),
// out[9] the potential of every multipole of b at its r (electrostatics/far_tree.cpp's
// formulas, to octupole) and out[10..19] the Hessian of its monopole and
// dipole (the quadrupole's share is (R/r)² smaller: it enters the target's
// quadrupole coupling, itself (R_d/r)² of the far force).
void add_multipole_field_grad(const MultipoleBatch& b, double out[20]);

// Target points r (target − source) with a weight w (1, or 0 to leave a
// slot out without a branch).
struct TargetBatch : Soa<4> {
  void push(double rx, double ry, double rz, double w) {
    double* p = next();
    const std::size_t c = cap;
    p[0] = rx; p[c] = ry; p[2 * c] = rz; p[3 * c] = w;
  }
};

// One multipole m = {q, d (3), s (6), o (10)} (×k_e, traceless) at every
// target of t: adds w times its field, gradient, potential and Hessian (the
// layout of add_multipole_field_grad) into out's 20 columns of stride t.cap.
void add_multipole_at_targets(const double m[20], const TargetBatch& t, double* out);

// One point charge k_e q at offset s from the targets' reference (each
// target's r − s is target − charge), exact: adds w times its field,
// gradient, potential and Hessian into out (the layout above).
void add_charge_at_targets(double kq, const double s[3], const TargetBatch& t, double* out);

// One point dipole k_e p at every target of t (r = target − dipole): writes
// its field (columns 0..2) and gradient (3..8: xx yy zz xy xz yz) into out,
// stride t.cap (w is not used).
void dipole_at_targets(const double kp[3], const TargetBatch& t, double* out);

// Every grain's multipole at its own centre: the r columns of a
// MultipoleBatch hold the centres (x, y, z), the rest the moments (×k_e).
using GrainSources = MultipoleBatch;

// The nearest image of every grain j ≠ self of src (seen from `at` in a box
// periodic in x, y: d = x_j − at − L·nearbyint(·/L), as min_image) whose
// squared distance is not below cut2 (the complement of the near list): adds
// their field, gradient, potential and Hessian to out (layout of
// add_multipole_field_grad). dipoles_only: the sources' dipoles alone.
void add_nearest_images(const double at[3], const GrainSources& src, std::size_t self, double lx, double ly,
                        double cut2, bool dipoles_only, double out[20]);

// Adds to out[0..2] the field and out[3..8] the gradient of every dipole of b;
// the _hess form also the Hessian into out[10..19] (out[9] untouched).
void add_dipole_field_grad(const DipoleBatch& b, double out[9]);
void add_dipole_field_grad_hess(const DipoleBatch& b, double out[20]);

// Field and gradient at `at` of the point charges (x, y, z, k_e q) of n
// sources, unsoftened: out[0..2] E, out[3..8] ∇E.
void add_charge_field_grad(const double at[3], const ChargeBatch& b, double out[9]);

// Softened charges (Plummer ε², φ = kq/√(r² + ε²)) and plain point dipoles
// at `at`: out[0..2] E, out[3] φ of the charges.
// The dipoles' r columns hold their positions here (not target − source).
void add_soft_charge_and_dipole_field(const double at[3], const ChargeBatch& q, double eps2,
                                      const DipoleBatch& d, double out[4]);

}  // namespace selfcharge::dem::kernels
