#include "wetsilo/config/silo_config.hpp"

#include <algorithm>

#include <cmath>

#include <fmt/format.h>

#include "wetsilo/contact/bridge/capillary.hpp"
#include "wetsilo/contact/bridge/toroidal.hpp"
#include "wetsilo/contact/models.hpp"
#include "wetsilo/core/constants.hpp"
#include "wetsilo/config/state_file.hpp"
#include "wetsilo/silo/experiment.hpp"
#include "wetsilo/silo/geometry.hpp"

namespace wetsilo {
namespace {

std::string num(double v) { return fmt::format("{}", v); }

LinearSpringDashpot read_law(ConfigReader& r, const std::string& prefix, const LinearSpringDashpot& def) {
  LinearSpringDashpot l;
  l.normal_stiffness = r.get_double(prefix + "normal_stiffness", def.normal_stiffness, Range::positive(), "N/m");
  l.tangential_stiffness =
      r.get_double(prefix + "tangential_stiffness", def.tangential_stiffness, Range::non_negative(), "N/m");
  l.normal_damping = r.get_double(prefix + "normal_damping", def.normal_damping, {0.0, 1.0, false, true},
                                  "fraction of critical damping");
  l.tangential_damping = r.get_double(prefix + "tangential_damping", def.tangential_damping, {0.0, 1.0, false, true},
                                      "fraction of critical damping");
  l.friction = r.get_double(prefix + "friction", def.friction, Range::non_negative(), "Coulomb coefficient");
  return l;
}

std::vector<std::string> model_keywords() {
  std::vector<std::string> v;
  for (const auto& m : contact_models()) v.emplace_back(m.keyword);
  return v;
}

}  // namespace

SiloSpec read_silo_spec(ConfigReader& r) {
  SiloSpec s;
  s.seed = static_cast<std::uint64_t>(r.get_int("seed", 1, Range::non_negative()));

  auto& g = s.geometry;
  g.height = r.get_double("silo.height", 0.5, Range::positive(), "m");
  g.width = r.get_double("silo.width", 0.25, Range::positive(), "m");
  g.hopper_angle_deg = r.get_double("silo.hopper_angle_deg", 60.0, {0.0, 90.0, false, true}, "degrees from horizontal");
  g.outlet_width = r.get_double("silo.outlet_width", 0.01, Range::positive(), "m");
  g.thickness = r.get_double("silo.thickness", 1.0, Range::positive(), "m, out of plane");

  auto& sa = s.sample;
  sa.source = r.get_choice("sample.source", "random", {"random", "file"});
  if (sa.source == "file") {
    for (const char* k : {"sample.count", "sample.radius_min", "sample.radius_max", "sample.generation_packing",
                          "sample.generation_gap", "sample.generation", "sample.expansion_porosity",
                          "sample.expansion_time"})
      if (r.has(k))
        throw ConfigError(fmt::format("config error: {} is set but sample.source = \"file\" takes the disks from "
                                      "sample.file",
                                      k));
    sa.file = r.get_string("sample.file", std::nullopt, "path of a LAMMPS dump or an 'id x y r' file");
    sa.file_settled = r.get_bool("sample.file_settled", true);
    sa.initial = read_disk_file(sa.file, "sample.file");
    sa.count = sa.initial.size();
    sa.radius_min = sa.radius_max = sa.initial.front().radius;
    for (const auto& d : sa.initial) {
      sa.radius_min = std::min(sa.radius_min, d.radius);
      sa.radius_max = std::max(sa.radius_max, d.radius);
    }
  } else {
    sa.count = static_cast<std::size_t>(r.get_int("sample.count", 1000, Range::closed(1, 1e8)));
    sa.radius_min = r.get_double("sample.radius_min", 1e-3, Range::positive(), "m");
    sa.radius_max = r.get_double("sample.radius_max", sa.radius_min, Range::positive(), "m");
    sa.generation_packing = r.get_double("sample.generation_packing", 0.35, {0.0, 0.5, true, false},
                                         "area fraction (RSA jams near 0.547)");
    sa.generation_gap =
        r.get_double("sample.generation_gap", 0.05, Range::closed(0.0, 1.0), "fraction of radius_min");
    sa.generation = r.get_choice("sample.generation", "fall", {"fall", "expansion"});
    if (sa.generation == "expansion") {
      sa.expansion_porosity = r.get_double("sample.expansion_porosity", 0.20, {0.0, 0.5, false, true},
                                           "porosity of the placement region at the drawn radii");
      sa.expansion_time = r.get_double("sample.expansion_time", 0.15, Range::positive(), "s");
    } else {
      for (const char* k : {"sample.expansion_porosity", "sample.expansion_time"})
        if (r.has(k))
          throw ConfigError(fmt::format("config error: {} is set but sample.generation = \"{}\" (it applies to "
                                        "sample.generation = \"expansion\")",
                                        k, sa.generation));
    }
  }
  if (sa.source == "file") {
    const SiloGeometry geo(g);
    for (std::size_t k = 0; k < sa.initial.size(); ++k)
      if (geo.clearance(sa.initial[k].position) <= 0.0)
        throw ConfigError(fmt::format("config error: sample.file = \"{}\": disk {} at ({}, {}) m is outside the silo",
                                      sa.file, k + 1, num(sa.initial[k].position.x), num(sa.initial[k].position.y)));
  }
  sa.density = r.get_double("sample.density", 2000.0, Range::positive(), "kg/m^3");
  sa.mass_model = r.get_choice("sample.mass_model", "disk", {"disk", "sphere"});

  if (sa.radius_max < sa.radius_min)
    ConfigReader::fail("sample.radius_max", num(sa.radius_max),
                       fmt::format("a value >= sample.radius_min = {} m", num(sa.radius_min)));
  if (g.outlet_width < 2.0 * sa.radius_max)
    ConfigReader::fail("silo.outlet_width", num(g.outlet_width),
                       fmt::format("at least one particle diameter, 2 x sample.radius_max = {} m", num(2 * sa.radius_max)));
  if (g.outlet_width >= g.width)
    ConfigReader::fail("silo.outlet_width", num(g.outlet_width),
                       fmt::format("a value < silo.width = {} m", num(g.width)));
  if (g.width < 4.0 * sa.radius_max)
    ConfigReader::fail("silo.width", num(g.width),
                       fmt::format("at least two particle diameters, 4 x sample.radius_max = {} m", num(4 * sa.radius_max)));
  {
    const SiloGeometry geo(g);
    if (geo.hopper_height >= g.height)
      ConfigReader::fail("silo.hopper_angle_deg", num(g.hopper_angle_deg),
                         fmt::format("an angle whose hopper fits below silo.height = {} m (this one is {:.4g} m tall)",
                                     num(g.height), geo.hopper_height));
  }

  auto& c = s.contact;
  c.model = r.get_choice("contact.model", "dry", model_keywords());
  c.particle = read_law(r, "contact.", LinearSpringDashpot{});
  c.wall = read_law(r, "contact.wall.", c.particle);
  const bool wet = is_wet_model(c.model);
  // A key that the chosen model does not use is an error, not a silent no-op.
  const auto only_for = [&](const char* key, bool used, const char* who) {
    if (!used && r.has(key))
      throw ConfigError(fmt::format("config error: {} is set but contact.model = \"{}\" does not use it (only {} do)",
                                    key, c.model, who));
    return used;
  };
  const bool linear = c.model == "bridge_linear";
  const bool capillary = c.model == "willett" || c.model == "rabinovich" || c.model == "soulie";
  const bool force_model = linear || c.model == "bond";
  // Liquid properties (toroidal F_cmax and the literature laws).
  const bool toroidal = force_model && r.is_string("contact.max_bridge_force");
  if (only_for("contact.surface_tension", toroidal || capillary, "the capillary laws and a toroidal F_cmax"))
    c.surface_tension = r.get_double("contact.surface_tension", 0.0728, Range::positive(), "N/m");
  if (only_for("contact.contact_angle_deg", toroidal || capillary, "the capillary laws and a toroidal F_cmax"))
    c.contact_angle = r.get_double("contact.contact_angle_deg", 0.0, {0.0, 90.0, false, true}, "degrees") * kPi / 180.0;
  if (only_for("contact.rupture_distance", linear || toroidal || capillary, "bridge_linear, the capillary laws and a toroidal F_cmax")) {
    if (!capillary || !r.has("contact.bridge_volume"))
      c.rupture_distance = r.get_double("contact.rupture_distance", std::nullopt, Range::positive(), "m, delta_n");
  }
  if (only_for("contact.max_bridge_force", force_model, "bond and bridge_linear")) {
    if (toroidal) {
      r.get_choice("contact.max_bridge_force", std::nullopt, {"toroidal"});
      // Paper 2.2: F_cmax from eq. 2 for the rupture distance of eq. 8, at the
      // sample's mean radius (one value for all pairs, as in the paper).
      const double radius = 0.5 * (sa.radius_min + sa.radius_max);
      try {
        c.max_bridge_force =
            toroidal_from_rupture_distance(radius, c.rupture_distance, c.surface_tension, c.contact_angle).force;
      } catch (const std::invalid_argument& e) {
        throw ConfigError(fmt::format("config error: contact.max_bridge_force = \"toroidal\": {}", e.what()));
      }
      r.record("contact.max_bridge_force_derived", c.max_bridge_force);
    } else {
      c.max_bridge_force = r.get_double("contact.max_bridge_force", std::nullopt, Range::positive(),
                                        "N, F_cmax, or \"toroidal\" to derive it from contact.rupture_distance");
    }
  }
  if (only_for("contact.rupture_force_fraction", linear, "bridge_linear"))
    c.rupture_fraction =
        r.get_double("contact.rupture_force_fraction", 0.1, Range::closed(0.0, 1.0), "fraction of F_cmax at delta_n");
  if (only_for("contact.bridge_volume", capillary, "the capillary laws")) {
    if (r.has("contact.bridge_volume") || !r.has("contact.rupture_distance")) {
      c.bridge_volume = r.get_double("contact.bridge_volume", std::nullopt, Range::positive(),
                                     "m^3 (or give contact.rupture_distance)");
      if (r.has("contact.rupture_distance"))
        throw ConfigError("config error: contact.bridge_volume and contact.rupture_distance are both set: give one "
                          "(they are tied by eq. 8, delta_n = (1 + theta/2) V^(1/3))");
    } else {
      c.bridge_volume = volume_from_rupture_distance(c.rupture_distance, c.contact_angle);
      r.record("contact.bridge_volume", c.bridge_volume);
    }
  }
  // Liquid migration (laws/liquid_migration.hpp): particles carry a film;
  // contact.bridge_volume is then the largest bridge volume.
  if (only_for("contact.liquid_per_particle", capillary, "the capillary laws") && r.has("contact.liquid_per_particle"))
    c.liquid_per_particle = r.get_double("contact.liquid_per_particle", std::nullopt, Range::positive(),
                                         "m^3, initial liquid film of every particle (turns liquid migration on; "
                                         "contact.bridge_volume is then the largest bridge volume)");
  if (only_for("contact.viscosity", capillary, "the capillary laws"))
    c.viscosity = r.get_double("contact.viscosity", 0.0, Range::non_negative(), "Pa s, 0 = no viscous force");
  if (only_for("contact.viscous_cutoff", capillary, "the capillary laws"))
    c.viscous_cutoff = r.get_double("contact.viscous_cutoff", 1e-6, Range::positive(), "m, smallest gap of the viscous force");
  if (capillary) {
    // Build the law once for the extreme pairs so that bad values fail here.
    try {
      for (double r1 : {sa.radius_min, sa.radius_max})
        for (double r2 : {sa.radius_min, sa.radius_max}) {
          const CapillaryParameters cp{r1, r2, c.bridge_volume, c.surface_tension, c.contact_angle};
          if (c.model == "willett") (void)WillettCapillary(cp);
          if (c.model == "rabinovich") (void)RabinovichCapillary(cp);
          if (c.model == "soulie") (void)SoulieCapillary(cp);
        }
    } catch (const std::invalid_argument& e) {
      throw ConfigError(fmt::format("config error: contact.model = \"{}\" with contact.bridge_volume = {} m^3: {}",
                                    c.model, num(c.bridge_volume), e.what()));
    }
  }
  if (only_for("contact.bond_new_contacts", c.model == "bond", "bond"))
    c.bond_new_contacts = r.get_bool("contact.bond_new_contacts", false);
  if (only_for("contact.wet_walls", wet, "the wet models")) c.wet_walls = r.get_bool("contact.wet_walls", false);
  if (only_for("contact.wetting_start", wet, "the wet models"))
    s.wetting_start = r.get_choice("contact.wetting_start", "discharge", {"generation", "discharge"});

  s.gravity = r.get_double("physics.gravity", 9.8, Range::non_negative(), "m/s^2");

  // Time step: default dt_fraction of the contact period of the lightest pair.
  const double m_min = particle_mass(sa, g.thickness, sa.radius_min);
  const double m_max = particle_mass(sa, g.thickness, sa.radius_max);
  // Extreme radii or densities can under- or overflow the mass (found by the
  // config fuzzer: radius 1e-200 m gave mass 0 and a zero time step).
  if (!(std::isfinite(m_min) && m_min > 0.0))
    ConfigReader::fail("sample.radius_min", num(sa.radius_min),
                       fmt::format("a radius whose particle mass is > 0 (with sample.density = {} kg/m^3 and "
                                   "silo.thickness = {} m it is {:.3g} kg)",
                                   num(sa.density), num(g.thickness), m_min));
  if (!(std::isfinite(m_max) && m_max > 0.0))
    ConfigReader::fail("sample.radius_max", num(sa.radius_max),
                       fmt::format("a radius whose particle mass is finite (with sample.density = {} kg/m^3 and "
                                   "silo.thickness = {} m it is {:.3g} kg)",
                                   num(sa.density), num(g.thickness), m_max));
  const double tc = contact_period(0.5 * m_min, c.particle.normal_stiffness);
  const double dt_max = stable_time_step(m_min, inertia_factor(sa), c.particle, c.wall);
  if (!(std::isfinite(tc) && tc > 0.0 && std::isfinite(dt_max) && dt_max > 0.0))
    ConfigReader::fail("contact.normal_stiffness", num(c.particle.normal_stiffness),
                       fmt::format("stiffnesses and masses that give a finite, positive time step (contact period "
                                   "{:.4g} s, stability limit {:.4g} s)",
                                   tc, dt_max));
  if (r.has("time.dt")) {
    s.dt = r.get_double("time.dt", std::nullopt, Range::positive(), "s");
    if (s.dt > dt_max)
      ConfigReader::fail("time.dt", num(s.dt),
                         fmt::format("a step <= {:.4g} s, the stability limit of the explicit integrator for these "
                                     "stiffnesses and masses (contact period {:.4g} s)",
                                     dt_max, tc));
  } else {
    const double f = r.get_double("time.dt_fraction", 0.02, {0.0, 1.0, true, false}, "of the contact period");
    s.dt = f * tc;
    if (!(s.dt > 0.0))
      ConfigReader::fail("time.dt_fraction", num(f),
                         fmt::format("a fraction that gives a time step > 0 s (contact period {:.4g} s)", tc));
    if (s.dt > dt_max)
      ConfigReader::fail("time.dt_fraction", num(f),
                         fmt::format("a fraction <= {:.4g} (the stability limit {:.4g} s over the contact period "
                                     "{:.4g} s)",
                                     dt_max / tc, dt_max, tc));
    r.record("time.dt", s.dt);
  }
  s.skin = r.get_double("neighbor.skin", 0.5 * sa.radius_max, Range::positive(), "m");
  s.sort_every = static_cast<int>(r.get_int("neighbor.sort_every", 25, Range::closed(0, 1e6)));
  // Not physics: any value gives bit-identical results (tests/physics/test_threads.cpp).
  s.threads = static_cast<int>(r.get_int("parallel.threads", 1, Range::closed(1, 256)));
  s.max_overlap_fraction =
      r.get_double("safety.max_overlap_fraction", 0.25, {0.0, 1.0, true, false}, "of the smaller radius");

  auto& st = s.settle;
  st.min_time = r.get_double("settle.min_time", 0.2, Range::non_negative(), "s");
  st.max_time = r.get_double("settle.max_time", 2.0, Range::positive(), "s");
  st.ke_per_particle = r.get_double("settle.ke_per_particle", 1e-10, Range::positive(), "J");
  st.fill_end_ke_ratio = r.get_double("settle.fill_end_ke_ratio", 0.01, {0.0, 1.0, true, true}, "of the peak");
  if (sa.generation == "expansion" && sa.expansion_time >= st.max_time)
    ConfigReader::fail("sample.expansion_time", num(sa.expansion_time),
                       fmt::format("a time < settle.max_time = {} s (the gate must not open while the disks grow)",
                                   num(st.max_time)));
  if (st.max_time < st.min_time)
    ConfigReader::fail("settle.max_time", num(st.max_time),
                       fmt::format("a value >= settle.min_time = {} s", num(st.min_time)));

  s.discharge.max_time = r.get_double("discharge.max_time", 20.0, Range::positive(), "s");
  s.discharge.removal_depth = r.get_double("discharge.removal_depth", 0.03, Range::positive(), "m below the outlet");
  s.jam.quiet_time = r.get_double("jam.quiet_time", 0.5, Range::positive(), "s");
  s.jam.ke_per_particle = r.get_double("jam.ke_per_particle", 1e-6, Range::positive(), "J");

  auto& p = s.probes;
  p.count = static_cast<std::size_t>(r.get_int("probes.count", 10, Range::closed(1, 1000)));
  p.range = r.get_choice("probes.range", "fill", {"fill", "wall", "custom"});
  p.bin_width = r.get_double("probes.bin_width", 0.5 * sa.radius_min, Range::positive(), "m");
  if (p.range == "custom") {
    const double len = SiloGeometry(g).right_wall_length();
    p.start = r.get_double("probes.start", std::nullopt, Range::closed(0.0, len), "m of arc length from the outlet edge");
    p.end = r.get_double("probes.end", std::nullopt, Range::closed(0.0, len), "m of arc length from the outlet edge");
    if (p.end <= p.start)
      ConfigReader::fail("probes.end", num(p.end), fmt::format("a value > probes.start = {} m", num(p.start)));
  }
  s.output_interval = r.get_double("output.interval", 2e-3, Range::positive(), "s between timeseries rows");
  if (s.output_interval < s.dt)
    ConfigReader::fail("output.interval", num(s.output_interval),
                       fmt::format("a value >= the time step {:.4g} s", s.dt));
  return s;
}

}  // namespace wetsilo
