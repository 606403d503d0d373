// A contact law added in the test tree alone (docs/architecture.md, "Adding
// a law"): this file, and one line in tests/CMakeLists.txt that builds it as
// its own test program. Nothing in src/ names it, yet a config selects it by
// keyword, the config reader checks its key, a silo runs with it, pictures
// and checkpoints name it, and the engine's force pass is instantiated for it
// here.
//
// The law: a constant attraction F_a between surfaces in contact, once
// wetting starts (a crude adhesion, chosen because its static equilibrium is
// analytic: a disk resting on a floor overlaps it by (m g + F_a) / k_n).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string_view>

#include "support/silo_fixture.hpp"
#include "wetsilo/contact/law_concept.hpp"
#include "wetsilo/core/constants.hpp"
#include "wetsilo/silo/experiment.hpp"
#include "wetsilo/sim/law_engine_impl.hpp"

namespace wetsilo {
namespace {

struct ConstantAdhesion {
  static constexpr std::string_view keyword = "test_constant_adhesion";
  static constexpr std::string_view description = "a constant attraction F_a between touching surfaces (a test's law)";
  static constexpr bool wet = true;
  static constexpr std::uint32_t live_flags = 0;  // nothing survives a separation
  static constexpr std::array<LawKey, 1> keys{{{"adhesion_force", ""}}};
  double force = 0.0;  ///< F_a (N)
  bool active = false;

  static ConstantAdhesion read(LawParams& p) {
    ConstantAdhesion a;
    a.force = p.number("adhesion_force", std::nullopt, Range::positive(), "N, F_a");
    return a;
  }
  [[nodiscard]] double reach(double /*normal_stiffness*/) const { return 0.0; }
  Cohesion update(const ContactGeometry& g, ContactHistory&, ContactEvents&) const {
    return {active && g.gap <= 0.0 ? force : 0.0, false};
  }
  template <class H, class E>
  bool breaks(double, double, H&, E&) const {
    return false;
  }
};
static_assert(CohesionLaw<ConstantAdhesion>);

const bool kRegistered = register_law(law_entry<ConstantAdhesion>());  // the one line that adds it

constexpr double kR = 1e-3;

TEST(OwnLaw, TheRegistryKnowsItByItsKeyword) {
  ASSERT_TRUE(kRegistered);
  const LawEntry* e = find_law("test_constant_adhesion");
  ASSERT_NE(e, nullptr);
  EXPECT_TRUE(is_wet_model("test_constant_adhesion"));
  EXPECT_EQ(contact_laws().back().keyword, "test_constant_adhesion");  // after the built-in ones
  EXPECT_THROW(register_law(law_entry<ConstantAdhesion>()), std::invalid_argument);
}

TEST(OwnLaw, ADiskOnAFloorOverlapsItByWeightPlusAdhesionOverStiffness) {
  const double fa = 2e-3;
  ContactSpec spec;
  spec.model = "test_constant_adhesion";
  spec.wet_walls = true;
  spec.params.set("adhesion_force", fa);
  SimulationParams p;
  const double m = 2000.0 * kPi * kR * kR;
  p.dt = 0.02 * contact_period(m, spec.wall.normal_stiffness);
  p.skin = 0.5 * kR;
  Simulation sim(p, make_law(spec));
  EXPECT_EQ(sim.law().keyword(), "test_constant_adhesion");
  sim.add_wall({{-0.05, 0.0}, {0.05, 0.0}, true, true, true, "floor"});
  sim.add_particle({0.0, kR}, kR, m, 0.5);
  sim.initialize();
  sim.start_wetting();
  for (int s = 0; s < 200000 && !(s > 1000 && sim.kinetic_energy() < 1e-22); ++s) sim.step();
  const double overlap = kR - sim.particles().position[0].y;
  const double expected = (m * 9.8 + fa) / spec.wall.normal_stiffness;
  // The overlap at rest here differs from the static value by 2e-4 of itself, dry and wet alike.
  EXPECT_NEAR(overlap, expected, 1e-3 * expected);
  // Without wetting the same disk carries its weight alone.
  Simulation dry(p, make_law(spec));
  dry.add_wall({{-0.05, 0.0}, {0.05, 0.0}, true, true, true, "floor"});
  dry.add_particle({0.0, kR}, kR, m, 0.5);
  dry.initialize();
  for (int s = 0; s < 200000 && !(s > 1000 && dry.kinetic_energy() < 1e-22); ++s) dry.step();
  const double dry_overlap = kR - dry.particles().position[0].y;
  EXPECT_NEAR(dry_overlap, m * 9.8 / spec.wall.normal_stiffness, 1e-3 * expected);
  // What the law adds: F_a / k_n (3 % of the overlap), to 0.1 % of itself.
  const double added = fa / spec.wall.normal_stiffness;
  EXPECT_NEAR(overlap - dry_overlap, added, 1e-3 * added);
}

TEST(OwnLaw, AConfigSelectsItAndTheReaderChecksItsKey) {
  const SiloSpec s = testing::spec_from_toml(testing::small_silo_toml(
      5.0, 1, "[contact]\nmodel = \"test_constant_adhesion\"\nadhesion_force = 1e-4\n"));
  EXPECT_EQ(s.contact.params.number_or("adhesion_force", 0.0), 1e-4);
  const auto error_of = [](const std::string& extra) -> std::string {
    try {
      testing::spec_from_toml(testing::small_silo_toml(5.0, 1, extra));
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_EQ(error_of("[contact]\nmodel = \"test_constant_adhesion\"\nadhesion_force = -1\n"),
            "config error: contact.adhesion_force = -1: expected a value > 0 (N, F_a)");
  EXPECT_EQ(error_of("[contact]\nmodel = \"test_constant_adhesion\"\n"),
            "config error: contact.adhesion_force is missing: expected a value > 0 (N, F_a)");
  EXPECT_EQ(error_of("[contact]\nadhesion_force = 1e-4\n"),
            "config error: contact.adhesion_force is set but contact.model = \"dry\" does not use it (only "
            "test_constant_adhesion do)");
}

TEST(OwnLaw, ASiloRunsWithItAndItsCheckpointNamesIt) {
  const SiloSpec spec = testing::spec_from_toml(testing::small_silo_toml(
      5.0, 2, "[contact]\nmodel = \"test_constant_adhesion\"\nadhesion_force = 1e-5\nwet_walls = true\n"));
  const SiloResult r = run_silo(spec);
  EXPECT_TRUE(r.outcome == "discharged" || r.outcome == "jammed") << r.outcome;
  EXPECT_GT(r.particles, 0u);
  EXPECT_TRUE(r.settled);
  // A checkpoint of a simulation with this law names it; loading it into
  // one of another law says both.
  Simulation own = make_silo_simulation(spec);
  own.add_particle({0.01, 0.05}, kR, 1e-5, 0.5);
  own.initialize();
  BinaryWriter w;
  own.save_state(w);
  SiloSpec dry_spec = spec;
  dry_spec.contact = ContactSpec{};
  Simulation dry = make_silo_simulation(dry_spec);
  BinaryReader rd(w.bytes());
  try {
    dry.load_state(rd);
    ADD_FAILURE() << "a state of another law loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "checkpoint: the contact model \"test_constant_adhesion\" differs from the config's \"dry\"");
  }
}

}  // namespace
}  // namespace wetsilo
