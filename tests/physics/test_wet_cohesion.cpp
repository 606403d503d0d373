// Cohesion at the scale of a pile and of a discharge (docs/physics.md §3.3, paper 3.2).
#include <gtest/gtest.h>

#include <algorithm>

#include "support/silo_fixture.hpp"
#include "wetsilo/core/constants.hpp"
#include "wetsilo/core/rng.hpp"
#include "wetsilo/silo/experiment.hpp"

namespace wetsilo {
namespace {

constexpr double kR = 1e-3;

/// A free-standing column of 3 x 12 disks on a floor, nudged sideways;
/// returns the final height of its top over the initial one.
double column_height_ratio(const std::string& model) {
  ContactSpec spec;
  spec.model = model;
  if (model != "dry") spec.params.set("max_bridge_force", 1.0);
  if (model == "bridge_linear") spec.params.set("rupture_distance", 2e-5);
  SimulationParams p;
  const double m = 2000.0 * kPi * kR * kR;
  p.dt = 0.02 * contact_period(0.5 * m, 1e6);
  p.skin = 0.5 * kR;
  Simulation sim(p, make_law(spec));
  sim.add_wall({{-0.05, 0.0}, {0.05, 0.0}, true, true, true, "floor"});
  const double pitch = 2.0 * kR - 1e-7;  // every neighbour just touching
  for (int row = 0; row < 12; ++row)
    for (int col = 0; col < 3; ++col) sim.add_particle({col * pitch, kR - 1e-7 + row * pitch}, kR, m, 0.5);
  Rng rng(42);
  for (auto& v : sim.particles().velocity) v = {rng.uniform(-0.01, 0.01), 0.0};
  sim.initialize();
  sim.start_wetting();
  double top0 = 0.0;
  for (const Vec& x : sim.particles().position) top0 = std::max(top0, x.y);
  while (sim.time() < 0.4) sim.step();
  double top = 0.0;
  for (const Vec& x : sim.particles().position) top = std::max(top, x.y);
  return top / top0;
}

TEST(WetCohesion, WetColumnStandsWhereDryCollapses) {
  const double dry = column_height_ratio("dry");
  const double wet = column_height_ratio("bridge_linear");
  EXPECT_LT(dry, 0.7) << "a dry square stack of disks must fall";
  EXPECT_GT(wet, 0.97) << "F_cmax = 1 N (16 x the weight) holds the column";
}

TEST(WetCohesion, StrongBridgesJamWhereDryFlows) {
  const std::string wet_keys =
      "[contact]\nmodel = \"bridge_linear\"\nmax_bridge_force = 1.0\nrupture_distance = 2e-5\n";
  const SiloResult dry = run_silo(testing::spec_from_toml(testing::small_silo_toml(5.0, 21)));
  const SiloResult wet = run_silo(testing::spec_from_toml(testing::small_silo_toml(5.0, 21, wet_keys)));
  EXPECT_EQ(dry.outcome, "discharged");
  EXPECT_EQ(wet.outcome, "jammed");
  EXPECT_GT(wet.bridges_end, 0u);
  EXPECT_GT(wet.events.bridges_formed, 0u);
}

TEST(WetCohesion, WeakBridgesAreNearlyDry) {
  // F_cmax = 0.0005 N is ~1 % of a disk's weight: the silo still empties.
  const std::string weak =
      "[contact]\nmodel = \"bridge_linear\"\nmax_bridge_force = 0.0005\nrupture_distance = 2e-5\n";
  const SiloResult r = run_silo(testing::spec_from_toml(testing::small_silo_toml(8.0, 21, weak)));
  EXPECT_EQ(r.outcome, "discharged");
  EXPECT_GT(r.events.bridges_ruptured, 0u);
}

TEST(WetCohesion, ToroidalForceIsDerivedAndRecorded) {
  ConfigReader r(parse_config_text(testing::small_silo_toml(5.0, 1,
                                                            "[contact]\nmodel = \"bond\"\nmax_bridge_force = "
                                                            "\"toroidal\"\nrupture_distance = 2e-5\n"),
                                   "t.toml"));
  const SiloSpec s = read_silo_spec(r);
  r.finish();
  const double f = s.contact.params.number_or("max_bridge_force", 0.0);
  EXPECT_NEAR(f, 4.46605865e-4, 1e-11);
  EXPECT_EQ(r.resolved()["contact"]["max_bridge_force_derived"].value<double>(), f);
}

}  // namespace
}  // namespace wetsilo
