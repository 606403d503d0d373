// The silo experiment on a small silo: static equilibrium of the settled
// sample, and the two outcomes of a discharge.
#include <gtest/gtest.h>

#include "support/silo_fixture.hpp"
#include "wetsilo/silo/experiment.hpp"
#include "wetsilo/silo/geometry.hpp"
#include "wetsilo/silo/sample.hpp"

namespace wetsilo {
namespace {

TEST(Silo, SettledSampleWeightIsCarriedByWallsAndGate) {
  const SiloSpec spec = testing::spec_from_toml(testing::small_silo_toml(5.0, 3));
  Simulation sim = make_silo_simulation(spec);
  Rng rng(spec.seed);
  const SiloGeometry geo(spec.geometry);
  double weight = 0.0;
  for (const Disk& d : generate_sample(geo, spec.sample, rng)) {
    const double m = particle_mass(spec.sample, spec.geometry.thickness, d.radius);
    sim.add_particle(d.position, d.radius, m, inertia_factor(spec.sample));
    weight += m * spec.gravity;
  }
  sim.initialize();
  while (sim.time() < 0.6) sim.step();
  ASSERT_LT(sim.kinetic_energy() / static_cast<double>(sim.particles().size()), spec.settle.ke_per_particle);
  // Average over many steps: a settled packing still rings at its contact
  // frequencies, so one step's wall forces differ from the weight by a few %.
  double carried = 0.0, gate = 0.0;
  const int steps = 20000;
  for (int s = 0; s < steps; ++s) {
    sim.step();
    const ContactList& wl = sim.wall_contacts();
    for (std::size_t k = 0; k < wl.size(); ++k) {
      carried += wl.force[k].y / steps;
      if (wl.partner[k] == SiloGeometry::kGate) gate += wl.force[k].y / steps;
    }
  }
  EXPECT_NEAR(carried / weight, 1.0, 0.01);
  EXPECT_GT(gate, 0.05 * weight);  // the gate carries part of it
  EXPECT_LT(gate, 0.9 * weight);   // and the hopper walls the rest
}

TEST(Silo, SettlesBeforeTheGateOpens) {
  const SiloSpec spec = testing::spec_from_toml(testing::small_silo_toml(5.0, 3, "[discharge]\nmax_time = 0.01\n"));
  const SiloResult r = run_silo(spec);
  EXPECT_TRUE(r.settled);
  EXPECT_LT(r.settled_ke_per_particle, spec.settle.ke_per_particle);
  EXPECT_GE(r.gate_open_time, spec.settle.min_time);
  EXPECT_GT(r.fill_end_time, 0.0);
  EXPECT_LT(r.fill_end_time, r.gate_open_time);
  EXPECT_GT(r.settled_porosity, 0.1);
  EXPECT_LT(r.settled_porosity, 0.35);
}

TEST(Silo, WideOutletEmpties) {
  const SiloSpec spec = testing::spec_from_toml(testing::small_silo_toml(8.0, 11));
  const SiloResult r = run_silo(spec);
  EXPECT_EQ(r.outcome, "discharged");
  EXPECT_EQ(r.discharged, r.particles);
  ASSERT_TRUE(r.flow_rate.has_value());
  EXPECT_GT(*r.flow_rate, 0.0);
  EXPECT_NEAR(r.xi, 8.0, 1e-9);
  // The bottom probe sees the discharge.
  ASSERT_EQ(r.probes.size(), 10u);
  EXPECT_GT(r.probes[0].peak, 0.0);
}

TEST(Silo, NarrowOutletJamsWithAnArch) {
  const SiloSpec spec = testing::spec_from_toml(testing::small_silo_toml(2.0, 11));
  const SiloResult r = run_silo(spec);
  EXPECT_EQ(r.outcome, "jammed");
  EXPECT_LT(r.discharged, r.particles);
  EXPECT_GE(r.arch.particles.size(), 2u);  // at least two disks span a 2-diameter outlet
}

TEST(Silo, SameSeedSameResult) {
  const SiloSpec spec = testing::spec_from_toml(testing::small_silo_toml(8.0, 5));
  const SiloResult a = run_silo(spec), b = run_silo(spec);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    EXPECT_EQ(a.rows[i].kinetic_energy, b.rows[i].kinetic_energy);
    EXPECT_EQ(a.rows[i].pressure, b.rows[i].pressure);
  }
  EXPECT_EQ(a.discharge_time, b.discharge_time);
}

}  // namespace
}  // namespace wetsilo
