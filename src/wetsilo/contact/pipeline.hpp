// The one contact pipeline every law goes through (docs/architecture.md):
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
#include <cstdint>

#include "wetsilo/contact/geometry.hpp"
#include "wetsilo/contact/history.hpp"
#include "wetsilo/contact/laws/cohesion.hpp"
#include "wetsilo/contact/laws/linear.hpp"

namespace wetsilo {

/// True for cohesion laws whose bridges take liquid from the particles' films.
template <class Law>
constexpr bool migrates_liquid_v = requires { requires Law::migrates_liquid; };

/// The history flags under which a law must still see an entry out of reach
/// (a living bridge, to rupture it; an intact bond, to break it): an entry
/// out of reach with none of them set gets no force and no change of state
/// from the law (the pipeline's "apart & unbonded" branch), so the engine
/// skips it. A law that does not say: every flag.
template <class Law>
constexpr std::uint32_t live_flags_v = [] {
  if constexpr (requires { Law::live_flags; })
    return std::uint32_t{Law::live_flags};
  else
    return ~std::uint32_t{0};
}();

template <class CohesionLaw>
struct ContactModel {
  using Law = CohesionLaw;
  static constexpr bool migrates_liquid = migrates_liquid_v<CohesionLaw>;
  /// live_flags_v of the law; 0 (no law state survives a separation): the
  /// flag tests fold away and the engine skips every entry out of reach.
  static constexpr std::uint32_t live_flags = live_flags_v<CohesionLaw>;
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
