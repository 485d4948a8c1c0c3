#pragma once
// Small value types for the DEM: a 3-vector and a unit quaternion. Header-only
// and branch-free so the force loop inlines them (HOOMD keeps its vec3 the
// same way). All arithmetic is plain IEEE double in a fixed order, which the
// thread-count determinism of the force loop relies on.
#include <cmath>

namespace selfcharge::dem {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  constexpr Vec3& operator+=(const Vec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
  constexpr Vec3& operator-=(const Vec3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  constexpr Vec3& operator*=(double s) { x *= s; y *= s; z *= s; return *this; }
  friend constexpr Vec3 operator+(Vec3 a, const Vec3& b) { return a += b; }
  friend constexpr Vec3 operator-(Vec3 a, const Vec3& b) { return a -= b; }
  friend constexpr Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
  friend constexpr Vec3 operator*(Vec3 a, double s) { return a *= s; }
  friend constexpr Vec3 operator*(double s, Vec3 a) { return a *= s; }
  friend constexpr bool operator==(const Vec3&, const Vec3&) = default;
};

constexpr double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

// Unit quaternion w + (x, y, z), body -> space rotation.
struct Quat {
  double w = 1, x = 0, y = 0, z = 0;
  friend constexpr bool operator==(const Quat&, const Quat&) = default;
};

constexpr Quat operator*(const Quat& a, const Quat& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
          a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
          a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

// Rotates a body-frame vector into the space frame: v' = q v q*.
inline Vec3 rotate(const Quat& q, const Vec3& v) {
  const Vec3 u{q.x, q.y, q.z};
  const Vec3 t = 2.0 * cross(u, v);
  return v + q.w * t + cross(u, t);
}

// q <- exp(omega dt / 2) q: the exact rotation by angle |omega| dt about the
// space-frame axis omega (a sphere's angular velocity does not depend on its
// orientation, so this passive update is exact for constant omega over a step).
inline Quat advance(const Quat& q, const Vec3& omega, double dt) {
  const double wn2 = dot(omega, omega);
  if (wn2 * dt == 0.0) return q;
  const double h2 = 0.25 * wn2 * dt * dt;  // (half angle)²
  double c, s;
  if (h2 < 1e-4) {
    // Half angle h < 0.01: Taylor series of cos h and sin(h)/|ω|; the first
    // omitted terms (h^6/720, h^6/5040) are below 2e-15, at double rounding.
    // No sqrt and no libm call per grain and step (grains turn < 0.01 rad per
    // step at the paper's speeds).
    c = 1.0 - h2 * (0.5 - h2 * (1.0 / 24.0));
    s = (1.0 - h2 * (1.0 / 6.0 - h2 * (1.0 / 120.0))) * (0.5 * dt);
  } else {
    const double wn = std::sqrt(wn2), half = 0.5 * wn * dt;
    c = std::cos(half);
    s = std::sin(half) / wn;
  }
  const Quat dq{c, omega.x * s, omega.y * s, omega.z * s};
  const Quat r = dq * q;
  // |r|² = 1 + ε with ε at rounding level: one Newton step of 1/sqrt about 1,
  // (3 − |r|²)/2, renormalises to O(ε²) without a sqrt or a division.
  const double inv = 0.5 * (3.0 - (r.w * r.w + r.x * r.x + r.y * r.y + r.z * r.z));
  return {r.w * inv, r.x * inv, r.y * inv, r.z * inv};
}

// Minimum image of a separation in a box periodic in x and y (lengths lx, ly).
inline Vec3 min_image(Vec3 d, double lx, double ly) {
  d.x -= lx * std::nearbyint(d.x / lx);
  d.y -= ly * std::nearbyint(d.y / ly);
  return d;
}

}  // namespace selfcharge::dem
