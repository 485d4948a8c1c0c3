#pragma once
// An independent high-precision reference for h = h0 + h1 e^{−a t} least
// squares, shared by the tests and the benchmark. It shares no code with
// fit/: long double (64-bit mantissa) throughout, a dense scan of the profile
// RSS over log a, then bisection on the sign of its derivative
//   dRSS_p/da = 2 Σ r_i ∂r_i/∂a = 2 h1 Σ r_i t_i e^{−a t_i},  r_i = h_i − h0 − h1 e^{−a t_i}
// (the derivative of the projected functional equals the partial derivative
// at the optimal linear parameters; Golub & Pereyra 1973), which locates the
// minimum to rounding instead of to sqrt(eps) as a value-only search would.
#include <cmath>
#include <span>
#include <vector>

namespace selfcharge::fit::reference {

struct Solution {
  long double a = 0, h0 = 0, h1 = 0, rss = 0;
};

// Linear least squares for (h0, h1) at fixed a, centred normal equations in
// long double (2 × 2, well conditioned after centring unless a·T → 0).
inline Solution solve_at(std::span<const double> t, std::span<const double> h, long double a) {
  const std::size_t n = t.size();
  long double me = 0, mh = 0;
  std::vector<long double> e(n);
  for (std::size_t i = 0; i < n; ++i) {
    e[i] = std::exp(-a * static_cast<long double>(t[i]));
    me += e[i];
    mh += h[i];
  }
  me /= static_cast<long double>(n);
  mh /= static_cast<long double>(n);
  long double see = 0, seh = 0;
  for (std::size_t i = 0; i < n; ++i) {
    see += (e[i] - me) * (e[i] - me);
    seh += (e[i] - me) * (h[i] - mh);
  }
  Solution s;
  s.a = a;
  s.h1 = see > 0 ? seh / see : 0;
  s.h0 = mh - s.h1 * me;
  for (std::size_t i = 0; i < n; ++i) {
    const long double r = h[i] - s.h0 - s.h1 * e[i];
    s.rss += r * r;
  }
  return s;
}

inline long double gradient(std::span<const double> t, std::span<const double> h, long double a) {
  const Solution s = solve_at(t, h, a);
  long double g = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const long double ti = t[i];
    const long double e = std::exp(-a * ti);
    g += (h[i] - s.h0 - s.h1 * e) * ti * e;
  }
  return 2 * s.h1 * g;
}

// Global minimiser over a in [a_min, a_max] (log scan with `per_decade`
// points, then bisection of the derivative in the best bracket).
inline Solution global_minimum(std::span<const double> t, std::span<const double> h,
                               double a_min = 1e-3, double a_max = 1e3, int per_decade = 200) {
  const long double l0 = std::log(static_cast<long double>(a_min));
  const long double l1 = std::log(static_cast<long double>(a_max));
  const int m = static_cast<int>(per_decade * (l1 - l0) / std::log(10.0L)) + 1;
  int jb = 0;
  long double fb = INFINITY;
  std::vector<long double> grid(m);
  for (int j = 0; j < m; ++j) {
    grid[j] = std::exp(l0 + (l1 - l0) * j / (m - 1));
    const long double f = solve_at(t, h, grid[j]).rss;
    if (f < fb) {
      fb = f;
      jb = j;
    }
  }
  long double lo = grid[jb > 0 ? jb - 1 : 0], hi = grid[jb + 1 < m ? jb + 1 : m - 1];
  long double glo = gradient(t, h, lo);
  if (glo >= 0 || gradient(t, h, hi) <= 0) return solve_at(t, h, grid[jb]);  // edge minimum
  for (int it = 0; it < 200 && hi - lo > 1e-18L * hi; ++it) {
    const long double mid = 0.5L * (lo + hi);
    const long double g = gradient(t, h, mid);
    if ((g < 0) == (glo < 0))
      lo = mid;
    else
      hi = mid;
  }
  return solve_at(t, h, 0.5L * (lo + hi));
}

}  // namespace selfcharge::fit::reference
