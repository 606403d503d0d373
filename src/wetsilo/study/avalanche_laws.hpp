// The laws of the mean avalanche size against the outlet (docs/avalanches.md §7),
// fitted to an avalanche study's <s>(xi) with its standard errors:
//
//  - Thomas & Durian (2015), 2D:     ln<s> = a + b xi^2
//    (a straight line in xi^2: weighted least squares of y = ln<s>,
//    sigma_y = SE<s> / <s>);
//  - Zuriguel et al. (2005):         <s> = A (xi_c - xi)^(-gamma)
//    (for a fixed xi_c the same weighted line in u = ln(xi_c - xi):
//    y = ln A - gamma u; xi_c > max xi by a 1-D search of the chi^2: a grid
//    of 401 points in ln(xi_c - max xi) from 1e-4 to 1e3 times the xi span,
//    then golden-section refinement around the best).
//
// Both are fits of the same y with the same weights, so their chi^2 compare
// directly; the report prefers the one with the lower Akaike criterion
// AIC = chi^2 + 2k (k = 2 and 3 constants), and says so only when the power
// law has a degree of freedom left (four xi or more).
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

namespace wetsilo {

/// y = intercept + slope x by least squares; weighted by 1 / sigma^2 when
/// every sigma is finite and > 0 (then chi2 is the weighted sum and the
/// standard errors come from the weights), else unweighted (chi2 the sum of
/// squares, standard errors scaled by the residual variance, n > 2).
struct LineFit {
  std::size_t n = 0;
  bool weighted = false;
  double intercept = 0.0, slope = 0.0;
  double se_intercept = 0.0, se_slope = 0.0;
  double chi2 = 0.0;
  std::vector<double> residuals;  ///< y - fit, per point (in units of sigma when weighted)
};
/// nullopt for fewer than 2 points, sizes that differ, or all x equal.
std::optional<LineFit> fit_line(const std::vector<double>& x, const std::vector<double>& y,
                                const std::vector<double>& sigma);

/// Q(a, x), the regularised upper incomplete gamma function; the chi^2
/// p-value of chi2 with k degrees of freedom is Q(k/2, chi2/2).
double gamma_q(double a, double x);
/// P(chi^2_dof > chi2); 1 for dof = 0 (nothing to test).
double chi2_p_value(double chi2, std::size_t dof);

/// ln<s> = a + b xi^2 (a = line.intercept, b = line.slope).
std::optional<LineFit> fit_xi_squared(const std::vector<double>& xi, const std::vector<double>& mean,
                                      const std::vector<double>& stderr_mean);

struct PowerLawFit {
  double amplitude = 0.0;  ///< A
  double gamma = 0.0;
  double xi_c = 0.0;
  bool at_bound = false;   ///< the best xi_c is at an end of the search (no divergence found in it)
  LineFit line;            ///< in u = ln(xi_c - xi) at the best xi_c: intercept ln A, slope -gamma
};
/// <s> = A (xi_c - xi)^(-gamma); nullopt below 3 points (or 3 distinct xi).
std::optional<PowerLawFit> fit_power_law(const std::vector<double>& xi, const std::vector<double>& mean,
                                         const std::vector<double>& stderr_mean);

}  // namespace wetsilo
