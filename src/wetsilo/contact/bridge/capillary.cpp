// Closed-form capillary laws: Willett et al. 2000 (Langmuir 16:9396, eq. A1
// and eqs. 12-13), Rabinovich et al. 2005 (Langmuir 21:10992, eqs. 19-20,
// A3), Soulie et al. 2006 (IJNAMG 30:213); rupture distance of Lian et al.
// 1993. The formulas, in full, head capillary.hpp.
#include "wetsilo/contact/bridge/capillary.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "wetsilo/contact/bridge/checks.hpp"
#include "wetsilo/core/constants.hpp"

namespace wetsilo {
namespace {

using bridge_checks::check_contact_angle;
using bridge_checks::check_positive;
using bridge_checks::fail;
using bridge_checks::fmt;

void check_parameters(const char* where, const CapillaryParameters& p) {
  check_positive(where, "radius1", p.radius1, " m");
  check_positive(where, "radius2", p.radius2, " m");
  check_positive(where, "volume", p.volume, " m^3");
  check_positive(where, "surface_tension", p.surface_tension, " N/m");
  check_contact_angle(where, p.contact_angle);
}

double derjaguin_radius(double r1, double r2) { return 2.0 * r1 * r2 / (r1 + r2); }

// c0 + c1 t + c2 t^2
double quad(double t, double c0, double c1, double c2) { return c0 + t * (c1 + t * c2); }

}  // namespace

double lian_rupture_distance(double volume, double contact_angle) {
  check_positive("lian_rupture_distance", "volume", volume, " m^3");
  check_contact_angle("lian_rupture_distance", contact_angle);
  return (1.0 + 0.5 * contact_angle) * std::cbrt(volume);
}

// ---------------------------------------------------------------- Willett
WillettCapillary::WillettCapillary(const CapillaryParameters& parameters, WillettForm form)
    : parameters_(parameters), form_(form) {
  constexpr const char* where = "WillettCapillary";
  check_parameters(where, parameters_);
  const double t = parameters_.contact_angle;
  radius_ = derjaguin_radius(parameters_.radius1, parameters_.radius2);
  force_scale_ = 2.0 * kPi * radius_ * parameters_.surface_tension;
  separation_scale_ = 0.5 * std::sqrt(radius_ / parameters_.volume);
  rupture_distance_ = lian_rupture_distance(parameters_.volume, t);
  cos_theta_ = std::cos(t);

  const double x = std::log(parameters_.volume / (radius_ * radius_ * radius_));
  const double x2 = x * x;
  const double x3 = x2 * x;
  f1_ = quad(t, -0.44507, 0.050832, -1.1466) + quad(t, -0.1119, -0.000411, -0.1490) * x +
        quad(t, -0.012101, -0.0036456, -0.01255) * x2 +
        quad(t, -0.0005, -0.0003505, -0.00029076) * x3;
  f2_ = quad(t, 1.9222, -0.57473, -1.2918) + quad(t, -0.0668, -0.1201, -0.22574) * x +
        quad(t, -0.0013375, -0.0068988, -0.01137) * x2;
  f3_ = quad(t, 1.268, -0.01396, -0.23566) + quad(t, 0.198, 0.092, -0.06418) * x +
        quad(t, 0.02232, 0.02238, -0.009853) * x2 + quad(t, 0.0008585, 0.001318, -0.00053) * x3;
  f4_ = quad(t, -0.010703, 0.073776, -0.34742) + quad(t, 0.03345, 0.04543, -0.09056) * x +
        quad(t, 0.0018574, 0.004456, -0.006257) * x2;
  if (form_ == WillettForm::full && !(f4_ < 0.0)) {
    // With f4 >= 0 the fit has no finite limit as S -> 0: outside its range.
    fail(where, "volume", parameters_.volume, " m^3",
         "a V/R^3 (here " + fmt(parameters_.volume / (radius_ * radius_ * radius_)) +
             ", R = " + fmt(radius_) + " m) for which Willett's f4 < 0 (here f4 = " + fmt(f4_) +
             "); the fit was made for V/R^3 of about 1e-5 to 1e-1");
  }
}

double WillettCapillary::force(double gap) const {
  if (gap > rupture_distance_) return 0.0;
  const double s_plus = gap > 0.0 ? gap * separation_scale_ : 0.0;
  if (form_ == WillettForm::simple)
    return force_scale_ * cos_theta_ / (1.0 + s_plus * (2.1 + 10.0 * s_plus));
  if (s_plus <= 0.0) return force_scale_ * std::exp(f1_);
  const double l = std::log(s_plus);
  return force_scale_ * std::exp(f1_ - f2_ * std::exp(l * (f3_ + f4_ * l)));
}

// ------------------------------------------------------------- Rabinovich
RabinovichCapillary::RabinovichCapillary(const CapillaryParameters& parameters,
                                         RabinovichForm form)
    : parameters_(parameters), form_(form) {
  check_parameters("RabinovichCapillary", parameters_);
  radius_ = derjaguin_radius(parameters_.radius1, parameters_.radius2);
  force_scale_ = 2.0 * kPi * radius_ * parameters_.surface_tension;
  volume_factor_ = 2.0 * parameters_.volume / (kPi * radius_);
  contact_height_ = std::sqrt(parameters_.volume / (2.0 * kPi * radius_));
  rupture_distance_ = lian_rupture_distance(parameters_.volume, parameters_.contact_angle);
  cos_theta_ = std::cos(parameters_.contact_angle);
}

double RabinovichCapillary::immersion_height(double gap) const {
  if (!(gap > 0.0)) return contact_height_;
  // (H/2)(sqrt(1 + q) - 1) with q = 2V/(pi R H^2), written without the
  // cancellation at large H: (H/2) q / (sqrt(1 + q) + 1).
  const double q = volume_factor_ / (gap * gap);
  return 0.5 * gap * q / (std::sqrt(1.0 + q) + 1.0);
}

double RabinovichCapillary::force(double gap) const {
  if (gap > rupture_distance_) return 0.0;
  const double h = gap > 0.0 ? gap : 0.0;
  const double d = immersion_height(h);
  double f = force_scale_ * cos_theta_ / (1.0 + h / (2.0 * d));
  if (form_ == RabinovichForm::full) {
    const double alpha = std::sqrt(2.0 * d / radius_);
    f += force_scale_ * std::sin(alpha) * std::sin(parameters_.contact_angle + alpha);
  }
  return f;
}

// ----------------------------------------------------------------- Soulie
SoulieCapillary::SoulieCapillary(const CapillaryParameters& parameters)
    : parameters_(parameters) {
  check_parameters("SoulieCapillary", parameters_);
  const double t = parameters_.contact_angle;
  larger_radius_ = std::max(parameters_.radius1, parameters_.radius2);
  force_scale_ =
      kPi * parameters_.surface_tension * std::sqrt(parameters_.radius1 * parameters_.radius2);
  rupture_distance_ = lian_rupture_distance(parameters_.volume, t);
  const double v_star = parameters_.volume / (larger_radius_ * larger_radius_ * larger_radius_);
  const double ln_v = std::log(v_star);
  a_ = -1.1 * std::pow(v_star, -0.53);
  b_ = (-0.148 * ln_v - 0.96) * t * t - 0.0082 * ln_v + 0.48;
  c_ = 0.0018 * ln_v + 0.078;
}

double SoulieCapillary::force(double gap) const {
  if (gap > rupture_distance_) return 0.0;
  const double d = gap > 0.0 ? gap : 0.0;
  return force_scale_ * (c_ + std::exp(a_ * d / larger_radius_ + b_));
}

}  // namespace wetsilo
