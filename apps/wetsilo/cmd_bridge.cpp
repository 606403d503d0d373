// wetsilo bridge: the toroidal liquid-bridge calculator (paper eqs. 1-4, 8).
#include "cmd_bridge.hpp"

#include <cmath>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "commands.hpp"
#include "wetsilo/contact/bridge/capillary.hpp"
#include "wetsilo/contact/bridge/toroidal.hpp"
#include "wetsilo/core/constants.hpp"

namespace wetsilo::app {

CLI::App* add_bridge_command(CLI::App& app, BridgeOptions& o) {
  CLI::App* c = app.add_subcommand(
      "bridge", "liquid bridge between two spheres in contact (toroidal model): r, b, suction, force, volume");
  c->add_option("--radius", o.radius, "sphere radius R1 (m)")->required()->check(CLI::PositiveNumber);
  c->add_option("--radius2", o.radius2, "second radius R2 (m); default R1")->check(CLI::PositiveNumber);
  c->add_option("--equivalent-radius", o.equivalent, "how unequal radii combine")
      ->check(CLI::IsMember({"arithmetic", "geometric", "harmonic"}));
  c->add_option("--surface-tension", o.surface_tension, "T (N/m), default water at 20 C")->check(CLI::PositiveNumber);
  c->add_option("--contact-angle-deg", o.contact_angle_deg, "theta (degrees)")->check(CLI::Range(0.0, 89.999));
  auto* a = c->add_option("--half-angle-deg", o.half_angle_deg, "half-filling angle delta (degrees)");
  auto* v = c->add_option("--volume", o.volume, "bridge volume V (m^3)");
  auto* d = c->add_option("--rupture-distance", o.rupture_distance, "rupture distance delta_n (m), eq. 8");
  a->excludes(v)->excludes(d);
  v->excludes(d);
  c->require_option(2, 8);
  return c;
}

int bridge_command(const BridgeOptions& o) {
  if (o.half_angle_deg < 0 && o.volume < 0 && o.rupture_distance < 0) {
    fmt::print(stderr, "wetsilo bridge: give one of --half-angle-deg, --volume, --rupture-distance\n");
    return kExitConfig;
  }
  const double r2 = o.radius2 > 0 ? o.radius2 : o.radius;
  const EquivalentRadius kind = o.equivalent == "geometric" ? EquivalentRadius::geometric
                                : o.equivalent == "harmonic" ? EquivalentRadius::harmonic
                                                             : EquivalentRadius::arithmetic;
  const double R = equivalent_radius(o.radius, r2, kind);
  const double theta = o.contact_angle_deg * kPi / 180.0;
  ToroidalBridge b;
  try {
    if (o.half_angle_deg >= 0)
      b = toroidal_from_half_angle(R, o.half_angle_deg * kPi / 180.0, o.surface_tension, theta);
    else if (o.volume >= 0)
      b = toroidal_from_volume(R, o.volume, o.surface_tension, theta);
    else
      b = toroidal_from_rupture_distance(R, o.rupture_distance, o.surface_tension, theta);
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "wetsilo bridge: {}\n", e.what());
    return kExitConfig;
  }
  fmt::print("toroidal liquid bridge (Zhou & Du 2020 eqs. 1-4, 8; Fisher)\n");
  fmt::print("  equivalent radius R   {:.6g} m ({})\n", R, o.equivalent);
  fmt::print("  surface tension T     {:.6g} N/m, contact angle {:.4g} deg\n", o.surface_tension, o.contact_angle_deg);
  fmt::print("  half-filling angle    {:.8g} rad ({:.6g} deg)\n", b.delta, b.delta * 180.0 / kPi);
  fmt::print("  meniscus radius r     {:.6g} m\n", b.r);
  fmt::print("  neck radius b         {:.6g} m\n", b.b);
  fmt::print("  suction s             {:.6g} Pa\n", b.suction);
  fmt::print("  bridge volume V       {:.6g} m^3\n", b.volume);
  fmt::print("  rupture distance      {:.6g} m (eq. 8)\n", rupture_distance_from_volume(b.volume, theta));
  fmt::print("  force F (= F_cmax)    {:.6g} N\n", b.force);
  fmt::print("  2 pi R T              {:.6g} N (limit delta -> 0)\n", 2.0 * kPi * R * o.surface_tension);
  const CapillaryParameters cp{o.radius, r2, b.volume, o.surface_tension, theta};
  try {
    fmt::print("literature laws at contact, same volume:\n");
    fmt::print("  Willett et al. 2000    {:.6g} N\n", WillettCapillary(cp).force(0.0));
    fmt::print("  Rabinovich et al. 2005 {:.6g} N\n", RabinovichCapillary(cp).force(0.0));
    fmt::print("  Soulie et al. 2006     {:.6g} N\n", SoulieCapillary(cp).force(0.0));
  } catch (const std::invalid_argument& e) {
    fmt::print("  (not applicable: {})\n", e.what());
  }
  return kExitOk;
}

}  // namespace wetsilo::app
