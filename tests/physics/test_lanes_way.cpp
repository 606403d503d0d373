// The force pass's lanes way (the law four entries at a time, sim/lanes.hpp)
// gives the rows way's bits: a small silo filled, settled, its gate opened
// and discharged with removal, dry and with contact bonds (which break in the
// flow), run once each way; every position, velocity, spin and force, and
// the events, must agree exactly.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <string>

#include "support/silo_fixture.hpp"
#include "wetsilo/silo/experiment.hpp"
#include "wetsilo/silo/geometry.hpp"
#include "wetsilo/silo/sample.hpp"

namespace wetsilo {
namespace {

std::uint64_t bits(double v) { return std::bit_cast<std::uint64_t>(v); }

Simulation run_silo_way(const SiloSpec& spec, ForceWay way, bool wet_at_gate) {
  Simulation sim = make_silo_simulation(spec);
  sim.set_force_way(way);
  Rng rng(spec.seed);
  for (const Disk& d : generate_sample(SiloGeometry(spec.geometry), spec.sample, rng))
    sim.add_particle(d.position, d.radius, particle_mass(spec.sample, spec.geometry.thickness, d.radius),
                     inertia_factor(spec.sample));
  sim.initialize();
  const auto steps = [&](double t) { return static_cast<std::uint64_t>(t / spec.dt); };
  sim.advance(steps(0.25), {});  // filled and settled with the gate closed
  if (wet_at_gate) sim.start_wetting();
  sim.set_wall_active(SiloGeometry::kGate, false);
  const double below = -spec.discharge.removal_depth;
  for (std::uint64_t n = 0; n < steps(0.1) / 20; ++n) {
    sim.advance(20, {});
    const Particles& p = sim.particles();
    sim.remove_if([&](std::size_t i) { return p.position[i].y < below; });
  }
  return sim;
}

void expect_same_bits(const std::string& extra, bool bond, bool bridge = false) {
  // Polydisperse (unequal masses: the other sqrt(m_eff) branch).
  std::string toml = testing::small_silo_toml(4.0, 9, extra);
  const std::string mono = "radius_max = 0.001\n";
  toml.replace(toml.find(mono), mono.size(), "radius_max = 0.00125\n");
  const SiloSpec spec = testing::spec_from_toml(toml);
  const Simulation rows = run_silo_way(spec, ForceWay::rows, bond || bridge);
  const Simulation lanes = run_silo_way(spec, ForceWay::lanes, bond || bridge);
  const Particles &a = rows.particles(), &b = lanes.particles();
  ASSERT_EQ(a.size(), b.size());
  ASSERT_LT(a.size(), 150u);  // some left through the outlet
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.id[i], b.id[i]);
    ASSERT_EQ(bits(a.position[i].x), bits(b.position[i].x)) << "particle " << a.id[i];
    ASSERT_EQ(bits(a.position[i].y), bits(b.position[i].y)) << "particle " << a.id[i];
    ASSERT_EQ(bits(a.velocity[i].x), bits(b.velocity[i].x)) << "particle " << a.id[i];
    ASSERT_EQ(bits(a.velocity[i].y), bits(b.velocity[i].y)) << "particle " << a.id[i];
    ASSERT_EQ(bits(a.angular_velocity[i]), bits(b.angular_velocity[i])) << "particle " << a.id[i];
    ASSERT_EQ(bits(a.force[i].x), bits(b.force[i].x)) << "particle " << a.id[i];
    ASSERT_EQ(bits(a.torque[i]), bits(b.torque[i])) << "particle " << a.id[i];
  }
  EXPECT_EQ(rows.events().bonds_broken, lanes.events().bonds_broken);
  EXPECT_EQ(rows.events().bridges_formed, lanes.events().bridges_formed);
  EXPECT_EQ(rows.events().bridges_ruptured, lanes.events().bridges_ruptured);
  if (bond) {
    EXPECT_GT(lanes.events().bonds_broken, 0u);
  }
  if (bridge) {  // bridges formed at touch and ruptured in the flow
    EXPECT_GT(lanes.events().bridges_formed, 0u);
    EXPECT_GT(lanes.events().bridges_ruptured, 0u);
  }
  EXPECT_EQ(bits(rows.max_overlap_fraction()), bits(lanes.max_overlap_fraction()));
}

TEST(LanesWay, DrySiloGivesTheRowsWaysBits) { expect_same_bits("", false); }

TEST(LanesWay, BondedSiloGivesTheRowsWaysBits) {
  expect_same_bits("[contact]\nmodel = \"bond\"\nmax_bridge_force = 0.002\nwetting_start = \"discharge\"\n", true);
}

TEST(LanesWay, LiquidBridgeSiloGivesTheRowsWaysBits) {
  expect_same_bits(
      "[contact]\nmodel = \"bridge_linear\"\nmax_bridge_force = 0.002\nrupture_distance = 2.0e-5\n"
      "wetting_start = \"discharge\"\n",
      false, true);
}

}  // namespace
}  // namespace wetsilo
