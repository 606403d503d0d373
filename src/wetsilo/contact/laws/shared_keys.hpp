// Parameter keys that several laws read the same way (the laws' read()
// functions call these; contact/law_params.hpp says how reading works).
#pragma once

#include <stdexcept>

#include <fmt/format.h>

#include "wetsilo/contact/bridge/toroidal.hpp"
#include "wetsilo/contact/law_params.hpp"
#include "wetsilo/core/constants.hpp"

namespace wetsilo {

/// The liquid's surface tension (N/m) and contact angle (read in degrees,
/// returned in radians).
struct LiquidProperties {
  double surface_tension = 0.0728;
  double contact_angle = 0.0;
};

inline LiquidProperties read_liquid(LawParams& p) {
  LiquidProperties l;
  l.surface_tension = p.number("surface_tension", 0.0728, Range::positive(), "N/m");
  l.contact_angle = p.number("contact_angle_deg", 0.0, {0.0, 90.0, false, true}, "degrees") * kPi / 180.0;
  return l;
}

/// The rupture distance delta_n (m), required.
inline double read_rupture_distance(LawParams& p) {
  return p.number("rupture_distance", std::nullopt, Range::positive(), "m, delta_n");
}

/// The keys of a toroidal F_cmax (docs/physics.md §3.1), for a law's key list.
inline constexpr std::string_view kWhenToroidal = "with max_bridge_force = \"toroidal\"";

/// F_cmax (N) of the bond and the paper's bridge: a number, or "toroidal":
/// eq. 2 for the rupture distance of eq. 8 at the sample's mean radius (one
/// value for all pairs, as in the paper), recorded as max_bridge_force_derived.
/// rupture_distance: read here for a toroidal F_cmax (required then), else
/// left to the caller.
inline double read_max_bridge_force(LawParams& p, double* rupture_distance = nullptr) {
  if (!p.is_text("max_bridge_force"))
    return p.number("max_bridge_force", std::nullopt, Range::positive(),
                    "N, F_cmax, or \"toroidal\" to derive it from contact.rupture_distance");
  const LiquidProperties l = read_liquid(p);
  const double dn = read_rupture_distance(p);
  if (rupture_distance) *rupture_distance = dn;
  p.choice("max_bridge_force", {"toroidal"});
  const LawContext c = p.context();
  if (!c.known())
    p.fail(fmt::format("{} = \"toroidal\" needs the sample's radii", p.full_key("max_bridge_force")));
  const double radius = 0.5 * (c.radius_min + c.radius_max);
  double f = 0.0;
  try {
    f = toroidal_from_rupture_distance(radius, dn, l.surface_tension, l.contact_angle).force;
  } catch (const std::invalid_argument& e) {
    p.fail(fmt::format("{} = \"toroidal\": {}", p.full_key("max_bridge_force"), e.what()));
  }
  p.record("max_bridge_force_derived", f);
  return f;
}

}  // namespace wetsilo
