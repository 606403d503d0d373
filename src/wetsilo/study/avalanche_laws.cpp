#include "wetsilo/study/avalanche_laws.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace wetsilo {

std::optional<LineFit> fit_line(const std::vector<double>& x, const std::vector<double>& y,
                                const std::vector<double>& sigma) {
  const std::size_t n = x.size();
  if (n < 2 || y.size() != n || (!sigma.empty() && sigma.size() != n)) return std::nullopt;
  LineFit f;
  f.n = n;
  f.weighted = !sigma.empty() && std::all_of(sigma.begin(), sigma.end(), [](double s) {
    return std::isfinite(s) && s > 0.0;
  });
  const auto w = [&](std::size_t i) { return f.weighted ? 1.0 / (sigma[i] * sigma[i]) : 1.0; };
  double sw = 0.0, sx = 0.0, sy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    sw += w(i);
    sx += w(i) * x[i];
    sy += w(i) * y[i];
  }
  const double mx = sx / sw, my = sy / sw;
  double sxx = 0.0, sxy = 0.0;  // about the weighted means: no cancellation
  for (std::size_t i = 0; i < n; ++i) {
    sxx += w(i) * (x[i] - mx) * (x[i] - mx);
    sxy += w(i) * (x[i] - mx) * (y[i] - my);
  }
  if (!(sxx > 0.0)) return std::nullopt;
  f.slope = sxy / sxx;
  f.intercept = my - f.slope * mx;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = y[i] - (f.intercept + f.slope * x[i]);
    f.residuals.push_back(f.weighted ? r / sigma[i] : r);
    f.chi2 += w(i) * r * r;
  }
  // Var(slope) = 1/sxx, Var(intercept) = 1/sw + mx^2/sxx (weights 1/sigma^2);
  // unweighted, times the residual variance chi2/(n - 2).
  const double scale = f.weighted ? 1.0 : (n > 2 ? f.chi2 / static_cast<double>(n - 2) : 0.0);
  f.se_slope = std::sqrt(scale / sxx);
  f.se_intercept = std::sqrt(scale * (1.0 / sw + mx * mx / sxx));
  return f;
}

double gamma_q(double a, double x) {
  if (!(a > 0.0) || !(x >= 0.0)) return std::numeric_limits<double>::quiet_NaN();
  if (x == 0.0) return 1.0;
  const double lead = std::exp(-x + a * std::log(x) - std::lgamma(a));
  if (x < a + 1.0) {  // series for P(a, x) (Numerical Recipes §6.2)
    double term = 1.0 / a, sum = term;
    for (int k = 1; k < 1000 && std::fabs(term) > 1e-17 * std::fabs(sum); ++k) {
      term *= x / (a + k);
      sum += term;
    }
    return std::clamp(1.0 - sum * lead, 0.0, 1.0);
  }
  // Continued fraction for Q(a, x) (modified Lentz).
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::fabs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::fabs(delta - 1.0) < 1e-16) break;
  }
  return std::clamp(lead * h, 0.0, 1.0);
}

double chi2_p_value(double chi2, std::size_t dof) {
  if (dof == 0) return 1.0;
  return gamma_q(0.5 * static_cast<double>(dof), 0.5 * std::max(chi2, 0.0));
}

namespace {

/// ln<s> and its sigma (SE<s>/<s>) for the points with <s> > 0.
struct LogMeans {
  std::vector<double> xi, y, sigma;
};
LogMeans log_means(const std::vector<double>& xi, const std::vector<double>& mean, const std::vector<double>& se) {
  LogMeans l;
  for (std::size_t i = 0; i < xi.size() && i < mean.size(); ++i) {
    if (!(mean[i] > 0.0)) continue;
    l.xi.push_back(xi[i]);
    l.y.push_back(std::log(mean[i]));
    l.sigma.push_back(i < se.size() ? se[i] / mean[i] : 0.0);
  }
  return l;
}

}  // namespace

std::optional<LineFit> fit_xi_squared(const std::vector<double>& xi, const std::vector<double>& mean,
                                      const std::vector<double>& stderr_mean) {
  const LogMeans l = log_means(xi, mean, stderr_mean);
  std::vector<double> x2;
  for (double x : l.xi) x2.push_back(x * x);
  return fit_line(x2, l.y, l.sigma);
}

std::optional<PowerLawFit> fit_power_law(const std::vector<double>& xi, const std::vector<double>& mean,
                                         const std::vector<double>& stderr_mean) {
  const LogMeans l = log_means(xi, mean, stderr_mean);
  if (l.xi.size() < 3) return std::nullopt;
  const auto [lo, hi] = std::minmax_element(l.xi.begin(), l.xi.end());
  const double top = *hi, span = *hi - *lo;
  if (!(span > 0.0)) return std::nullopt;
  // t = ln((xi_c - max xi) / span)
  const auto line_at = [&](double t) {
    const double xc = top + span * std::exp(t);
    std::vector<double> u;
    for (double x : l.xi) u.push_back(std::log(xc - x));
    return fit_line(u, l.y, l.sigma);
  };
  const auto chi2_at = [&](double t) {
    const auto f = line_at(t);
    return f ? f->chi2 : std::numeric_limits<double>::infinity();
  };
  const double t_lo = std::log(1e-4), t_hi = std::log(1e3);
  constexpr int kGrid = 401;
  const double dt = (t_hi - t_lo) / (kGrid - 1);
  int best = 0;
  double best_chi2 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < kGrid; ++k) {
    const double c = chi2_at(t_lo + dt * k);
    if (c < best_chi2) {
      best_chi2 = c;
      best = k;
    }
  }
  // Golden section in the grid cells either side of the best point.
  double a = t_lo + dt * std::max(best - 1, 0), b = t_lo + dt * std::min(best + 1, kGrid - 1);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = chi2_at(c), fd = chi2_at(d);
  for (int i = 0; i < 200 && b - a > 1e-13; ++i) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - g * (b - a);
      fc = chi2_at(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + g * (b - a);
      fd = chi2_at(d);
    }
  }
  double t = 0.5 * (a + b);
  if (chi2_at(t) > best_chi2) t = t_lo + dt * best;
  const auto f = line_at(t);
  if (!f) return std::nullopt;
  PowerLawFit p;
  p.line = *f;
  p.xi_c = top + span * std::exp(t);
  p.gamma = -f->slope;
  p.amplitude = std::exp(f->intercept);
  p.at_bound = best == 0 || best == kGrid - 1;
  return p;
}

}  // namespace wetsilo
