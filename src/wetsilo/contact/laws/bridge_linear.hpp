// The paper's user-defined liquid-bridge law (Zhou & Du 2020, section 2.2,
// eqs. 5-7, Fig. 3; docs/physics.md §3.3).
//
//   in contact:  F_n = k_n u_n - F_cmax                        (eq. 5)
//                dF_s = k_s du_s                               (eq. 6)
//                |F_s| <= mu |F_n + F_cmax| + F_cw, F_cw = mu F_cmax   (eq. 7)
//   apart, 0 < g <= delta_n, bridge alive:
//                attraction F_cmax (1 - 0.9 g / delta_n), i.e. linear from
//                F_cmax at touch to 0.1 F_cmax at the rupture distance;
//   g > delta_n: the bridge ruptures; no force until the surfaces touch again.
// A bridge forms only at touch: particles that never touched feel nothing.
// The pipeline's limit mu (F_n,mech + adhesion) is exactly eq. 7 in contact.
#pragma once

#include <array>
#include <string_view>

#include "wetsilo/contact/geometry.hpp"
#include "wetsilo/contact/history.hpp"
#include "wetsilo/contact/laws/cohesion.hpp"
#include "wetsilo/contact/laws/shared_keys.hpp"

namespace wetsilo {

struct LinearBridge {
  static constexpr std::string_view keyword = "bridge_linear";
  static constexpr std::string_view description =
      "the paper's user-defined liquid bridge, linear in the gap (paper 2.2)";
  static constexpr bool wet = true;
  static constexpr std::uint32_t drawn_flag = ContactHistory::kBridge;
  static constexpr std::string_view drawn_name = "bridges";
  static constexpr std::array<LawKey, 5> keys{{{"max_bridge_force", ""},
                                               {"rupture_distance", ""},
                                               {"rupture_force_fraction", ""},
                                               {"surface_tension", kWhenToroidal},
                                               {"contact_angle_deg", kWhenToroidal}}};
  /// F_cmax (a number or "toroidal"), delta_n, and the force left at delta_n.
  static LinearBridge read(LawParams& p) {
    LinearBridge b;
    if (p.is_text("max_bridge_force")) {
      b.max_force = read_max_bridge_force(p, &b.rupture_distance);
    } else {
      b.rupture_distance = read_rupture_distance(p);
      b.max_force = read_max_bridge_force(p);
    }
    b.rupture_fraction =
        p.number("rupture_force_fraction", 0.1, Range::closed(0.0, 1.0), "fraction of F_cmax at delta_n");
    return b;
  }
  /// A living bridge is seen out of reach, to rupture it (contact/pipeline.hpp).
  static constexpr std::uint32_t live_flags = ContactHistory::kBridge;
  /// No bridge forms before wetting starts (update() returns {}).
  static constexpr bool dry_until_wet = true;
  double max_force = 0.0;         ///< F_cmax (N)
  double rupture_distance = 0.0;  ///< delta_n (m)
  double rupture_fraction = 0.1;  ///< force left at delta_n, as a fraction of F_cmax
  bool active = false;            ///< wetting has started

  [[nodiscard]] double reach(double /*normal_stiffness*/) const { return rupture_distance; }

  /// Attraction of a living bridge at gap g (>= 0 apart, < 0 in contact).
  [[nodiscard]] double attraction(double gap) const {
    if (gap <= 0.0) return max_force;
    return max_force * (1.0 - (1.0 - rupture_fraction) * gap / rupture_distance);
  }

  Cohesion update(const ContactGeometry& g, ContactHistory& h, ContactEvents& ev) const {
    if (!active) return {};
    if (h.has(ContactHistory::kBridge)) {
      if (g.gap > rupture_distance) {
        h.clear(ContactHistory::kBridge);
        ++ev.bridges_ruptured;
        return {};
      }
      return {attraction(g.gap), false};
    }
    if (g.gap <= 0.0) {
      h.set(ContactHistory::kBridge);
      ++ev.bridges_formed;
      return {max_force, false};
    }
    return {};
  }

  template <class H, class E>
  bool breaks(double, double, H&, E&) const {
    return false;
  }
};

}  // namespace wetsilo
