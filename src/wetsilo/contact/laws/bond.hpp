// Contact bond (paper section 2.1; PFC contact bond; docs/physics.md §3.2).
//
// Installed at every particle-particle contact when wetting starts. While
// intact the contact carries tension (the normal spring acts across a gap)
// and does not slide. It breaks when the tensile normal force exceeds the
// normal strength, or the shear force exceeds the shear strength; the contact
// is then dry for good (flag kBondBroken). Strengths = F_cmax by default.
#pragma once

#include <cmath>

#include "wetsilo/contact/geometry.hpp"
#include "wetsilo/contact/history.hpp"
#include "wetsilo/contact/laws/cohesion.hpp"

namespace wetsilo {

struct ContactBond {
  /// An intact bond is seen out of reach (to break it there); a broken one
  /// (kBondBroken) apart is a dry pair apart: nothing (contact/pipeline.hpp).
  static constexpr std::uint32_t live_flags = ContactHistory::kBonded;
  double normal_strength = 0.0;  ///< N, tension at which the bond breaks
  double shear_strength = 0.0;   ///< N, shear force at which the bond breaks
  bool bond_new_contacts = false;
  bool active = false;  ///< wetting has started

  /// A bonded pair separates until the spring's tension reaches the strength.
  [[nodiscard]] double reach(double normal_stiffness) const { return normal_strength / normal_stiffness; }

  Cohesion update(const ContactGeometry& g, ContactHistory& h, ContactEvents&) const {
    if (active && bond_new_contacts && g.gap <= 0.0 && !h.has(ContactHistory::kBonded) &&
        !h.has(ContactHistory::kBondBroken))
      h.set(ContactHistory::kBonded);
    return {0.0, h.has(ContactHistory::kBonded)};
  }

  /// fn: normal force (negative = tension); fs: magnitude of the shear force.
  bool breaks(double fn, double fs, ContactHistory& h, ContactEvents& ev) const {
    if (-fn > normal_strength || fs > shear_strength) {
      h.clear(ContactHistory::kBonded);
      h.set(ContactHistory::kBondBroken);
      ++ev.bonds_broken;
      return true;
    }
    return false;
  }
};

}  // namespace wetsilo
