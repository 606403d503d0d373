// What a contact law is told about one contact. The engine fills it; laws read
// it and nothing else (docs/architecture.md: geometry goes in explicitly).
#pragma once

#include "wetsilo/core/vec.hpp"

namespace wetsilo {

struct ContactGeometry {
  Vec normal;             ///< unit vector from body i towards its partner j (or from i into the wall)
  double gap = 0.0;       ///< surface separation d - (R_i + R_j); negative = overlap
  double radius_i = 0.0;  ///< R_i
  double radius_j = 0.0;  ///< R_j (0 for a wall)
  double mass_eff = 0.0;  ///< m_i m_j / (m_i + m_j); m_i for a wall
  double mass_eff_root = 0.0;  ///< sqrt(mass_eff), for the dashpots (the engine has it cheaply)
  /// The velocity of i relative to j at the contact point, as its two parts
  /// (set_relative_velocity, or the engine directly from the particles'
  /// velocities and spins: the part along the normal has no spin term).
  double approach_speed = 0.0;  ///< along the normal, positive when closing
  Tangent slip{};               ///< in the tangent plane (core/vec.hpp)
  double dt = 0.0;        ///< time step (for incremental springs)
  /// Liquid films (m^3) of i and j at the start of the step; filled only for
  /// laws that migrate liquid (liquid_j = 0 for a wall).
  double liquid_i = 0.0;
  double liquid_j = 0.0;

  [[nodiscard]] double overlap() const { return -gap; }
  /// Approach speed along the normal (positive when closing).
  [[nodiscard]] double normal_speed() const { return approach_speed; }
  /// Slip velocity of i relative to j in the tangent plane.
  [[nodiscard]] Tangent tangential_velocity() const { return slip; }
  /// Sets both parts from the relative velocity v at the contact point (set `normal` first).
  void set_relative_velocity(Vec v) {
    approach_speed = dot(v, normal);
    slip = tangential_part(v, normal);
  }
};

/// Force on body i (the partner gets the opposite). `normal` is the scalar
/// along the contact normal, positive = repulsive (pushes i away from j);
/// `tangential` is the force on i in the tangent plane (core/vec.hpp: in 2D
/// its component along perp(normal)).
struct ContactForce {
  double normal = 0.0;
  Tangent tangential{};
};

}  // namespace wetsilo
