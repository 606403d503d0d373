// Toroidal (Fisher) bridge, paper eqs. 1-4 and 8; see toroidal.hpp for the
// formulas. The volume integral, with the contact point at the origin, the
// axis along x, one sphere centred at x = R and the meridian a circle of
// radius r centred at (0, y_c), y_c = b + r:
//   V = 2 pi Int_0^{x_c} [ (y_c - sqrt(r^2 - x^2))^2 - (2 R x - x^2) ] dx,
//   x_c = R (1 - cos delta) = r cos(delta + theta),
// i.e. the meniscus solid of revolution minus the spherical cap, times two.
// Substituting x = r sin(phi), phi in [0, pi/2 - delta - theta], removes the
// square-root singularity at x = r (which lies close to x_c for small angles)
// and leaves a trigonometric polynomial, which Gauss-Legendre integrates to
// rounding error.
#include "wetsilo/contact/bridge/toroidal.hpp"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "wetsilo/contact/bridge/checks.hpp"
#include "wetsilo/core/constants.hpp"

namespace wetsilo {
namespace {

constexpr int kGaussPoints = 20;
constexpr int kPanels = 2;

struct GaussRule {
  std::array<double, kGaussPoints> node{};
  std::array<double, kGaussPoints> weight{};
};

// Gauss-Legendre nodes and weights on [-1, 1] by Newton iteration on P_n.
GaussRule make_gauss_rule() {
  GaussRule rule;
  constexpr int n = kGaussPoints;
  for (int i = 0; i < n; ++i) {
    double x = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double dp = 0.0;
    for (int iter = 0; iter < 100; ++iter) {
      double p0 = 1.0;
      double p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1.0);
      const double step = p1 / dp;
      x -= step;
      if (std::abs(step) < 1e-16) break;
    }
    rule.node[static_cast<std::size_t>(i)] = x;
    rule.weight[static_cast<std::size_t>(i)] = 2.0 / ((1.0 - x * x) * dp * dp);
  }
  return rule;
}

const GaussRule& gauss_rule() {
  static const GaussRule rule = make_gauss_rule();
  return rule;
}

using bridge_checks::check_contact_angle;
using bridge_checks::check_positive;
using bridge_checks::fail;
using bridge_checks::fmt;

double max_half_angle(double theta) { return 0.5 * kPi - theta; }

void check_half_angle(const char* where, double delta, double theta) {
  const double hi = max_half_angle(theta);
  if (!(delta > 0.0 && delta < hi))
    fail(where, "delta", delta, " rad",
         "(0, pi/2 - contact_angle) = (0, " + fmt(hi) + ")");
}

// Meridian radius and neck radius; 1 - cos and 1 - sin written as squares of
// sines so that neither cancels at small delta or near delta + theta = pi/2.
void meridian(double radius, double delta, double theta, double& r, double& b) {
  const double half = std::sin(0.5 * delta);
  const double one_minus_cos = 2.0 * half * half;
  const double q = std::sin(0.25 * kPi - 0.5 * (delta + theta));
  const double one_minus_sin = 2.0 * q * q;
  r = radius * one_minus_cos / std::cos(delta + theta);
  b = radius * std::sin(delta) - r * one_minus_sin;
}

double volume_unchecked(double radius, double delta, double theta) {
  double r = 0.0;
  double b = 0.0;
  meridian(radius, delta, theta, r, b);
  const double yc = b + r;
  const double phi_end = 0.5 * kPi - delta - theta;
  const GaussRule& rule = gauss_rule();
  const double panel = phi_end / kPanels;
  double sum = 0.0;
  for (int p = 0; p < kPanels; ++p) {
    const double mid = (p + 0.5) * panel;
    for (int i = 0; i < kGaussPoints; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double phi = mid + 0.5 * panel * rule.node[k];
      const double s = std::sin(phi);
      const double c = std::cos(phi);
      const double x = r * s;
      const double y_meniscus = yc - r * c;
      const double y_sphere_sq = x * (2.0 * radius - x);
      sum += rule.weight[k] * (y_meniscus * y_meniscus - y_sphere_sq) * r * c;
    }
  }
  return 2.0 * kPi * sum * 0.5 * panel;
}

ToroidalBridge bridge_unchecked(double radius, double delta, double tension, double theta) {
  ToroidalBridge out;
  out.delta = delta;
  meridian(radius, delta, theta, out.r, out.b);
  out.suction = tension * (1.0 / out.r - 1.0 / out.b);                           // eq. 1
  out.force = out.suction * kPi * out.b * out.b + 2.0 * kPi * out.b * tension;  // eq. 2
  out.volume = volume_unchecked(radius, delta, theta);
  return out;
}

}  // namespace

double equivalent_radius(double radius1, double radius2, EquivalentRadius kind) {
  check_positive("equivalent_radius", "radius1", radius1, " m");
  check_positive("equivalent_radius", "radius2", radius2, " m");
  switch (kind) {
    case EquivalentRadius::arithmetic:
      return 0.5 * (radius1 + radius2);
    case EquivalentRadius::geometric:
      return std::sqrt(radius1 * radius2);
    case EquivalentRadius::harmonic:
      return 2.0 * radius1 * radius2 / (radius1 + radius2);
  }
  throw std::invalid_argument("equivalent_radius: kind = " +
                              std::to_string(static_cast<int>(kind)) +
                              " is out of range; allowed: arithmetic, geometric, harmonic");
}

ToroidalBridge toroidal_from_half_angle(double radius, double delta, double surface_tension,
                                        double contact_angle) {
  constexpr const char* where = "toroidal_from_half_angle";
  check_positive(where, "radius", radius, " m");
  check_positive(where, "surface_tension", surface_tension, " N/m");
  check_contact_angle(where, contact_angle);
  check_half_angle(where, delta, contact_angle);
  return bridge_unchecked(radius, delta, surface_tension, contact_angle);
}

double toroidal_volume(double radius, double delta, double contact_angle) {
  constexpr const char* where = "toroidal_volume";
  check_positive(where, "radius", radius, " m");
  check_contact_angle(where, contact_angle);
  check_half_angle(where, delta, contact_angle);
  return volume_unchecked(radius, delta, contact_angle);
}

ToroidalBridge toroidal_from_volume(double radius, double volume, double surface_tension,
                                    double contact_angle) {
  constexpr const char* where = "toroidal_from_volume";
  check_positive(where, "radius", radius, " m");
  check_positive(where, "surface_tension", surface_tension, " N/m");
  check_contact_angle(where, contact_angle);
  check_positive(where, "volume", volume, " m^3");
  // V(delta) rises monotonically from 0; the meridian degenerates at
  // delta = pi/2 - theta, so the bracket stops just short of it.
  double lo = 0.0;
  double hi = max_half_angle(contact_angle) * (1.0 - 1e-9);
  const double v_max = volume_unchecked(radius, hi, contact_angle);
  if (!(volume < v_max))
    fail(where, "volume", volume, " m^3",
         "(0, " + fmt(v_max) + ") for radius " + fmt(radius) + " m and contact_angle " +
             fmt(contact_angle) + " rad");
  // Bisection: robust, and ~60 halvings reach rounding error in delta.
  for (int iter = 0; iter < 400 && hi - lo > 1e-15 * hi; ++iter) {
    const double mid = 0.5 * (lo + hi);
    if (volume_unchecked(radius, mid, contact_angle) < volume)
      lo = mid;
    else
      hi = mid;
  }
  return bridge_unchecked(radius, 0.5 * (lo + hi), surface_tension, contact_angle);
}

double volume_from_rupture_distance(double rupture_distance, double contact_angle) {
  constexpr const char* where = "volume_from_rupture_distance";
  check_positive(where, "rupture_distance", rupture_distance, " m");
  check_contact_angle(where, contact_angle);
  const double v_third = rupture_distance / (1.0 + 0.5 * contact_angle);  // eq. 8
  return v_third * v_third * v_third;
}

double rupture_distance_from_volume(double volume, double contact_angle) {
  constexpr const char* where = "rupture_distance_from_volume";
  check_positive(where, "volume", volume, " m^3");
  check_contact_angle(where, contact_angle);
  return (1.0 + 0.5 * contact_angle) * std::cbrt(volume);  // eq. 8
}

ToroidalBridge toroidal_from_rupture_distance(double radius, double rupture_distance,
                                              double surface_tension, double contact_angle) {
  constexpr const char* where = "toroidal_from_rupture_distance";
  check_positive(where, "radius", radius, " m");
  check_positive(where, "rupture_distance", rupture_distance, " m");
  check_positive(where, "surface_tension", surface_tension, " N/m");
  check_contact_angle(where, contact_angle);
  return toroidal_from_volume(radius, volume_from_rupture_distance(rupture_distance, contact_angle),
                              surface_tension, contact_angle);
}

}  // namespace wetsilo
