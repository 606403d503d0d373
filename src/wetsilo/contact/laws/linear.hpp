// Linear spring-dashpot contact with an incremental Coulomb tangential spring
// (PFC "linear" model; SPEC section 2; Cundall & Strack 1979).
//
//   normal:     F_n = k_n u_n + c_n v_n,  c_n = 2 beta_n sqrt(m_eff k_n)
//               (u_n overlap, v_n approach speed; no total tension when dry)
//   tangential: dF_s = -k_s du_s, du_s = v_t dt, the spring kept in the
//               contact history and turned into the current tangent plane
//               each step (magnitude kept);
//               F_t = F_s - c_t v_t, c_t = 2 beta_s sqrt(m_eff k_s), while
//               |F_t| <= limit; sliding: F_t = limit F_t/|F_t|, dashpot off.
#pragma once

#include <cmath>

#include "wetsilo/contact/geometry.hpp"
#include "wetsilo/contact/history.hpp"

namespace wetsilo {

struct LinearSpringDashpot {
  double normal_stiffness = 1.0e6;      ///< k_n (N/m)
  double tangential_stiffness = 1.0e6;  ///< k_s (N/m)
  double normal_damping = 0.02;         ///< beta_n, fraction of critical
  double tangential_damping = 0.02;     ///< beta_s, fraction of critical
  double friction = 0.5;                ///< mu

  /// k_n u_n + c_n v_n: elastic plus viscous normal force (may be negative).
  [[nodiscard]] double normal_force(const ContactGeometry& g) const {
    const double c_n = 2.0 * normal_damping * std::sqrt(normal_stiffness) * g.mass_eff_root;
    return normal_stiffness * g.overlap() + c_n * g.normal_speed();
  }

  /// Turns the stored spring into the tangent plane and adds this step's
  /// increment; returns the trial force (spring + dashpot). Stores the spring.
  [[nodiscard]] Vec tangential_trial(const ContactGeometry& g, ContactHistory& h) const {
    Vec s = h.shear;
    if (s.x != 0.0 || s.y != 0.0) s = rotate_to_tangent(s, g.normal);
    const Vec vt = g.tangential_velocity();
    s -= (tangential_stiffness * g.dt) * vt;
    h.shear = s;
    const double c_t = 2.0 * tangential_damping * std::sqrt(tangential_stiffness) * g.mass_eff_root;
    return s - c_t * vt;
  }

  /// Coulomb limit: if the trial force exceeds `limit`, the contact slides and
  /// the spring is set to the limit force along the trial direction.
  static Vec coulomb(Vec trial, double limit, ContactHistory& h) {
    const double f2 = norm2(trial);
    if (f2 <= limit * limit) return trial;
    const Vec f = f2 > 0.0 ? trial * (limit / std::sqrt(f2)) : Vec{};
    h.shear = f;
    return f;
  }
};

}  // namespace wetsilo
