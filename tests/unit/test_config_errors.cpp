// Bad input stops before the run with a message naming key, value and what
// is allowed (docs/physics.md §7). Each message is checked by its text.
#include <gtest/gtest.h>

#include <string>

#include "support/silo_fixture.hpp"

namespace wetsilo {
namespace {

std::string error_of(const std::string& toml) {
  try {
    testing::spec_from_toml(toml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ConfigErrors, UnknownKeyWithSuggestion) {
  EXPECT_EQ(error_of("[silo]\noutlet_widht = 0.01\n"),
            "config error: unknown key 'silo.outlet_widht' = 0.01 (did you mean 'silo.outlet_width'?)");
  EXPECT_EQ(error_of("[nonsense]\nfoo = 1\n"), "config error: unknown key 'nonsense.foo' = 1");
}

TEST(ConfigErrors, WrongType) {
  EXPECT_EQ(error_of("[silo]\noutlet_width = \"wide\"\n"),
            "config error: silo.outlet_width = \"wide\": expected a number (m), not a string");
  EXPECT_EQ(error_of("[sample]\ncount = 10.5\n"),
            "config error: sample.count = 10.5: expected an integer, not a number");
  EXPECT_EQ(error_of("[contact]\nmodel = 3\n"),
            "config error: contact.model = 3: expected one of \"dry\" | \"bond\" | \"bridge_linear\" | \"willett\" | \"rabinovich\" | \"soulie\", not an integer");
}

TEST(ConfigErrors, OutOfRange) {
  EXPECT_EQ(error_of("[sample]\nradius_min = -0.001\n"),
            "config error: sample.radius_min = -0.001: expected a value > 0 (m)");
  EXPECT_EQ(error_of("[contact]\nfriction = -0.5\n"),
            "config error: contact.friction = -0.5: expected a value >= 0 (Coulomb coefficient)");
  EXPECT_EQ(error_of("[contact]\nnormal_damping = 1.5\n"),
            "config error: contact.normal_damping = 1.5: expected a value in [0, 1) (fraction of critical damping)");
  EXPECT_EQ(error_of("[contact]\nmodel = \"wet\"\n"),
            "config error: contact.model = \"wet\": expected one of \"dry\" | \"bond\" | \"bridge_linear\" | \"willett\" | \"rabinovich\" | \"soulie\"");
}

TEST(ConfigErrors, OutletNarrowerThanAParticle) {
  EXPECT_EQ(error_of("[silo]\noutlet_width = 0.0015\n"),
            "config error: silo.outlet_width = 0.0015: expected at least one particle diameter, "
            "2 x sample.radius_max = 0.002 m");
  EXPECT_EQ(error_of("[sample]\nradius_min = 0.001\nradius_max = 0.0008\n"),
            "config error: sample.radius_max = 0.0008: expected a value >= sample.radius_min = 0.001 m");
}

TEST(ConfigErrors, UnstableTimeStep) {
  // Stiffest mode: tangential with rolling, k_s / (m_pair / 3) for disks;
  // limit 1/omega = sqrt(pi rho R^2 / 2 / 3 / k_s) = sqrt(pi 1e-3 / 3e6) = 3.236e-5 s.
  EXPECT_EQ(error_of("[time]\ndt = 1e-4\n"),
            "config error: time.dt = 0.0001: expected a step <= 3.236e-05 s, the stability limit of the explicit "
            "integrator for these stiffnesses and masses (contact period 0.0001761 s)");
  // A stable one is accepted and used as given.
  EXPECT_EQ(testing::spec_from_toml("[time]\ndt = 1e-5\n").dt, 1e-5);
}

TEST(ConfigErrors, ExpansionKeys) {
  EXPECT_EQ(error_of("[sample]\ngeneration = \"grow\"\n"),
            "config error: sample.generation = \"grow\": expected one of \"fall\" | \"expansion\"");
  EXPECT_EQ(error_of("[sample]\nexpansion_time = 0.1\n"),
            "config error: sample.expansion_time is set but sample.generation = \"fall\" (it applies to "
            "sample.generation = \"expansion\")");
  EXPECT_EQ(error_of("[sample]\ngeneration = \"expansion\"\nexpansion_porosity = 0.5\n"),
            "config error: sample.expansion_porosity = 0.5: expected a value in [0, 0.5) (porosity of the placement "
            "region at the drawn radii)");
  EXPECT_EQ(error_of("[sample]\ngeneration = \"expansion\"\nexpansion_time = 3.0\n"),
            "config error: sample.expansion_time = 3: expected a time < settle.max_time = 2 s (the gate must not "
            "open while the disks grow)");
}

TEST(ConfigErrors, KeysTheModelDoesNotUse) {
  EXPECT_EQ(error_of("[contact]\nmax_bridge_force = 1.0\n"),
            "config error: contact.max_bridge_force is set but contact.model = \"dry\" does not use it (only bond, "
            "bridge_linear do)");
  EXPECT_EQ(error_of("[contact]\nmodel = \"bridge_linear\"\nmax_bridge_force = 1.0\n"),
            "config error: contact.rupture_distance is missing: expected a value > 0 (m, delta_n)");
}

TEST(ConfigErrors, GeometryThatDoesNotClose) {
  EXPECT_EQ(error_of("[silo]\nhopper_angle_deg = 80\nheight = 0.5\n"),
            "config error: silo.hopper_angle_deg = 80: expected an angle whose hopper fits below silo.height = 0.5 m "
            "(this one is 0.6806 m tall)");
}

TEST(ConfigErrors, SyntaxErrorNamesLineAndColumn) {
  try {
    parse_config_text("[silo]\nwidth = = 3\n", "bad.toml");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("config error: bad.toml:2:", 0), 0u) << e.what();
  }
}

TEST(ConfigErrors, OverridesAreTypedAndChecked) {
  toml::table t;
  apply_override(t, "silo.outlet_width=0.008");
  apply_override(t, "contact.model=bond");
  apply_override(t, "sample.count = 200");
  EXPECT_EQ(t["silo"]["outlet_width"].value<double>(), 0.008);
  EXPECT_EQ(t["contact"]["model"].value<std::string>(), "bond");
  EXPECT_EQ(t["sample"]["count"].value<std::int64_t>(), 200);
  try {
    apply_override(t, "silo.outlet_width");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "--set expects key=value (e.g. silo.outlet_width=0.01), got 'silo.outlet_width'");
  }
}

TEST(ConfigErrors, ResolvedConfigHoldsDefaultsAndDerivedValues) {
  ConfigReader r(parse_config_text("seed = 7\n", "t.toml"));
  const SiloSpec s = read_silo_spec(r);
  r.finish();
  const toml::table& res = r.resolved();
  EXPECT_EQ(res["seed"].value<std::int64_t>(), 7);
  EXPECT_EQ(res["silo"]["outlet_width"].value<double>(), 0.01);
  EXPECT_EQ(res["contact"]["model"].value<std::string>(), "dry");
  EXPECT_EQ(res["time"]["dt"].value<double>(), s.dt);
  EXPECT_NEAR(s.dt, 0.02 * 1.7609e-4, 1e-9);  // docs/physics.md §1: dt = t_c / 50
}


// contact.dry_until_gate (a study's paired samples): only for a wet law that
// waits for the gate and keeps its liquid in its bridges.
TEST(ConfigErrors, DryUntilTheGateOnlyWhereTheCohesionWaitsForIt) {
  EXPECT_EQ(error_of("[contact]\nmodel = \"dry\"\ndry_until_gate = true\n"),
            "config error: contact.dry_until_gate is set but contact.model = \"dry\" does not use it (only the wet "
            "models do)");
  EXPECT_EQ(error_of("[contact]\nmodel = \"bridge_linear\"\nmax_bridge_force = 1.0\nrupture_distance = 2.0e-5\n"
                     "wetting_start = \"generation\"\ndry_until_gate = true\n"),
            "config error: contact.dry_until_gate = true cannot hold: contact.wetting_start = \"generation\": the "
            "cohesion acts before the gate opens");
  EXPECT_EQ(error_of("[contact]\nmodel = \"willett\"\nliquid_per_particle = 1.0e-11\nrupture_distance = 2.0e-5\ndry_until_gate = true\n"),
            "config error: contact.dry_until_gate = true cannot hold: contact.model = \"willett\" moves liquid: its "
            "films come with the particles");
  EXPECT_EQ(error_of("[contact]\nmodel = \"bond\"\nmax_bridge_force = 1.0e-3\ndry_until_gate = 1\n"),
            "config error: contact.dry_until_gate = 1: expected true or false, not an integer");
  EXPECT_TRUE(testing::spec_from_toml("[contact]\nmodel = \"bond\"\nmax_bridge_force = 1.0e-3\ndry_until_gate = true\n")
                  .dry_until_gate);
}

}  // namespace
}  // namespace wetsilo
