// Toroidal (Fisher) liquid bridge between two equal spheres in contact.
//
// Source: Zhou & Du 2020, "DEM simulation of silo discharge of wet granular
// materials based on liquid bridge model", J. Chongqing Univ. 43(6), eqs. 1-4
// and 8 (after Fisher 1926; general contact angle as in Weigert & Ripperger
// 1999, eqs. 5-6, at zero separation). With R the sphere radius, delta the
// half-filling angle, theta the contact angle and T the surface tension:
//   meridian radius   r = R (1 - cos delta) / cos(delta + theta)
//   neck radius       b = R sin delta - r (1 - sin(delta + theta))
//     (theta = 0: r = R (sec delta - 1), b = R (tan delta + 1 - sec delta),
//      the paper's eqs. 3-4)
//   suction           s = T (1/r - 1/b)                        (eq. 1)
//   force             F = s pi b^2 + 2 pi b T                  (eq. 2)
//   rupture distance  delta_n = (1 + 0.5 theta) V^(1/3)         (eq. 8, Lian
//                     et al. 1993), V the bridge's liquid volume.
// V(delta) is the solid of revolution of the circular meridian between the
// two contact circles minus the two spherical caps it encloses, integrated
// numerically (see toroidal.cpp). Valid for 0 < delta < pi/2 - theta (beyond
// that the meridian is no longer a concave arc meeting the sphere).
// For delta -> 0: F -> 2 pi R T, and V = (pi/2) R^3 delta^4 (1 + O(delta)).
#pragma once

namespace wetsilo {

// One toroidal bridge state; SI units (m, Pa, N, m^3, rad).
struct ToroidalBridge {
  double delta = 0.0;    // half-filling angle [rad]
  double r = 0.0;        // meridian (meniscus) radius [m]
  double b = 0.0;        // neck radius [m]
  double suction = 0.0;  // s = T (1/r - 1/b) [Pa]
  double force = 0.0;    // F = s pi b^2 + 2 pi b T, attractive [N]
  double volume = 0.0;   // liquid volume [m^3]
};

// How two radii are combined into the one R of the equal-sphere formulas.
enum class EquivalentRadius {
  arithmetic,  // (R1 + R2) / 2, the paper's formula (default)
  geometric,   // sqrt(R1 R2), what the paper's introduction names
  harmonic,    // 2 R1 R2 / (R1 + R2), the Derjaguin radius
};

double equivalent_radius(double radius1, double radius2,
                         EquivalentRadius kind = EquivalentRadius::arithmetic);

// Bridge from its half-filling angle delta in (0, pi/2 - theta).
ToroidalBridge toroidal_from_half_angle(double radius, double delta, double surface_tension,
                                        double contact_angle = 0.0);

// Liquid volume of the bridge with half-filling angle delta [m^3].
double toroidal_volume(double radius, double delta, double contact_angle = 0.0);

// Bridge holding liquid volume V: V(delta) inverted to 1e-12 relative in delta.
// V must lie in (0, V(pi/2 - theta)).
ToroidalBridge toroidal_from_volume(double radius, double volume, double surface_tension,
                                    double contact_angle = 0.0);

// Volume from the rupture distance, eq. 8: V = (delta_n / (1 + 0.5 theta))^3.
double volume_from_rupture_distance(double rupture_distance, double contact_angle = 0.0);

// Rupture distance from the volume, eq. 8: delta_n = (1 + 0.5 theta) V^(1/3).
double rupture_distance_from_volume(double volume, double contact_angle = 0.0);

// Bridge whose rupture distance is delta_n (eq. 8, then toroidal_from_volume):
// the paper's way to F_cmax.
ToroidalBridge toroidal_from_rupture_distance(double radius, double rupture_distance,
                                              double surface_tension,
                                              double contact_angle = 0.0);

}  // namespace wetsilo
