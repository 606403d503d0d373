// Liquid migration: a liquid film volume per particle, shared among its
// bridges and returned on rupture (docs/physics.md §3.4), as in MercuryDPM's
// LiquidMigrationWilletInteraction (Kernel/Interactions/AdhesiveForceInteractions/,
// form() and rupture(); after Mani, Kadau & Herrmann 2012, "Liquid migration
// in sheared unsaturated granular media", Granular Matter 15:447-454).
//
// Formation (surfaces touch, films F_i, F_j as they were at the start of the step):
//   particle-particle:  V = F_i + F_j                        if F_i + F_j <= V_max,
//                       V = V_max, taken in proportion to the films otherwise:
//                       i gives V_max F_i / (F_i + F_j), j gives the rest;
//   particle-wall:      V = min(F_i, V_max), all from i (the wall holds no film).
//   No liquid (F_i + F_j = 0): no bridge forms; the pair is tried again at
//   every step while it touches.
// Rupture (gap > D_c(V) = (1 + theta/2) V^(1/3), Lian et al. 1993, with the
// bridge's own V):
//   particle-particle:  V/2 back to each film (MercuryDPM with distribution
//                       coefficient 0: nothing is passed on to other bridges);
//   particle-wall:      all of V back to the particle.
// A particle removed from the simulation (discharged) ruptures its bridges
// first: its half (all, for a wall bridge) leaves with it. A wall that is
// switched off (the gate) ruptures its bridges: all back to the particles.
//
// Several bridges forming on one particle in the same step all see its film
// at the start of the step; if together they ask for more than the film, each
// gets its request scaled by film / (sum of the requests), so the film ends at
// zero (never below: the engine takes min(scaled request, what is left)).
// The bridge's force in the step it forms uses the unscaled request; from the
// next step on, its own (final) volume.
//
// V_max is contact.bridge_volume: it also sets the neighbour reach D_c(V_max),
// which bounds every bridge's rupture distance.
#pragma once

#include <algorithm>

namespace wetsilo {

/// Liquid a forming bridge takes from each side (m^3).
struct LiquidIntake {
  double from_i = 0.0;
  double from_j = 0.0;
  [[nodiscard]] double total() const { return from_i + from_j; }
};

struct LiquidMigration {
  double max_bridge_volume = 0.0;    ///< V_max (m^3)
  double liquid_per_particle = 0.0;  ///< initial film of every particle (m^3)

  /// Particle-particle bridge from films f_i, f_j (>= 0).
  [[nodiscard]] LiquidIntake pair_intake(double f_i, double f_j) const {
    const double sum = f_i + f_j;
    if (!(sum > 0.0)) return {};
    if (sum <= max_bridge_volume) return {f_i, f_j};
    const double a = std::min(max_bridge_volume * (f_i / sum), f_i);
    return {a, std::min(max_bridge_volume - a, f_j)};
  }
  /// Particle-wall bridge from the particle's film f_i.
  [[nodiscard]] LiquidIntake wall_intake(double f_i) const { return {std::min(f_i, max_bridge_volume), 0.0}; }
  /// Rupture of a pair bridge of volume v: what goes back to i (j gets v minus it).
  [[nodiscard]] static double pair_return_to_i(double v) { return 0.5 * v; }
};

}  // namespace wetsilo
