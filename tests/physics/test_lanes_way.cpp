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
#include "wetsilo/core/constants.hpp"
#include "wetsilo/sim/laws.hpp"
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

// The lanes way evaluates only the entries that can come within reach
// before a particle moves past its bound (the live entries, ForcePass); a
// pair that closes a gap larger than that margin but smaller than half the
// skin must be picked again before it touches, with no rebuild of the lists
// in between. Eight pairs of disks, no gravity, each closing a gap of 0.3 to
// 0.48 of the skin (each disk moves less than a quarter of the skin to
// touch: no rebuild), collide and part; the lanes way must give the rows
// way's bits, and each pair must bounce.
TEST(LanesWay, LiveEntriesFollowApproachesWithinTheSkin) {
  constexpr double kR = 1e-3, kRho = 2000.0;
  const double mass = kRho * kPi * kR * kR;
  const auto run = [&](ForceWay way) {
    ContactSpec spec;
    spec.particle.normal_stiffness = spec.particle.tangential_stiffness = 1e6;
    spec.particle.normal_damping = spec.particle.tangential_damping = 0.3;
    spec.particle.friction = 0.5;
    spec.wall = spec.particle;
    SimulationParams params;
    params.gravity = {0.0, 0.0};
    params.dt = 0.02 * contact_period(mass / 2, 1e6);
    params.skin = 0.5 * kR;
    Simulation sim(params, make_law(spec));
    sim.set_force_way(way);
    for (int k = 0; k < 8; ++k) {
      const double gap = (0.30 + 0.025 * k) * params.skin, y = 10.0 * kR * k;
      sim.add_particle({-kR - 0.5 * gap, y}, kR, mass, 0.5);
      sim.add_particle({kR + 0.5 * gap, y + 0.2 * kR}, kR, mass, 0.5);  // off centre: spin too
    }
    for (std::size_t i = 0; i < sim.particles().size(); ++i)
      sim.particles().velocity[i] = {i % 2 == 0 ? 0.05 : -0.05, 0.0};
    sim.initialize();
    sim.advance(2000, {});
    return sim;
  };
  const Simulation rows = run(ForceWay::rows), lanes = run(ForceWay::lanes);
  const Particles &a = rows.particles(), &b = lanes.particles();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(bits(a.position[i].x), bits(b.position[i].x)) << "particle " << i;
    EXPECT_EQ(bits(a.velocity[i].x), bits(b.velocity[i].x)) << "particle " << i;
    EXPECT_EQ(bits(a.angular_velocity[i]), bits(b.angular_velocity[i])) << "particle " << i;
    // Bounced: the left disk of each pair moves left again.
    if (i % 2 == 0) {
      EXPECT_LT(b.velocity[i].x, 0.0) << "particle " << i;
    }
  }
  EXPECT_EQ(lanes.list_builds(), 1u);  // no rebuild: the live entries alone saw the approaches
}

}  // namespace
}  // namespace wetsilo
