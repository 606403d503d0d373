// The force pass's lanes way (the law four entries at a time, sim/lanes.hpp)
// gives the rows way's bits: a small silo filled, settled, its gate opened
// and discharged with removal, dry and with contact bonds (which break in the
// flow), run once each way; every position, velocity, spin and force, and
// the events, must agree exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "support/silo_fixture.hpp"
#include "wetsilo/core/constants.hpp"
#include "wetsilo/core/rng.hpp"
#include "wetsilo/sim/laws.hpp"
#include "wetsilo/silo/experiment.hpp"
#include "wetsilo/silo/geometry.hpp"
#include "wetsilo/silo/sample.hpp"

namespace wetsilo {
namespace {

std::uint64_t bits(double v) { return std::bit_cast<std::uint64_t>(v); }

Simulation run_silo_way(const SiloSpec& spec, ForceWay way, bool wet_at_gate, bool dry_before_wetting = true,
                        bool dry_when_spent = true) {
  Simulation sim = make_silo_simulation(spec);
  sim.set_force_way(way);
  sim.set_dry_before_wetting(dry_before_wetting);
  sim.set_dry_when_spent(dry_when_spent);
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

// The small silo with polydisperse disks (unequal masses: the other
// sqrt(m_eff) branch) and the contact table `extra`.
SiloSpec poly_silo(const std::string& extra) {
  std::string toml = testing::small_silo_toml(4.0, 9, extra);
  const std::string mono = "radius_max = 0.001\n";
  toml.replace(toml.find(mono), mono.size(), "radius_max = 0.00125\n");
  return testing::spec_from_toml(toml);
}

// Every particle's state and force, the events, the largest overlap and
// the walls' loads of two runs agree bit for bit; some particles left
// through the outlet, and the pile pressed on the walls.
void expect_equal_bits(const Simulation& one, const Simulation& other) {
  const Particles &a = one.particles(), &b = other.particles();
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
  EXPECT_EQ(one.events().bonds_broken, other.events().bonds_broken);
  EXPECT_EQ(one.events().bridges_formed, other.events().bridges_formed);
  EXPECT_EQ(one.events().bridges_ruptured, other.events().bridges_ruptured);
  EXPECT_EQ(bits(one.max_overlap_fraction()), bits(other.max_overlap_fraction()));
  // The walls' loads (the pressure probes read them), entry by entry.
  const WallLoads &la = one.wall_loads(), &lb = other.wall_loads();
  ASSERT_EQ(la.size(), lb.size());
  std::size_t touching = 0;
  for (std::size_t k = 0; k < la.size(); ++k) {
    ASSERT_EQ(bits(la.normal_force[k]), bits(lb.normal_force[k])) << "wall entry " << k;
    ASSERT_EQ(bits(la.force[k].x), bits(lb.force[k].x)) << "wall entry " << k;
    ASSERT_EQ(bits(la.force[k].y), bits(lb.force[k].y)) << "wall entry " << k;
    ASSERT_EQ(bits(la.point[k].x), bits(lb.point[k].x)) << "wall entry " << k;
    ASSERT_EQ(bits(la.point[k].y), bits(lb.point[k].y)) << "wall entry " << k;
    touching += la.normal_force[k] > 0.0 ? 1 : 0;
  }
  EXPECT_GT(touching, 5u);  // the pile presses on the walls
}

void expect_same_bits(const std::string& extra, bool bond, bool bridge = false) {
  const SiloSpec spec = poly_silo(extra);
  const Simulation rows = run_silo_way(spec, ForceWay::rows, bond || bridge);
  const Simulation lanes = run_silo_way(spec, ForceWay::lanes, bond || bridge);
  expect_equal_bits(rows, lanes);
  if (bond) {
    EXPECT_GT(lanes.events().bonds_broken, 0u);
  }
  if (bridge) {  // bridges formed at touch and ruptured in the flow
    EXPECT_GT(lanes.events().bridges_formed, 0u);
    EXPECT_GT(lanes.events().bridges_ruptured, 0u);
  }
}

TEST(LanesWay, DrySiloGivesTheRowsWaysBits) { expect_same_bits("", false); }

TEST(LanesWay, BondedSiloGivesTheRowsWaysBits) {
  expect_same_bits("[contact]\nmodel = \"bond\"\nmax_bridge_force = 0.002\nwetting_start = \"discharge\"\n", true);
}

// The walls wet too: bonds with the walls (they break in the flow, as the
// particles' do) and bridges with the walls, through the lanes' wall law.
TEST(LanesWay, BondedWallsGiveTheRowsWaysBits) {
  expect_same_bits(
      "[contact]\nmodel = \"bond\"\nmax_bridge_force = 0.002\nwetting_start = \"discharge\"\nwet_walls = true\n",
      true);
}

TEST(LanesWay, BridgedWallsGiveTheRowsWaysBits) {
  expect_same_bits(
      "[contact]\nmodel = \"bridge_linear\"\nmax_bridge_force = 0.002\nrupture_distance = 2.0e-5\n"
      "wetting_start = \"discharge\"\nwet_walls = true\n",
      false, true);
}

TEST(LanesWay, LiquidBridgeSiloGivesTheRowsWaysBits) {
  expect_same_bits(
      "[contact]\nmodel = \"bridge_linear\"\nmax_bridge_force = 0.002\nrupture_distance = 2.0e-5\n"
      "wetting_start = \"discharge\"\n",
      false, true);
}

// Until wetting starts, the wet laws run as the dry law
// (SimulationParams::dry_before_wetting): the silo filled and settled that
// way and then wetted at the gate's opening gives the bits of the law's own
// kernel throughout, events included. Fails if a law declared dry until
// wetting acts before it (its lanes bridge made active from the start), or
// if the dry law still runs once wetting has started.
TEST(LanesWay, WetLawsRunAsTheDryLawUntilWetting) {
  for (const std::string& contact :
       {std::string("model = \"bond\"\nmax_bridge_force = 0.002\nwetting_start = \"discharge\"\nwet_walls = true\n"),
        std::string("model = \"bond\"\nmax_bridge_force = 0.002\nwetting_start = \"discharge\"\n"
                    "bond_new_contacts = true\n"),
        std::string("model = \"bridge_linear\"\nmax_bridge_force = 0.002\nrupture_distance = 2.0e-5\n"
                    "wetting_start = \"discharge\"\nwet_walls = true\n"),
        std::string("model = \"willett\"\nrupture_distance = 2.0e-5\nwetting_start = \"discharge\"\n")}) {
    SCOPED_TRACE(contact);
    const SiloSpec spec = poly_silo("[contact]\n" + contact);
    const Simulation own = run_silo_way(spec, ForceWay::automatic, true, false);
    const Simulation dry_first = run_silo_way(spec, ForceWay::automatic, true, true);
    expect_equal_bits(own, dry_first);
    EXPECT_GT(dry_first.events().bonds_broken + dry_first.events().bridges_ruptured, 0u);  // the law acted
  }
}

// Once every bond has broken (and none can form: bond_new_contacts off), the
// bond law runs as the dry law (SimulationParams::dry_when_spent): the same
// bits as the bond law's own kernel to the end, events and wall loads
// included. Fails if the switch comes while a bond is left (a bonded contact
// does not slide, the dry one does), or if it never comes.
TEST(LanesWay, BondLawRunsAsTheDryLawOnceEveryBondIsBroken) {
  for (const std::string& contact :
       {std::string("model = \"bond\"\nmax_bridge_force = 0.0005\nwetting_start = \"discharge\"\n"),
        std::string("model = \"bond\"\nmax_bridge_force = 0.0005\nwetting_start = \"discharge\"\nwet_walls = true\n")}) {
    SCOPED_TRACE(contact);
    const SiloSpec spec = poly_silo("[contact]\n" + contact);
    const Simulation own = run_silo_way(spec, ForceWay::automatic, true, true, false);
    const Simulation spent = run_silo_way(spec, ForceWay::automatic, true, true, true);
    expect_equal_bits(own, spent);
    EXPECT_GT(spent.events().bonds_broken, 0u);
    EXPECT_TRUE(spent.cohesion_spent());
    EXPECT_FALSE(own.cohesion_spent());
    EXPECT_EQ(spent.count_pairs_with(ContactHistory::kBonded), 0u);
  }
  // A law that bonds new contacts is never spent.
  const SiloSpec renewing = poly_silo(
      "[contact]\nmodel = \"bond\"\nmax_bridge_force = 0.0005\nwetting_start = \"discharge\"\nbond_new_contacts = true\n");
  EXPECT_FALSE(run_silo_way(renewing, ForceWay::automatic, true).cohesion_spent());
}

// A spent law runs as the dry law, and its lists are the dry law's: a bond
// law's reach (its normal strength over the stiffness, here 1 mm) is gone
// with its bonds. The loose sample's disks do not touch, so wetting bonds
// none and the law is spent at once; the next build lists the pairs the dry
// law lists, no more. Fails if the lists keep the bond's reach.
TEST(LanesWay, ASpentBondLawListsThePairsOfTheDryLaw) {
  using Pairs = std::set<std::pair<ParticleId, ParticleId>>;
  const auto listed = [](const Simulation& sim) {
    Pairs out;
    const ContactList& l = sim.pair_contacts();
    const std::vector<ParticleId>& id = sim.particles().id;
    for (std::size_t i = 0; i + 1 < l.first.size(); ++i)
      for (std::uint32_t k = l.first[i]; k < l.first[i + 1]; ++k)
        out.insert(std::minmax(id[i], id[l.partner[k]]));
    return out;
  };
  const auto lists = [&](const SiloSpec& spec, bool wet) {
    Simulation sim = make_silo_simulation(spec);
    Rng rng(spec.seed);
    for (const Disk& d : generate_sample(SiloGeometry(spec.geometry), spec.sample, rng))
      sim.add_particle(d.position, d.radius, particle_mass(spec.sample, spec.geometry.thickness, d.radius),
                       inertia_factor(spec.sample));
    sim.initialize();
    const Pairs before = listed(sim);
    if (wet) sim.start_wetting();
    EXPECT_EQ(sim.cohesion_spent(), wet);
    sim.set_wall_active(SiloGeometry::kGate, true);  // built again at the next step
    const std::uint64_t builds = sim.list_builds();
    sim.step();
    EXPECT_EQ(sim.list_builds(), builds + 1);
    return std::pair{before, listed(sim)};
  };
  const auto [dry_before, dry_after] = lists(poly_silo(""), false);
  const auto [bond_before, bond_after] = lists(
      poly_silo("[contact]\nmodel = \"bond\"\nmax_bridge_force = 1000.0\nwetting_start = \"discharge\"\n"), true);
  EXPECT_GT(bond_before.size(), dry_before.size() + 10);  // before wetting: the bond's reach
  EXPECT_EQ(bond_after, dry_after);
}

// A simulation with no walls, the dry linear law (k = 1e6 N/m, damping 0.3,
// friction 0.5), a step of 1/50 of the contact period of two disks of
// `mass`, a skin of half of `radius`, the force way given.
Simulation bare_simulation(ForceWay way, Vec gravity, double mass, double radius) {
  ContactSpec spec;
  spec.particle.normal_stiffness = spec.particle.tangential_stiffness = 1e6;
  spec.particle.normal_damping = spec.particle.tangential_damping = 0.3;
  spec.particle.friction = 0.5;
  spec.wall = spec.particle;
  SimulationParams params;
  params.gravity = gravity;
  params.dt = 0.02 * contact_period(mass / 2, 1e6);
  params.skin = 0.5 * radius;
  Simulation sim(params, make_law(spec));
  sim.set_force_way(way);
  return sim;
}

// Pairs of disks (the left one of each with an even id) run the rows way
// and the lanes way: the same bits, and each pair moving apart at the end.
void expect_pairs_bits_and_parted(const Simulation& rows, const Simulation& lanes) {
  const Particles &a = rows.particles(), &b = lanes.particles();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.id[i], b.id[i]);
    EXPECT_EQ(bits(a.position[i].x), bits(b.position[i].x)) << "particle " << a.id[i];
    EXPECT_EQ(bits(a.position[i].y), bits(b.position[i].y)) << "particle " << a.id[i];
    EXPECT_EQ(bits(a.velocity[i].x), bits(b.velocity[i].x)) << "particle " << a.id[i];
    EXPECT_EQ(bits(a.angular_velocity[i]), bits(b.angular_velocity[i])) << "particle " << a.id[i];
    if (a.id[i] % 2 == 0) {
      EXPECT_LT(b.velocity[i].x, 0.0) << "particle " << a.id[i];  // the left disk moves left
    }
  }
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
    Simulation sim = bare_simulation(way, {0.0, 0.0}, mass, kR);
    for (int k = 0; k < 8; ++k) {
      const double gap = (0.30 + 0.025 * k) * 0.5 * kR, y = 10.0 * kR * k;  // the skin: half a radius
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
  expect_pairs_bits_and_parted(rows, lanes);  // bounced
  EXPECT_EQ(lanes.list_builds(), 1u);  // no rebuild: the live entries alone saw the approaches
}

// The lanes way gathers each particle's sums from its records in 2, 4, 6 or 8
// fixed slots, or, with more than 8 records, from its rows (ForcePass). A
// disk of 3 mm inside a ring of 12 disks of 1 mm (13 records), beside a
// hexagon of 7 equal disks (the centre: 6 records) and a pair (1 each),
// all pressed into overlap and moving: the lanes way must give the rows
// way's bits.
TEST(LanesWay, ManyRecordsGiveTheRowsWaysBits) {
  constexpr double kR = 1e-3, kRho = 2000.0;
  const auto run = [&](ForceWay way) {
    Simulation sim = bare_simulation(way, {0.0, -9.8}, kRho * kPi * kR * kR, kR);
    const auto add = [&](Vec x, double r) { sim.add_particle(x, r, kRho * kPi * r * r, 0.5); };
    add({0.0, 0.0}, 3.0 * kR);
    for (int k = 0; k < 12; ++k) {
      const double a = 2.0 * kPi * k / 12.0, d = 3.96 * kR;
      add({d * std::cos(a), d * std::sin(a)}, kR);
    }
    const Vec hex{20.0 * kR, 0.0};
    add(hex, kR);
    for (int k = 0; k < 6; ++k) {
      const double a = 2.0 * kPi * k / 6.0, d = 1.98 * kR;
      add(hex + Vec{d * std::cos(a), d * std::sin(a)}, kR);
    }
    add({0.0, 20.0 * kR}, kR);
    add({1.97 * kR, 20.0 * kR}, kR);
    Rng rng(7);
    for (std::size_t i = 0; i < sim.particles().size(); ++i) {
      sim.particles().velocity[i] = {0.02 * (rng.uniform() - 0.5), 0.02 * (rng.uniform() - 0.5)};
      sim.particles().angular_velocity[i] = 10.0 * (rng.uniform() - 0.5);
    }
    sim.initialize();
    sim.advance(1500, {});
    return sim;
  };
  const Simulation rows = run(ForceWay::rows), lanes = run(ForceWay::lanes);
  const Particles &a = rows.particles(), &b = lanes.particles();
  ASSERT_EQ(a.size(), 22u);
  ASSERT_EQ(b.size(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.id[i], b.id[i]);
    EXPECT_EQ(bits(a.position[i].x), bits(b.position[i].x)) << "particle " << i;
    EXPECT_EQ(bits(a.position[i].y), bits(b.position[i].y)) << "particle " << i;
    EXPECT_EQ(bits(a.velocity[i].x), bits(b.velocity[i].x)) << "particle " << i;
    EXPECT_EQ(bits(a.angular_velocity[i]), bits(b.angular_velocity[i])) << "particle " << i;
    EXPECT_EQ(bits(a.force[i].y), bits(b.force[i].y)) << "particle " << i;
    EXPECT_EQ(bits(a.torque[i]), bits(b.torque[i])) << "particle " << i;
  }
  // The ring pushed outward by the overlaps: its first disk moved away from the big one.
  const auto slot_of = [&](std::uint64_t id) {
    for (std::size_t i = 0; i < b.size(); ++i)
      if (b.id[i] == id) return i;
    return b.size();
  };
  ASSERT_LT(slot_of(1), b.size());
  EXPECT_GT(norm(b.position[slot_of(1)] - b.position[slot_of(0)]), 3.96 * kR);
}

// Simulation::set_radii (the sample's growth in place, one call a step) is
// set_radius for every slot: eight pairs of disks grown from 0.8 to 1 of
// their radius over 400 steps, each way, touch and push apart to the same
// bits, the lanes way taking the growth through its cut (radius_changes);
// a wrong count or a radius that is not positive and finite is refused,
// the radii left as they were.
TEST(LanesWay, SetRadiiGrowsAsSetRadiusDoes) {
  constexpr double kR = 1e-3, kRho = 2000.0;
  const double mass = kRho * kPi * kR * kR;
  const auto run = [&](bool at_once) {
    Simulation sim = bare_simulation(ForceWay::lanes, {0.0, 0.0}, mass, kR);
    for (int k = 0; k < 8; ++k) {
      const double y = 10.0 * kR * k;
      sim.add_particle({-0.85 * kR - 0.01 * kR * k, y}, 0.8 * kR, mass, 0.5);
      sim.add_particle({0.85 * kR, y + 0.1 * kR}, 0.8 * kR, mass, 0.5);
    }
    sim.initialize();
    std::vector<double> r(sim.particles().size());
    for (int s = 1; s <= 400; ++s) {
      const double f = 0.8 + 0.2 * s / 400.0;
      for (double& v : r) v = f * kR;
      if (at_once) {
        sim.set_radii(r);
      } else {
        for (std::size_t i = 0; i < r.size(); ++i) sim.set_radius(i, r[i]);
      }
      sim.advance(1, {});
    }
    sim.advance(400, {});
    return sim;
  };
  const Simulation one = run(false), all = run(true);
  const Particles &a = one.particles(), &b = all.particles();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(bits(a.radius[i]), bits(b.radius[i])) << "particle " << i;
    EXPECT_EQ(bits(a.position[i].x), bits(b.position[i].x)) << "particle " << i;
    EXPECT_EQ(bits(a.velocity[i].x), bits(b.velocity[i].x)) << "particle " << i;
    EXPECT_EQ(bits(a.angular_velocity[i]), bits(b.angular_velocity[i])) << "particle " << i;
    if (i % 2 == 0) {
      EXPECT_LT(b.velocity[i].x, 0.0) << "particle " << i;  // pushed apart by the growth
    }
  }
  Simulation sim = bare_simulation(ForceWay::lanes, {0.0, 0.0}, mass, kR);
  sim.add_particle({0.0, 0.0}, kR, mass, 0.5);
  sim.add_particle({5.0 * kR, 0.0}, kR, mass, 0.5);
  try {
    sim.set_radii({kR});
    FAIL() << "one radius for two particles was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "Simulation::set_radii: 1 radii for 2 particles");
  }
  EXPECT_THROW(sim.set_radii({kR, 0.0}), std::invalid_argument);
  EXPECT_THROW(sim.set_radii({std::nan(""), kR}), std::invalid_argument);
  EXPECT_EQ(sim.particles().radius[0], kR);
  EXPECT_EQ(sim.particles().radius[1], kR);
}

// While the radii grow (the expansion generation), the lanes way reads each
// entry's radii from the particles, not those it stored at the pick: eight
// pairs of unequal disks (0.8 and 0.6 mm, each growing by a quarter over 400
// steps, each step one set_radii) pressed apart, then 400 steps more, give
// the rows way's bits, and the growth does push them.
TEST(LanesWay, GrowingRadiiGiveTheRowsWaysBits) {
  constexpr double kR = 1e-3, kRho = 2000.0;
  const double mass = kRho * kPi * kR * kR;
  const auto run = [&](ForceWay way) {
    Simulation sim = bare_simulation(way, {0.0, 0.0}, mass, kR);
    for (int k = 0; k < 8; ++k) {
      const double y = 10.0 * kR * k;
      sim.add_particle({-0.7 * kR - 0.01 * kR * k, y}, 0.8 * kR, mass, 0.5);
      sim.add_particle({0.65 * kR, y + 0.1 * kR}, 0.6 * kR, 0.6 * mass, 0.5);
    }
    sim.initialize();
    std::vector<double> r(sim.particles().size());
    for (int s = 1; s <= 400; ++s) {
      const double f = 1.0 + 0.25 * s / 400.0;
      for (std::size_t i = 0; i < r.size(); ++i) r[i] = f * (sim.particles().id[i] % 2 == 0 ? 0.8 : 0.6) * kR;
      sim.set_radii(r);
      sim.advance(1, {});
    }
    sim.advance(400, {});
    return sim;
  };
  const Simulation rows = run(ForceWay::rows), lanes = run(ForceWay::lanes);
  expect_pairs_bits_and_parted(rows, lanes);  // pushed apart by the growth
}

}  // namespace
}  // namespace wetsilo
