// Literature capillary laws as cohesion in the contact pipeline (docs/physics.md §3.4).
//
// The force-gap law is one of contact/bridge/capillary.hpp (Willett et al.
// 2000, Rabinovich et al. 2005, Soulie et al. 2006: formulas and sources
// there), for the two radii of the pair and a fixed bridge volume V. As for
// the paper's bridge: a bridge forms when the surfaces touch, survives
// separation and ruptures beyond the law's rupture distance
// (1 + theta/2) V^(1/3) (Lian et al. 1993); no force without a bridge.
//
// Optional viscous (lubrication) normal force of the liquid, Reynolds'
// squeeze film between spheres (e.g. Pitois et al. 2000; as in LIGGGHTS'
// liquid bridge models):
//   F_v = 6 pi eta R*^2 v_n / s,   s = max(gap, s_min),  R* = R1 R2/(R1+R2),
// repulsive when approaching, attractive when separating; acts while the
// bridge lives. s_min (the cut-off, e.g. surface roughness) keeps it finite.
// A wall is treated as a sphere of the particle's radius (wet walls are off
// by default).
//
// Migrate = true: the bridge volume is not fixed but taken from the two
// particles' liquid films when the bridge forms and given back when it
// ruptures (laws/liquid_migration.hpp: rules and sources). The law then only
// decides and records; the engine moves the liquid between films after the
// force pass (it may write nothing but this contact's history here):
//   formation: kBridge | kBridgeFormedNow, liquid_volume = the request;
//   rupture:   kBridgeRupturedNow, liquid_volume kept until it is returned.
// The force and the rupture distance (1 + theta/2) V^(1/3) use the bridge's
// own V; a bridge without liquid exerts no capillary force. A volume outside
// the range of the fitted law (e.g. Willett's f4 >= 0 for V/R^3 below about
// 1e-8) holds its liquid but exerts no capillary force either.
#pragma once

#include <array>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>

#include "wetsilo/contact/bridge/capillary.hpp"
#include "wetsilo/contact/geometry.hpp"
#include "wetsilo/contact/history.hpp"
#include "wetsilo/contact/laws/cohesion.hpp"
#include "wetsilo/contact/laws/liquid_migration.hpp"
#include "wetsilo/contact/laws/shared_keys.hpp"
#include "wetsilo/contact/bridge/toroidal.hpp"
#include "wetsilo/core/constants.hpp"

namespace wetsilo {

template <class Law, bool Migrate = false>
struct CapillaryBridge {
  static constexpr std::string_view keyword = Law::keyword;
  static constexpr std::string_view description = Law::description;
  static constexpr bool wet = true;
  static constexpr std::uint32_t drawn_flag = ContactHistory::kBridge;
  static constexpr std::string_view drawn_name = "bridges";
  /// The engine moves liquid between films and bridges for this law.
  static constexpr bool migrates_liquid = Migrate;
  static constexpr std::array<LawKey, 7> keys{{{"bridge_volume", ""},
                                               {"rupture_distance", "(instead of bridge_volume)"},
                                               {"surface_tension", ""},
                                               {"contact_angle_deg", ""},
                                               {"liquid_per_particle", ""},
                                               {"viscosity", ""},
                                               {"viscous_cutoff", ""}}};
  double volume = 0.0;           ///< V, liquid volume of one bridge (m^3); V_max when migrating
  double surface_tension = 0.0728;
  double contact_angle = 0.0;    ///< rad
  double viscosity = 0.0;        ///< eta (Pa s); 0: no viscous force
  double viscous_cutoff = 1e-6;  ///< s_min (m)
  bool active = false;
  /// No bridge, film move or viscous force before wetting starts (update() returns {}).
  static constexpr bool dry_until_wet = true;
  LiquidMigration migration;     ///< used when Migrate (migration.max_bridge_volume == volume)

  /// V (or delta_n, V from eq. 8), the liquid, an optional initial film
  /// (liquid migration, then V is the largest bridge), the viscous force.
  /// With the sample's radii known, the law is built for the extreme pairs,
  /// so that values outside its range fail here, not in the run.
  static CapillaryBridge read(LawParams& p)
    requires(!Migrate)
  {
    CapillaryBridge c;
    const LiquidProperties l = read_liquid(p);
    c.surface_tension = l.surface_tension;
    c.contact_angle = l.contact_angle;
    if (!p.has("bridge_volume")) {  // V from delta_n, which is then required
      c.volume = volume_from_rupture_distance(read_rupture_distance(p), c.contact_angle);
      p.record("bridge_volume", c.volume);
    } else {
      c.volume = p.number("bridge_volume", std::nullopt, Range::positive(), "m^3 (or give contact.rupture_distance)");
      if (p.has("rupture_distance"))
        p.fail(fmt::format("{} and {} are both set: give one (they are tied by eq. 8, delta_n = (1 + theta/2) V^(1/3))",
                           p.full_key("bridge_volume"), p.full_key("rupture_distance")));
    }
    c.migration.max_bridge_volume = c.volume;
    if (p.has("liquid_per_particle"))
      c.migration.liquid_per_particle =
          p.number("liquid_per_particle", std::nullopt, Range::positive(),
                   "m^3, initial liquid film of every particle (turns liquid migration on; "
                   "contact.bridge_volume is then the largest bridge volume)");
    c.viscosity = p.number("viscosity", 0.0, Range::non_negative(), "Pa s, 0 = no viscous force");
    c.viscous_cutoff = p.number("viscous_cutoff", 1e-6, Range::positive(), "m, smallest gap of the viscous force");
    if (const LawContext ctx = p.context(); ctx.known()) {
      try {
        for (double r1 : {ctx.radius_min, ctx.radius_max})
          for (double r2 : {ctx.radius_min, ctx.radius_max})
            (void)Law(CapillaryParameters{r1, r2, c.volume, c.surface_tension, c.contact_angle});
      } catch (const std::invalid_argument& e) {
        p.fail(fmt::format("{} = \"{}\" with {} = {} m^3: {}", p.full_key("model"), keyword,
                           p.full_key("bridge_volume"), format_number(c.volume), e.what()));
      }
    }
    return c;
  }
  /// Particles that carry a film make it the migrating law (the engine
  /// registry, sim/laws.cpp, asks).
  using Migrating = CapillaryBridge<Law, true>;
  [[nodiscard]] bool wants_migration() const { return migration.liquid_per_particle > 0.0; }
  [[nodiscard]] Migrating migrating() const
    requires(!Migrate)
  {
    Migrating m;
    m.volume = volume;
    m.surface_tension = surface_tension;
    m.contact_angle = contact_angle;
    m.viscosity = viscosity;
    m.viscous_cutoff = viscous_cutoff;
    m.active = active;
    m.migration = migration;
    return m;
  }

  [[nodiscard]] double rupture_distance() const { return lian_rupture_distance(volume, contact_angle); }
  [[nodiscard]] double reach(double /*normal_stiffness*/) const { return rupture_distance(); }

  /// The law for radii (r1, r2), cached for the last pair of radii seen
  /// (a monodisperse sample builds it once).
  const Law& law(double r1, double r2) const {
    if (!cache_ || r1 != cache_r1_ || r2 != cache_r2_) {
      cache_.emplace(CapillaryParameters{r1, r2, volume, surface_tension, contact_angle});
      cache_r1_ = r1;
      cache_r2_ = r2;
    }
    return *cache_;
  }

  /// Lian's rupture distance of a bridge of volume v >= 0 (0 for no liquid).
  [[nodiscard]] double rupture_distance_of(double v) const { return (1.0 + 0.5 * contact_angle) * std::cbrt(v); }

  Cohesion update(const ContactGeometry& g, ContactHistory& h, ContactEvents& ev) const {
    if (!active) return {};
    if constexpr (Migrate) return update_migrating(g, h, ev);
    const double r2 = g.radius_j > 0.0 ? g.radius_j : g.radius_i;
    if (!h.has(ContactHistory::kBridge)) {
      if (g.gap > 0.0) return {};
      h.set(ContactHistory::kBridge);
      h.liquid_volume = volume;
      ++ev.bridges_formed;
    } else if (g.gap > rupture_distance()) {
      h.clear(ContactHistory::kBridge);
      h.liquid_volume = 0.0;
      ++ev.bridges_ruptured;
      return {};
    }
    double f = law(g.radius_i, r2).force(std::max(g.gap, 0.0));
    if (viscosity > 0.0) f += viscous_force(g, r2);
    return {f, false};
  }

  template <class H, class E>
  bool breaks(double, double, H&, E&) const {
    return false;
  }

 private:
  /// Viscous normal force as an attraction (negative = repulsive, when approaching).
  [[nodiscard]] double viscous_force(const ContactGeometry& g, double r2) const {
    const double rs = g.radius_i * r2 / (g.radius_i + r2);
    const double s = std::max(g.gap, viscous_cutoff);
    return -6.0 * kPi * viscosity * rs * rs * g.normal_speed() / s;
  }

  Cohesion update_migrating(const ContactGeometry& g, ContactHistory& h, ContactEvents& ev) const {
    const bool wall = !(g.radius_j > 0.0);
    const double r2 = wall ? g.radius_i : g.radius_j;
    if (!h.has(ContactHistory::kBridge)) {
      if (g.gap > 0.0) return {};
      const LiquidIntake take = wall ? migration.wall_intake(g.liquid_i) : migration.pair_intake(g.liquid_i, g.liquid_j);
      if (!(take.total() > 0.0)) return {};  // no liquid on either side: no bridge
      h.set(ContactHistory::kBridge | ContactHistory::kBridgeFormedNow);
      h.liquid_volume = take.total();
      ++ev.bridges_formed;
    } else if (g.gap > rupture_distance_of(h.liquid_volume)) {
      h.clear(ContactHistory::kBridge);
      h.set(ContactHistory::kBridgeRupturedNow);  // liquid_volume goes back to the films after the pass
      ++ev.bridges_ruptured;
      return {};
    }
    double f = 0.0;
    if (h.liquid_volume > 0.0) {
      try {
        f = Law(CapillaryParameters{g.radius_i, r2, h.liquid_volume, surface_tension, contact_angle})
                .force(std::max(g.gap, 0.0));
      } catch (const std::invalid_argument&) {
        f = 0.0;  // outside the fitted law's range (see the top of the file)
      }
    }
    if (viscosity > 0.0) f += viscous_force(g, r2);
    return {f, false};
  }

 private:
  mutable std::optional<Law> cache_;
  mutable double cache_r1_ = 0.0, cache_r2_ = 0.0;
};

}  // namespace wetsilo
