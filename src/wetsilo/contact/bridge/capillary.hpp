// Closed-form capillary (pendular liquid bridge) force laws, force against the
// surface separation ("gap") of two spheres at fixed bridge volume V, surface
// tension gamma and contact angle theta [rad]. Each returns the attractive
// magnitude in N; a gap <= 0 (touching or overlapping) gives the contact
// value, a gap beyond rupture_distance() gives 0.
//
// Rupture distance, all three laws (Lian, Schubert & Seville 1993, as used by
// Soulie et al. 2006 and the paper's eq. 8):  D_c = (1 + theta/2) V^(1/3).
//
// 1. Willett, Adams, Johnson & Seville 2000, "Capillary bridges between two
//    spherical bodies", Langmuir 16:9396-9405, closed form of the Appendix
//    (eq. A1), fitted to Laplace-Young solutions:
//      F = 2 pi R gamma exp(f1 - f2 exp(f3 ln S+ + f4 ln^2 S+)),
//      S+ = (S/2) sqrt(R/V)   (half-separation scaled by sqrt(V/R)),
//      f_i polynomials in x = ln(V/R^3) with coefficients quadratic in theta:
//      f1 = (-0.44507 + 0.050832 t - 1.1466 t^2)
//         + (-0.1119 - 0.000411 t - 0.1490 t^2) x
//         + (-0.012101 - 0.0036456 t - 0.01255 t^2) x^2
//         + (-0.0005 - 0.0003505 t - 0.00029076 t^2) x^3
//      f2 = (1.9222 - 0.57473 t - 1.2918 t^2)
//         + (-0.0668 - 0.1201 t - 0.22574 t^2) x
//         + (-0.0013375 - 0.0068988 t - 0.01137 t^2) x^2
//      f3 = (1.268 - 0.01396 t - 0.23566 t^2)
//         + (0.198 + 0.092 t - 0.06418 t^2) x
//         + (0.02232 + 0.02238 t - 0.009853 t^2) x^2
//         + (0.0008585 + 0.001318 t - 0.00053 t^2) x^3
//      f4 = (-0.010703 + 0.073776 t - 0.34742 t^2)
//         + (0.03345 + 0.04543 t - 0.09056 t^2) x
//         + (0.0018574 + 0.004456 t - 0.006257 t^2) x^2
//    At S = 0 the limit is 2 pi R gamma exp(f1) (needs f4 < 0, checked).
//    Also the simpler form (Willett eqs. 12-13, small theta):
//      F = 2 pi R gamma cos(theta) / (1 + 2.1 S+ + 10 S+^2).
//    Unequal spheres: the Derjaguin radius R = 2 R1 R2 / (R1 + R2) in both
//    forms (Willett et al. show it accurate for small V; as in MercuryDPM's
//    and Yade's implementations). Willett's separate rupture fit for unequal
//    spheres is not used: D_c is Lian's, as for the other laws.
//
// 2. Rabinovich, Esayanur & Moudgil 2005, "Capillary forces between two
//    spheres with a fixed volume liquid bridge: theory and experiment",
//    Langmuir 21:10992-10997, eqs. 19-20 and A3 (the immersion-height form):
//      d  = (H/2) (-1 + sqrt(1 + 2V/(pi R H^2)))    immersion height, eq. 20
//      F  = 2 pi R gamma cos(theta) / (1 + H/(2d))
//         + 2 pi R gamma sin(alpha) sin(theta + alpha),      eq. 19
//      alpha^2 = 2d/R (= (H/R)(-1 + sqrt(1 + 2V/(pi R H^2))), eq. A3),
//    R = 2 R1 R2 / (R1 + R2). At H = 0: d = sqrt(V/(2 pi R)) (the limit, so
//    the force is continuous). RabinovichForm::without_filling_angle_term
//    drops the second term (the form Lambert et al. 2008, Langmuir 24:3157,
//    recommend).
//
// 3. Soulie, Cherblanc, El Youssoufi & Saix 2006, "Influence of liquid
//    bridges on the mechanical behaviour of polydisperse granular materials",
//    Int. J. Numer. Anal. Meth. Geomech. 30:213-228, the fit to
//    Laplace-Young solutions for unequal spheres, R2 the larger radius:
//      F = pi gamma sqrt(R1 R2) [c + exp(a D/R2 + b)],
//      a = -1.1 (V/R2^3)^(-0.53),
//      b = (-0.148 ln(V/R2^3) - 0.96) theta^2 - 0.0082 ln(V/R2^3) + 0.48,
//      c = 0.0018 ln(V/R2^3) + 0.078.
#pragma once

#include <string_view>

namespace wetsilo {

// Inputs common to the three laws; SI units, angle in radians.
struct CapillaryParameters {
  double radius1 = 0.0;          // [m]
  double radius2 = 0.0;          // [m]
  double volume = 0.0;           // liquid bridge volume [m^3]
  double surface_tension = 0.0;  // [N/m]
  double contact_angle = 0.0;    // [rad], in [0, pi/2)
};

// D_c = (1 + theta/2) V^(1/3) (Lian et al. 1993).
double lian_rupture_distance(double volume, double contact_angle);

enum class WillettForm {
  full,    // Appendix eq. A1, f1..f4 in ln(V/R^3)
  simple,  // eqs. 12-13, cos(theta) / (1 + 2.1 S+ + 10 S+^2)
};

class WillettCapillary {
 public:
  static constexpr std::string_view keyword = "willett";
  static constexpr std::string_view description = "Willett et al. 2000 capillary bridge, closed form, unequal spheres";
  explicit WillettCapillary(const CapillaryParameters& parameters,
                            WillettForm form = WillettForm::full);
  double force(double gap) const;
  double rupture_distance() const { return rupture_distance_; }
  double effective_radius() const { return radius_; }
  const CapillaryParameters& parameters() const { return parameters_; }
  // The fitted functions f1..f4 (dimensionless).
  double f1() const { return f1_; }
  double f2() const { return f2_; }
  double f3() const { return f3_; }
  double f4() const { return f4_; }

 private:
  CapillaryParameters parameters_;
  WillettForm form_;
  double radius_ = 0.0;            // Derjaguin radius 2 R1 R2 / (R1 + R2)
  double force_scale_ = 0.0;       // 2 pi R gamma
  double separation_scale_ = 0.0;  // sqrt(R / V) / 2, so S+ = gap * this
  double rupture_distance_ = 0.0;
  double cos_theta_ = 1.0;
  double f1_ = 0.0, f2_ = 0.0, f3_ = 0.0, f4_ = 0.0;
};

enum class RabinovichForm {
  full,                        // eq. 19 with the sin(alpha) sin(theta + alpha) term
  without_filling_angle_term,  // first term only (Lambert et al. 2008)
};

class RabinovichCapillary {
 public:
  static constexpr std::string_view keyword = "rabinovich";
  static constexpr std::string_view description = "Rabinovich et al. 2005 capillary bridge (immersion-height form)";
  explicit RabinovichCapillary(const CapillaryParameters& parameters,
                               RabinovichForm form = RabinovichForm::full);
  double force(double gap) const;
  double rupture_distance() const { return rupture_distance_; }
  double effective_radius() const { return radius_; }
  const CapillaryParameters& parameters() const { return parameters_; }
  // Immersion height d(H) of eq. 20 [m].
  double immersion_height(double gap) const;

 private:
  CapillaryParameters parameters_;
  RabinovichForm form_;
  double radius_ = 0.0;         // Derjaguin radius 2 R1 R2 / (R1 + R2)
  double force_scale_ = 0.0;    // 2 pi R gamma
  double volume_factor_ = 0.0;  // 2 V / (pi R)
  double contact_height_ = 0.0; // d at H = 0: sqrt(V / (2 pi R))
  double rupture_distance_ = 0.0;
  double cos_theta_ = 1.0;
};

class SoulieCapillary {
 public:
  static constexpr std::string_view keyword = "soulie";
  static constexpr std::string_view description = "Soulie et al. 2006 capillary bridge for unequal spheres";
  explicit SoulieCapillary(const CapillaryParameters& parameters);
  double force(double gap) const;
  double rupture_distance() const { return rupture_distance_; }
  const CapillaryParameters& parameters() const { return parameters_; }
  double a() const { return a_; }
  double b() const { return b_; }
  double c() const { return c_; }

 private:
  CapillaryParameters parameters_;
  double larger_radius_ = 0.0;  // R2 = max(R1, R2)
  double force_scale_ = 0.0;    // pi gamma sqrt(R1 R2)
  double rupture_distance_ = 0.0;
  double a_ = 0.0, b_ = 0.0, c_ = 0.0;
};

}  // namespace wetsilo
