// The silo experiment on a small silo: static equilibrium of the settled
// sample, and the two outcomes of a discharge.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "support/silo_fixture.hpp"
#include "wetsilo/core/binary_io.hpp"
#include "wetsilo/core/cpu_time.hpp"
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
    const WallLoads& loads = sim.wall_loads();
    for (std::size_t k = 0; k < wl.size(); ++k) {
      carried += loads.force[k].y / steps;
      if (wl.partner[k] == SiloGeometry::kGate) gate += loads.force[k].y / steps;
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
  // The cost by stretch adds up to the run, and the jam's quiet window is the
  // stretch after the last exit.
  const RunCosts& c = r.costs;
  const double t_end = r.rows.back().time;
  EXPECT_DOUBLE_EQ(c.filling.particle_steps + c.settling.particle_steps + c.discharge.particle_steps +
                       c.after_last_exit.particle_steps,
                   r.particle_steps);
  EXPECT_NEAR(c.filling.simulated_s, r.fill_end_time, 1e-12);
  EXPECT_NEAR(c.settling.simulated_s, r.gate_open_time - r.fill_end_time, 1e-12);
  ASSERT_FALSE(r.exits.empty());
  EXPECT_NEAR(c.discharge.simulated_s, r.exits.back().first, 1e-12);
  EXPECT_NEAR(c.after_last_exit.simulated_s, t_end - r.gate_open_time - r.exits.back().first, 1e-12);
  EXPECT_GE(c.after_last_exit.simulated_s, 0.5);  // jam.quiet_time
  for (const PhaseCost* p : {&c.filling, &c.settling, &c.after_last_exit}) EXPECT_GT(p->cpu_s, 0.0);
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

// What the callbacks that draw and write take (wetsilo run's pictures) is
// counted apart from the stretches: each stretch costs what the experiment
// alone costs, and outputs_cpu_s holds the rest. Callbacks that burn CPU
// (0.3 s at the gate, 2 ms a row) leave the stretches' costs as they are
// without them, and the result bit for bit.
TEST(Silo, TheOutputsCostIsCountedApartFromTheStretches) {
  const SiloSpec spec = testing::spec_from_toml(testing::small_silo_toml(8.0, 5, "[discharge]\nmax_time = 0.05\n"));
  const auto burn = [](double s) {
    const double until = thread_cpu_seconds() + s;
    while (thread_cpu_seconds() < until) {
    }
  };
  SiloCallbacks cb;
  std::size_t rows = 0;
  cb.on_row = [&](const Simulation&, const TimeseriesRow&) {
    ++rows;
    burn(0.002);
  };
  cb.on_gate_open = [&](const Simulation&, const std::vector<Vec>&) { burn(0.3); };
  const double c0 = thread_cpu_seconds();
  const SiloResult drawn = run_silo(spec, cb);
  const double total = thread_cpu_seconds() - c0;
  const SiloResult bare = run_silo(spec);
  const double burned = 0.3 + 0.002 * static_cast<double>(rows);
  ASSERT_EQ(rows, drawn.rows.size());
  EXPECT_GE(drawn.costs.outputs_cpu_s, burned);
  EXPECT_LT(drawn.costs.outputs_cpu_s, burned + 0.1 * total);
  EXPECT_EQ(bare.costs.outputs_cpu_s, 0.0);
  const auto stretches = [](const RunCosts& c) {
    return c.filling.cpu_s + c.settling.cpu_s + c.discharge.cpu_s + c.after_last_exit.cpu_s;
  };
  // Every CPU second of the run is in a stretch or in the outputs (but the
  // placing of the sample, before the first stretch).
  EXPECT_LE(stretches(drawn.costs) + drawn.costs.outputs_cpu_s, total);
  EXPECT_GT(stretches(drawn.costs) + drawn.costs.outputs_cpu_s, 0.9 * total);
  // The gate's 0.3 s is not the settling's (nor 2 ms a row the stretch's):
  // the settling costs what it costs without the callbacks.
  EXPECT_LT(drawn.costs.settling.cpu_s, bare.costs.settling.cpu_s + 0.15);
  EXPECT_LT(stretches(drawn.costs), stretches(bare.costs) + 0.5 * burned);
  EXPECT_EQ(drawn.costs.settling.particle_steps, bare.costs.settling.particle_steps);
  EXPECT_EQ(drawn.costs.discharge.particle_steps, bare.costs.discharge.particle_steps);
  ASSERT_EQ(drawn.rows.size(), bare.rows.size());
  for (std::size_t i = 0; i < drawn.rows.size(); ++i) EXPECT_EQ(drawn.rows[i].kinetic_energy, bare.rows[i].kinetic_energy);
}

// sample.generation = "expansion": the disks are placed at reduced radii in
// the region they fill at expansion_porosity and grown in place without
// gravity; they must end at their drawn radii (the mass is the drawn disk's
// throughout) and never fall as the loose cloud of "fall" does.
TEST(Silo, ExpansionGrowsTheSampleInPlace) {
  const std::string common = "[discharge]\nmax_time = 0.01\n";
  const SiloSpec fall = testing::spec_from_toml(testing::small_silo_toml(5.0, 3, common));
  const SiloSpec grow = testing::spec_from_toml(
      testing::small_silo_toml(5.0, 3, "generation = \"expansion\"\nexpansion_time = 0.1\n" + common));
  ASSERT_EQ(grow.sample.generation, "expansion");
  EXPECT_NEAR(expansion_scale(grow.sample), std::sqrt(0.35 / (1.0 - grow.sample.expansion_porosity)), 1e-15);
  EXPECT_EQ(expansion_scale(fall.sample), 1.0);

  bool checked = false;
  SiloCallbacks cb;
  cb.on_gate_open = [&](const Simulation& sim, const std::vector<Vec>&) {
    const Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      EXPECT_EQ(p.radius[i], grow.sample.radius_min);
      EXPECT_EQ(p.mass[i], particle_mass(grow.sample, grow.geometry.thickness, p.radius[i]));
    }
    checked = true;
  };
  const SiloResult g = run_silo(grow, cb), f = run_silo(fall);
  ASSERT_TRUE(checked);
  EXPECT_TRUE(g.settled);
  // Filling ends at the first row at or after the growth.
  EXPECT_GE(g.fill_end_time, 0.1);
  EXPECT_LT(g.fill_end_time, 0.1 + 1.5 * grow.output_interval);
  EXPECT_GE(g.gate_open_time, grow.settle.min_time);
  const auto filling_peak = [](const SiloResult& r) {
    double ke = 0.0;
    for (const TimeseriesRow& row : r.rows)
      if (row.phase == Phase::filling) ke = std::max(ke, row.kinetic_energy);
    return ke;
  };
  // No fall: the growth stirs the disks far less than the drop of "fall".
  EXPECT_LT(filling_peak(g), 0.05 * filling_peak(f)) << filling_peak(g) << " vs " << filling_peak(f);
  EXPECT_GT(g.settled_porosity, 0.1);
  EXPECT_LT(g.settled_porosity, 0.3);
}


// Every field of two results that run_silo_group promises alike (all but the
// wall-clock and cost fields and shared_from / shared_at).
void expect_same_result(const SiloResult& a, const SiloResult& b) {
  EXPECT_EQ(a.outcome, b.outcome);
  EXPECT_EQ(a.discharged, b.discharged);
  EXPECT_EQ(a.discharged_mass, b.discharged_mass);
  EXPECT_EQ(a.gate_open_time, b.gate_open_time);
  EXPECT_EQ(a.settled_porosity, b.settled_porosity);
  EXPECT_EQ(a.discharge_time, b.discharge_time);
  EXPECT_EQ(a.empty_time, b.empty_time);
  EXPECT_EQ(a.flow_rate, b.flow_rate);
  EXPECT_EQ(a.arch.particles, b.arch.particles);
  EXPECT_EQ(a.exits, b.exits);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.particle_steps, b.particle_steps);
  EXPECT_EQ(a.list_builds, b.list_builds);
  EXPECT_EQ(a.events.bonds_broken, b.events.bonds_broken);
  EXPECT_EQ(a.events.bridges_formed, b.events.bridges_formed);
  EXPECT_EQ(a.bonds_end, b.bonds_end);
  EXPECT_EQ(a.bridges_end, b.bridges_end);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t r = 0; r < a.rows.size(); ++r) {
    const TimeseriesRow &x = a.rows[r], &y = b.rows[r];
    EXPECT_EQ(x.time, y.time) << r;
    EXPECT_EQ(x.particles_in_silo, y.particles_in_silo) << r;
    EXPECT_EQ(x.discharged_mass, y.discharged_mass) << r;
    EXPECT_EQ(x.kinetic_energy, y.kinetic_energy) << r;
    EXPECT_EQ(x.pressure, y.pressure) << r;
    EXPECT_EQ(x.bonds, y.bonds) << r;
    EXPECT_EQ(x.bonds_broken, y.bonds_broken) << r;
    EXPECT_EQ(x.bridges, y.bridges) << r;
    EXPECT_EQ(x.bridges_formed, y.bridges_formed) << r;
  }
  ASSERT_EQ(a.probes.size(), b.probes.size());
  for (std::size_t k = 0; k < a.probes.size(); ++k) {
    EXPECT_EQ(a.probes[k].peak, b.probes[k].peak) << k;
    EXPECT_EQ(a.probes[k].peak_time, b.probes[k].peak_time) << k;
  }
}

// Paired samples (SiloSpec::dry_until_gate, run_silo_group): specs that
// differ only from the gate on discharge one sample, made once; each result
// equals the spec's own run_silo bit for bit, the samples are the same, and
// each discharge is its own law's (the 1 N bridges change it).
TEST(Silo, PairedSpecsDischargeOneSampleAsEachWouldAlone) {
  const std::string stages = "[settle]\nmin_time = 0.1\n[jam]\nquiet_time = 0.2\n[discharge]\nmax_time = 0.6\n";
  const SiloSpec dry = testing::spec_from_toml(testing::small_silo_toml(4.0, 9, stages));
  const SiloSpec wet = testing::spec_from_toml(testing::small_silo_toml(
      4.0, 9,
      stages + "[contact]\nmodel = \"bridge_linear\"\nmax_bridge_force = 1.0\nrupture_distance = 2.0e-5\n"
               "dry_until_gate = true\n"));
  const SiloSpec bond = testing::spec_from_toml(testing::small_silo_toml(
      4.0, 9,
      stages + "[contact]\nmodel = \"bond\"\nmax_bridge_force = \"toroidal\"\nrupture_distance = 2.0e-5\n"
               "surface_tension = 0.0728\ndry_until_gate = true\n"));
  ASSERT_TRUE(wet.dry_until_gate);
  EXPECT_TRUE(sample_key(wet) == sample_key(dry));
  EXPECT_TRUE(sample_key(bond) == sample_key(dry));
  std::vector<double> wall;
  const std::vector<SiloResult> group = run_silo_group({dry, wet, bond}, wall);
  ASSERT_EQ(group.size(), 3U);
  ASSERT_EQ(wall.size(), 3U);
  const SiloSpec* specs[] = {&dry, &wet, &bond};
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(specs[i]->contact.model);
    const SiloResult alone = run_silo(*specs[i]);
    const SiloResult& g = group[i];
    EXPECT_GT(wall[i], 0.0);
    expect_same_result(g, alone);
    // One sample: the gate opens on the dry spec's settled pile.
    EXPECT_EQ(g.gate_open_time, group[0].gate_open_time);
    EXPECT_EQ(g.settled_porosity, group[0].settled_porosity);
    EXPECT_EQ(g.fill_height, group[0].fill_height);
  }
  // Before the gate the wet spec's rows are the dry spec's; after it the
  // bridges act (1 N is some 16 disk weights).
  std::size_t before = 0;
  bool differs = false;
  for (std::size_t r = 0; r < group[0].rows.size() && r < group[1].rows.size(); ++r) {
    if (group[0].rows[r].phase != Phase::discharge) {
      EXPECT_EQ(group[1].rows[r].kinetic_energy, group[0].rows[r].kinetic_energy) << r;
      ++before;
    } else {
      differs = differs || group[1].rows[r].kinetic_energy != group[0].rows[r].kinetic_energy;
    }
  }
  EXPECT_GT(before, 10U);
  EXPECT_TRUE(differs);
  EXPECT_GT(group[1].events.bridges_formed, 0U);
  EXPECT_EQ(group[0].events.bridges_formed, 0U);

  // Specs that make their samples otherwise are refused.
  SiloSpec slippery = dry;
  slippery.contact.particle.friction = 0.3;
  std::vector<double> w;
  try {
    (void)run_silo_group({dry, slippery}, w);
    ADD_FAILURE() << "no refusal";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "run_silo_group: spec 1 does not share the sample of spec 0");
  }
  SiloSpec own_law = wet;
  own_law.dry_until_gate = false;
  try {
    (void)run_silo_group({dry, own_law}, w);
    ADD_FAILURE() << "no refusal";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "run_silo_group: spec 1 (contact.model = \"bridge_linear\") is not made dry until the gate");
  }
}

// Shared discharges (run_silo_group): a bond law whose bonds all break in
// the first steps after the gate runs on as the dry law, from the dry
// spec's state; its result is then completed from the dry spec's run, and
// equals its own run to the end (run_silo, and the group without sharing)
// in every field, its bonds broken included. Bonds strong enough to hold
// keep their run apart, and so does a callback that watches the live run.
TEST(Silo, ABondRunWhoseBondsBreakAtOnceSharesTheDryDischarge) {
  const std::string stages = "[settle]\nmin_time = 0.1\n[jam]\nquiet_time = 0.2\n[discharge]\nmax_time = 0.6\n";
  const SiloSpec dry = testing::spec_from_toml(testing::small_silo_toml(4.0, 9, stages));
  const auto bond_of = [&](const std::string& strength) {
    return testing::spec_from_toml(testing::small_silo_toml(
        4.0, 9, stages + "[contact]\nmodel = \"bond\"\nmax_bridge_force = " + strength + "\ndry_until_gate = true\n"));
  };
  const SiloSpec weak = bond_of("1.0e-7"), strong = bond_of("1.0");
  EXPECT_TRUE(future_key(weak) == future_key(dry));
  std::vector<double> wall;
  const std::vector<SiloResult> shared = run_silo_group({dry, weak, strong}, wall);
  const std::vector<SiloResult> apart = run_silo_group({dry, weak, strong}, wall, {}, false);
  ASSERT_EQ(shared.size(), 3U);
  EXPECT_FALSE(shared[0].shared_from.has_value());
  ASSERT_TRUE(shared[1].shared_from.has_value());
  EXPECT_EQ(*shared[1].shared_from, 0U);
  // At one of the first row boundaries after the gate (rows of 2 ms).
  EXPECT_GT(shared[1].shared_at, shared[1].gate_open_time);
  EXPECT_LT(shared[1].shared_at, shared[1].gate_open_time + 0.02);
  EXPECT_FALSE(shared[2].shared_from.has_value());  // its bonds pull: another discharge
  EXPECT_GT(shared[1].events.bonds_broken, 0U);
  EXPECT_GT(shared[2].bonds_end, 0U);
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    EXPECT_FALSE(apart[i].shared_from.has_value());
    expect_same_result(shared[i], apart[i]);
  }
  {
    SCOPED_TRACE("alone");
    expect_same_result(shared[1], run_silo(weak));
  }
  // The shared run simulated only its first rows of discharge.
  EXPECT_LT(shared[1].costs.discharge.simulated_s, 0.02);
  EXPECT_GT(apart[1].costs.discharge.simulated_s + apart[1].costs.after_last_exit.simulated_s, 0.1);
  // A callback at each row sees every row of each run (those before the
  // gate once, in the sample's run): no sharing.
  std::size_t rows_seen = 0;
  SiloCallbacks cb;
  cb.on_row = [&](const Simulation&, const TimeseriesRow&) { ++rows_seen; };
  const std::vector<SiloResult> watched = run_silo_group({dry, weak}, wall, cb);
  EXPECT_FALSE(watched[1].shared_from.has_value());
  expect_same_result(watched[1], apart[1]);
  const auto before_gate = static_cast<std::size_t>(std::count_if(
      watched[0].rows.begin(), watched[0].rows.end(), [](const TimeseriesRow& r) { return r.phase != Phase::discharge; }));
  EXPECT_EQ(rows_seen, watched[0].rows.size() + watched[1].rows.size() - before_gate);
}

// The state a shared discharge compares is the dry law's: a law that is not
// running as the dry law has none.
TEST(Silo, TheDryStateOfALawWithIntactBondsIsRefused) {
  const SiloSpec bond = testing::spec_from_toml(
      testing::small_silo_toml(4.0, 9, "[contact]\nmodel = \"bond\"\nmax_bridge_force = 1.0\n"));
  Simulation sim = make_silo_simulation(bond);
  sim.add_particle({0.0, 0.05}, 0.001, 1e-3, 0.5);
  sim.add_particle({0.0, 0.0519}, 0.001, 1e-3, 0.5);  // overlapping: bonded at wetting
  sim.initialize();
  sim.start_wetting();
  ASSERT_EQ(sim.count_pairs_with(ContactHistory::kBonded), 1U);
  BinaryWriter w;
  try {
    sim.save_state_as_dry(w);
    ADD_FAILURE() << "no refusal";
  } catch (const std::logic_error& e) {
    EXPECT_STREQ(e.what(), "Simulation::save_state_as_dry: the law \"bond\" is not running as the dry law");
  }
}

}  // namespace
}  // namespace wetsilo
