// The one contact pipeline every law goes through (DESIGN lessons 1-3):
//
//   cohesion.update   -> bridge forms/ruptures, bond state, attraction
//   apart & unbonded  -> only the attraction acts; tangential spring cleared
//   normal            -> k_n u + c_n v_n (clipped at 0 unless bonded)
//   tangential        -> incremental spring turned with the contact
//   bond failure      -> an intact bond breaks on tension or shear strength
//   Coulomb           -> |F_t| <= mu (F_n,mech + attraction)
//
// A model is LinearSpringDashpot + one cohesion law, composed as a value; the
// engine's loop is a template over the model, resolved once outside the loop.
#pragma once

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "wetsilo/contact/geometry.hpp"
#include "wetsilo/contact/history.hpp"
#include "wetsilo/contact/laws/cohesion.hpp"
#include "wetsilo/contact/laws/linear.hpp"

namespace wetsilo {

/// True for cohesion laws whose bridges take liquid from the particles' films.
template <class Law>
constexpr bool migrates_liquid_v = requires { requires Law::migrates_liquid; };

template <class CohesionLaw>
struct ContactModel {
  static constexpr bool migrates_liquid = migrates_liquid_v<CohesionLaw>;
  /// False when no law state survives a separation: the engine may then skip
  /// an entry out of reach without looking at its flags.
  static constexpr bool keeps_flags = !std::is_same_v<CohesionLaw, NoCohesion>;
  LinearSpringDashpot dry;
  CohesionLaw cohesion;

  /// Largest surface gap at which this model may still act on a pair.
  [[nodiscard]] double reach() const { return cohesion.reach(dry.normal_stiffness); }

  ContactForce force(const ContactGeometry& g, ContactHistory& h, ContactEvents& ev) const {
    return force(g, h, ev, dry.dashpots());
  }
  /// The same with the dashpot factors given (dry.dashpots(): the engine's
  /// loop computes them once per pass).
  ContactForce force(const ContactGeometry& g, ContactHistory& h, ContactEvents& ev,
                     const LinearSpringDashpot::Dashpots& dp) const {
    Cohesion c = cohesion.update(g, h, ev);
    if (g.gap > 0.0 && !c.bonded) {
      h.shear = {};
      return {-c.adhesion, {}};
    }
    double fn = dry.normal_force(g, dp);
    if (!c.bonded) fn = std::max(fn, 0.0);
    Tangent ft = dry.tangential_trial(g, h, dp);
    if (c.bonded) {
      if (!cohesion.breaks(fn, magnitude(h.shear), h, ev)) return {fn, ft};
      fn = std::max(fn, 0.0);
      if (g.gap > 0.0) {  // broke while apart: nothing is left of the contact
        h.shear = {};
        return {0.0, {}};
      }
    }
    // The limit grows with the attraction (eq. 7); a repulsive viscous term never makes it negative.
    ft = LinearSpringDashpot::coulomb(ft, dry.friction * std::max(fn + c.adhesion, 0.0), h);
    return {fn - c.adhesion, ft};
  }
};

}  // namespace wetsilo
