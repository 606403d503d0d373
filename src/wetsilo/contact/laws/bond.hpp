// Contact bond (paper section 2.1; PFC contact bond; docs/physics.md §3.2).
//
// Installed at every particle-particle contact when wetting starts. While
// intact the contact carries tension (the normal spring acts across a gap)
// and does not slide. It breaks when the tensile normal force exceeds the
// normal strength, or the shear force exceeds the shear strength; the contact
// is then dry for good (flag kBondBroken). Strengths = F_cmax by default.
#pragma once

#include <array>
#include <cmath>
#include <string_view>

#include "wetsilo/contact/geometry.hpp"
#include "wetsilo/contact/history.hpp"
#include "wetsilo/contact/laws/cohesion.hpp"
#include "wetsilo/contact/laws/shared_keys.hpp"

namespace wetsilo {

struct ContactBond {
  static constexpr std::string_view keyword = "bond";
  static constexpr std::string_view description = "contact bond at every contact when wetting starts (paper 2.1)";
  static constexpr bool wet = true;
  /// Wetting bonds every pair in contact at that moment (sim/simulation.cpp).
  static constexpr bool bonds_at_wetting = true;
  /// What pictures draw as this law's links (pictures/frame_builder.cpp).
  static constexpr std::uint32_t drawn_flag = ContactHistory::kBonded;
  static constexpr std::string_view drawn_name = "bonds";
  static constexpr std::array<LawKey, 5> keys{{{"max_bridge_force", ""},
                                               {"bond_new_contacts", ""},
                                               {"surface_tension", kWhenToroidal},
                                               {"contact_angle_deg", kWhenToroidal},
                                               {"rupture_distance", kWhenToroidal}}};
  /// Strengths = F_cmax (contact.max_bridge_force), normal and shear.
  static ContactBond read(LawParams& p) {
    ContactBond b;
    b.normal_strength = b.shear_strength = read_max_bridge_force(p);
    b.bond_new_contacts = p.flag("bond_new_contacts", false);
    return b;
  }
  /// An intact bond is seen out of reach (to break it there); a broken one
  /// (kBondBroken) apart is a dry pair apart: nothing (contact/pipeline.hpp).
  static constexpr std::uint32_t live_flags = ContactHistory::kBonded;
  /// Bonds exist only once wetting starts (Simulation::start_wetting, or
  /// update() while active): until then this is the dry law.
  static constexpr bool dry_until_wet = true;
  /// A contact without kBonded (never bonded, or broken: kBondBroken) is the
  /// dry law op for op (update() gives {0, false}); with no bond left and
  /// none made, the whole law is the dry law.
  static constexpr bool dry_when_unflagged = true;
  [[nodiscard]] bool makes_flags() const { return bond_new_contacts; }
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
