#include "selfcharge/turing/rate_map.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "selfcharge/core/constants.hpp"
#include "selfcharge/core/error.hpp"
#include "selfcharge/core/progress.hpp"
#include "selfcharge/turing/dispersion.hpp"
#include "selfcharge/turing/pattern.hpp"

namespace selfcharge::turing {

bool RateMapOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  for (double v : {A_min, A_max, AmB_min, AmB_max})
    if (!std::isfinite(v)) return fail("{map_A} and {map_AmB} bounds must be finite");
  if (A_min < 0) return fail("{map_A} lower bound must be >= 0");
  if (A_max < A_min || AmB_max < AmB_min) return fail("{map_A} and {map_AmB} bounds must be ordered lo <= hi");
  if (n_A < 1 || n_AmB < 1 || n_A > 1000 || n_AmB > 1000)
    return fail("{map_A} and {map_AmB} need 1..1000 points per axis");
  if (n_A == 1 && A_min != A_max) return fail("{map_A}: 1 point needs LO == HI");
  if (n_AmB == 1 && AmB_min != AmB_max) return fail("{map_AmB}: 1 point needs LO == HI");
  if (!std::isfinite(cells_per_wavelength) || cells_per_wavelength < 0)
    return fail("{cells_per_wavelength} must be >= 0 (0: the grid's dx at every point)");
  std::string e;
  if (fit_runs && !run.IsValid(&e)) return fail(e);
  return true;
}

RateMap rate_map(const Parameters& base, const Grid& g, const RateMapOptions& o,
                 const SeriesRate& series_rate) {
  std::string e;
  if (!o.IsValid(&e)) throw InputError(e);
  if (o.fit_runs && !series_rate)
    throw InputError("rate map: {map_fit} needs a series rate function (internal)");
  if (!g.IsValid(&e)) throw InputError(e);
  if (!base.IsValid(&e)) throw InputError(e);
  RateMap m;
  auto axis = [](double lo, double hi, int n) {
    std::vector<double> v;
    for (int i = 0; i < n; ++i) v.push_back(n == 1 ? lo : lo + (hi - lo) * i / (n - 1));
    return v;
  };
  m.A = axis(o.A_min, o.A_max, o.n_A);
  m.AmB = axis(o.AmB_min, o.AmB_max, o.n_AmB);
  const std::size_t n = m.A.size() * m.AmB.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  m.rate_dispersion_ln.assign(n, nan);
  m.rate_nontrivial_ln.assign(n, nan);
  m.rate_dispersion_log10.assign(n, nan);
  m.onset.assign(n, 0);
  m.onset_discrete.assign(n, 0);
  m.rate_fit_log10.assign(n, nan);
  m.rate_fit_log10_stderr.assign(n, nan);
  m.dx.assign(n, nan);
  // The initial field is per cell, so it does not depend on dx: every point
  // starts from the same P, C.
  Fields init;
  if (o.fit_runs) init = random_initial_fields(g, o.seed);
  Progress prog("turing rate map", n, "points", o.run.quiet);
  for (std::size_t j = 0; j < m.AmB.size(); ++j)
    for (std::size_t i = 0; i < m.A.size(); ++i) {
      const std::size_t k = j * m.A.size() + i;
      Parameters p = base;
      p.A = m.A[i];
      p.B = m.A[i] - m.AmB[j];
      if (p.B < 0) continue;  // outside the model's parameter range
      Grid gp = g;
      if (o.cells_per_wavelength > 0) gp.dx = resolved_dx(p, o.cells_per_wavelength, g.dx);
      m.dx[k] = gp.dx;
      const Dispersion d = dispersion(p, gp);
      m.rate_dispersion_ln[k] = d.rate;
      m.rate_nontrivial_ln[k] = d.rate_nontrivial;
      m.rate_dispersion_log10[k] = d.rate / constants::ln10;
      m.onset[k] = d.onset_paper ? 1 : 0;
      m.onset_discrete[k] = d.onset_discrete ? 1 : 0;
      if (o.fit_runs) {
        RunOptions ro = o.run;
        ro.quiet = true;
        ro.snapshot_times = {ro.t_end};
        const RunResult r = run_exact(p, gp, init, ro);
        const SeriesRateValue v = series_rate(p, gp, r.series);
        m.rate_fit_log10[k] = v.rate_log10;
        m.rate_fit_log10_stderr[k] = v.rate_log10_stderr;
      }
      prog.update(k + 1);
    }
  prog.finish();
  return m;
}

}  // namespace selfcharge::turing
