// Linear spring-dashpot contact with an incremental Coulomb tangential spring
// (PFC "linear" model; docs/physics.md §2; Cundall & Strack 1979).
//
//   normal:     F_n = k_n u_n + c_n v_n,  c_n = 2 beta_n sqrt(m_eff k_n)
//               (u_n overlap, v_n approach speed; no total tension when dry)
//   tangential: dF_s = -k_s du_s, du_s = v_t dt, the spring kept in the
//               contact history and turned into the current tangent plane
//               each step (magnitude kept; free in 2D, core/vec.hpp);
//               F_t = F_s - c_t v_t, c_t = 2 beta_s sqrt(m_eff k_s), while
//               |F_t| <= limit; sliding: F_t = limit F_t/|F_t|, dashpot off.
#pragma once

#include <algorithm>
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
  friend bool operator==(const LinearSpringDashpot&, const LinearSpringDashpot&) = default;

  /// 2 beta sqrt(k) of each dashpot (times sqrt(m_eff): the coefficient c).
  /// The engine computes them once per force pass, not per contact.
  struct Dashpots {
    double normal;
    double tangential;
  };
  [[nodiscard]] Dashpots dashpots() const {
    return {2.0 * normal_damping * std::sqrt(normal_stiffness),
            2.0 * tangential_damping * std::sqrt(tangential_stiffness)};
  }

  /// k_n u_n + c_n v_n: elastic plus viscous normal force (may be negative).
  [[nodiscard]] double normal_force(const ContactGeometry& g, const Dashpots& d) const {
    const double c_n = d.normal * g.mass_eff_root;
    return normal_stiffness * g.overlap() + c_n * g.normal_speed();
  }

  /// Adds this step's increment to the stored spring (which turns with the
  /// contact, length kept: Tangent in core/vec.hpp) and returns the trial
  /// force (spring + dashpot). Stores the spring.
  [[nodiscard]] Tangent tangential_trial(const ContactGeometry& g, ContactHistory& h, const Dashpots& d) const {
    const Tangent vt = g.tangential_velocity();
    const Tangent s = h.shear - (tangential_stiffness * g.dt) * vt;
    h.shear = s;
    const double c_t = d.tangential * g.mass_eff_root;
    return s - c_t * vt;
  }

  /// Coulomb limit: if the trial force exceeds `limit`, the contact slides and
  /// the spring is set to the limit force along the trial direction. (In 2D:
  /// a clamp, no square root; min/max and a select, no branch to mispredict
  /// where contacts start and stop sliding. The clamp is copysign(limit,
  /// trial) when sliding, signed zeros included.)
  static Tangent coulomb(Tangent trial, double limit, ContactHistory& h) {
    const bool slide = magnitude(trial) > limit;
    const Tangent f = std::min(std::max(trial, -limit), limit);
    const Tangent spring = h.shear;
    h.shear = slide ? f : spring;
    return f;
  }
};

}  // namespace wetsilo
