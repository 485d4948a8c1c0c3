#pragma once
// Small statistics helpers used by the fits (no dependencies).
#include <span>

namespace selfcharge::fit {

// Regularised incomplete beta I_x(a, b), continued fraction by the modified
// Lentz method (Numerical Recipes 3rd ed. §6.4; Lentz, Appl. Opt. 15, 668 (1976)).
double incomplete_beta(double a, double b, double x);

// Student t distribution with `dof` > 0 degrees of freedom.
double student_t_cdf(double t, double dof);
// Quantile: p in (0, 1). student_t_quantile(0.975, 10) = 2.228138851986...
double student_t_quantile(double p, double dof);

// Σ(e_i − e_{i−1})² / Σ e_i² (Durbin & Watson, Biometrika 37, 409 (1950)); NaN for n < 2.
double durbin_watson(std::span<const double> residuals);
// Lag-1 sample autocorrelation Σ e_i e_{i−1} / Σ e_i² (residuals have mean ≈ 0).
double lag1_autocorrelation(std::span<const double> residuals);

}  // namespace selfcharge::fit
