// Liquid migration (contact/laws/liquid_migration.hpp, after MercuryDPM's
// LiquidMigrationWilletInteraction): a bridge takes the films of both
// particles up to V_max when the surfaces touch, ruptures at Lian's
// (1 + theta/2) V^(1/3) of its own volume and gives V/2 back to each; the
// liquid in films + bridges + removed particles stays what came in.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "support/silo_fixture.hpp"
#include "wetsilo/contact/models.hpp"
#include "wetsilo/core/constants.hpp"
#include "wetsilo/files/results.hpp"
#include "wetsilo/sim/dense_box.hpp"
#include "wetsilo/sim/law_engine_impl.hpp"
#include "wetsilo/sim/simulation.hpp"

namespace wetsilo {
namespace {

constexpr double kR = 1e-3;
constexpr double kMass = 2000.0 * kPi * kR * kR * 2.0 * kR;  // disc of thickness 2R

ContactSpec migration_spec(double film, double max_volume) {
  ContactSpec c;
  c.model = "willett";
  c.params.set("bridge_volume", max_volume);
  if (film > 0.0) c.params.set("liquid_per_particle", film);  // none: fixed-volume bridges
  return c;
}

/// The engine made is the one of model M (the registry picked it).
template <class M>
bool is_engine_of(const LawHandle& law) {
  return dynamic_cast<const LawEngineOf<M>*>(&*law) != nullptr;
}

Simulation free_space(const ContactSpec& c) {
  SimulationParams p;
  p.dt = 1e-6;
  p.gravity = {0.0, 0.0};
  p.skin = 0.2 * kR;
  p.sort_every = 0;  // slots stay the ids
  return Simulation(p, make_law(c));
}

const ContactHistory& pair_history(const Simulation& sim, std::size_t owner, std::size_t nth = 0) {
  const ContactList& l = sim.pair_contacts();
  return l.history.at(l.first.at(owner) + nth);
}

double film_sum(const Simulation& sim) {
  double s = 0.0;
  for (double v : sim.particles().liquid) s += v;
  return s;
}

TEST(LiquidMigration, RegistryPicksTheMigratingLawOnlyWithLiquid) {
  EXPECT_TRUE(is_engine_of<WillettMigrationModel>(make_law(migration_spec(1e-13, 1e-12))));
  ContactSpec fixed = migration_spec(0.0, 1e-12);
  EXPECT_TRUE(is_engine_of<WillettModel>(make_law(fixed)));
  EXPECT_EQ(make_law(fixed)->migration().first, nullptr);
  fixed.model = "soulie";
  fixed.params.set("liquid_per_particle", 1e-13);
  EXPECT_TRUE(is_engine_of<SoulieMigrationModel>(make_law(fixed)));
  EXPECT_EQ(make_law(fixed)->migration().first->liquid_per_particle, 1e-13);
  EXPECT_FALSE(ContactModel<CapillaryBridge<WillettCapillary>>::migrates_liquid);
  EXPECT_TRUE(WillettMigrationModel::migrates_liquid);
  EXPECT_FALSE(BondModel::migrates_liquid);
}

// Two particles touch; the bridge takes both films (under V_max), or V_max
// in proportion to the films; the films lose exactly that.
TEST(LiquidMigration, TouchingPairTakesTheRulesAmount) {
  for (const double vmax : {1e-12, 0.6e-12}) {
    const double film = 0.4e-12;
    Simulation sim = free_space(migration_spec(film, vmax));
    sim.add_particle({0.0, 0.0}, kR, kMass, 0.5);
    sim.add_particle({2.0 * kR - 1e-7, 0.0}, kR, kMass, 0.5);
    sim.start_wetting();
    sim.initialize();
    const ContactHistory& h = pair_history(sim, 0);
    ASSERT_TRUE(h.has(ContactHistory::kBridge));
    EXPECT_FALSE(h.has(ContactHistory::kBridgeFormedNow));  // the engine has moved the liquid
    const std::vector<double>& f = sim.particles().liquid;
    if (2.0 * film <= vmax) {
      EXPECT_EQ(h.liquid_volume, 2.0 * film);
      EXPECT_EQ(f[0], 0.0);
      EXPECT_EQ(f[1], 0.0);
    } else {
      const double a = vmax * 0.5;  // equal films: half each
      EXPECT_EQ(h.liquid_volume, vmax);
      EXPECT_EQ(f[0], film - a);
      EXPECT_EQ(f[1], film - (vmax - a));
    }
    EXPECT_EQ(sim.events().bridges_formed, 1u);
    const LiquidTotals t = sim.liquid_totals();
    EXPECT_EQ(t.added, 2.0 * film);
    EXPECT_NEAR(t.total(), t.added, 1e-15 * t.added);
  }
}

struct Rupture {
  double volume = 0.0;          ///< bridge volume before the pull
  double gap_before = 0.0;      ///< gap at the last step the bridge lived
  double gap_at = 0.0;          ///< gap at the step it ruptured
  double films_after = 0.0;
  double added = 0.0;
  std::uint64_t ruptures = 0;
};

// Two touching particles pulled apart at 0.2 m/s each.
Rupture pull_apart(double film, double vmax) {
  Simulation sim = free_space(migration_spec(film, vmax));
  sim.add_particle({0.0, 0.0}, kR, kMass, 0.5);
  sim.add_particle({2.0 * kR - 1e-8, 0.0}, kR, kMass, 0.5);
  sim.start_wetting();
  sim.initialize();
  Rupture r;
  r.volume = pair_history(sim, 0).liquid_volume;
  sim.particles().velocity[0] = {-0.2, 0.0};
  sim.particles().velocity[1] = {0.2, 0.0};
  const auto gap = [&] {
    const Particles& p = sim.particles();
    return norm(p.position[1] - p.position[0]) - p.radius[0] - p.radius[1];
  };
  for (int s = 0; s < 20000 && sim.events().bridges_ruptured == 0; ++s) {
    r.gap_before = gap();
    sim.step();
  }
  r.gap_at = gap();
  r.ruptures = sim.events().bridges_ruptured;
  r.films_after = film_sum(sim);
  r.added = sim.liquid_totals().added;
  EXPECT_EQ(sim.liquid_totals().bridges, 0.0);
  EXPECT_EQ(sim.particles().liquid[0], sim.particles().liquid[1]);  // V/2 each (equal films)
  return r;
}

TEST(LiquidMigration, RuptureAtLianDistanceOfTheBridgeVolumeReturnsTheLiquid) {
  const double film = 0.4e-12;
  const Rupture r = pull_apart(film, 1e-12);
  ASSERT_EQ(r.ruptures, 1u);
  ASSERT_EQ(r.volume, 2.0 * film);
  const double dc = std::cbrt(r.volume);  // theta = 0: D_c = V^(1/3)
  EXPECT_LE(r.gap_before, dc);
  EXPECT_GT(r.gap_at, dc);
  EXPECT_NEAR(r.films_after, r.added, 1e-15 * r.added);
}

TEST(LiquidMigration, LessLiquidRupturesEarlier) {
  const Rupture wet = pull_apart(0.4e-12, 1e-12);   // V = 0.8e-12
  const Rupture damp = pull_apart(0.05e-12, 1e-12);  // V = 0.1e-12
  ASSERT_EQ(wet.ruptures, 1u);
  ASSERT_EQ(damp.ruptures, 1u);
  EXPECT_LT(damp.gap_at, wet.gap_before);  // the small bridge is gone before the large one's distance
  EXPECT_GT(damp.gap_at, std::cbrt(damp.volume));
  EXPECT_LE(damp.gap_before, std::cbrt(damp.volume));
  // Capped at V_max: the rupture distance is V_max's.
  const Rupture capped = pull_apart(0.4e-12, 0.3e-12);
  EXPECT_EQ(capped.volume, 0.3e-12);
  EXPECT_GT(capped.gap_at, std::cbrt(0.3e-12));
  EXPECT_LE(capped.gap_before, std::cbrt(0.3e-12));
  EXPECT_NEAR(capped.films_after, capped.added, 1e-15 * capped.added);
}

// A wet particle A touches three dry neighbours in the same step: each bridge
// asks min(F_A, V_max) of A's film; if together they ask for more than the
// film, each gets its request scaled by F_A / (sum of the requests).
TEST(LiquidMigration, ThreeNeighboursShareTheFilm) {
  const double vmax = 1e-12;
  for (const double film_a : {2.5e-12, 4e-12, 0.9e-12}) {
    Simulation sim = free_space(migration_spec(film_a, vmax));
    const double d = 2.0 * kR - 1e-8;
    sim.add_particle({0.0, 0.0}, kR, kMass, 0.5);  // A, id 0: owner of the three pairs
    sim.add_particle({d, 0.0}, kR, kMass, 0.5);
    sim.add_particle({-d, 0.0}, kR, kMass, 0.5);
    sim.add_particle({0.0, d}, kR, kMass, 0.5);
    for (std::size_t i = 1; i < 4; ++i) sim.particles().liquid[i] = 0.0;  // dry neighbours
    sim.start_wetting();
    sim.initialize();
    const ContactList& l = sim.pair_contacts();
    ASSERT_EQ(l.first[1] - l.first[0], 3u);
    const double request = std::min(film_a, vmax);
    const double share = 3.0 * request > film_a ? film_a / 3.0 : request;
    double in_bridges = 0.0;
    for (std::uint32_t k = l.first[0]; k < l.first[1]; ++k) {
      ASSERT_TRUE(l.history[k].has(ContactHistory::kBridge));
      EXPECT_NEAR(l.history[k].liquid_volume, share, 1e-15 * share);
      in_bridges += l.history[k].liquid_volume;
    }
    const double left = sim.particles().liquid[0];
    EXPECT_GE(left, 0.0);
    EXPECT_NEAR(left, film_a - 3.0 * share, 1e-15 * film_a);
    EXPECT_NEAR(left + in_bridges, film_a, 1e-15 * film_a);
    for (std::size_t i = 1; i < 4; ++i) EXPECT_EQ(sim.particles().liquid[i], 0.0);
  }
}

TEST(LiquidMigration, NoLiquidNoBridgeNoForce) {
  Simulation sim = free_space(migration_spec(1e-13, 1e-12));
  sim.add_particle({0.0, 0.0}, kR, kMass, 0.5);
  sim.add_particle({2.0 * kR + 1e-6, 0.0}, kR, kMass, 0.5);  // apart, within reach
  sim.particles().liquid[0] = 0.0;
  sim.particles().liquid[1] = 0.0;
  sim.start_wetting();
  sim.initialize();
  sim.particles().position[1].x = 2.0 * kR - 1e-9;  // now touching, both dry
  sim.evaluate_forces();
  EXPECT_FALSE(pair_history(sim, 0).has(ContactHistory::kBridge));
  EXPECT_EQ(sim.events().bridges_formed, 0u);
  EXPECT_LT(sim.particles().force[0].x, 0.0);  // only the (repulsive) spring
}

// A dense box with wet walls: many bridges form, stretch and rupture, lists
// are rebuilt and re-sorted, the lid is taken away, particles are removed.
TEST(LiquidMigration, DenseBoxConservesLiquid) {
  DenseBoxSpec b;
  b.count = 400;
  b.speed = 1.0;
  b.seed = 3;
  b.contact = migration_spec(1.5e-12, 0.5e-12);  // room for about six bridges a particle
  b.contact.wet_walls = true;
  Simulation sim = make_dense_box(b);
  sim.initialize();
  sim.start_wetting();
  const double added = sim.liquid_totals().added;
  ASSERT_NEAR(added, 400 * 1.5e-12, 1e-13 * added);  // a sum of 400 films
  double worst = 0.0;
  std::vector<std::pair<ParticleId, double>> removed;
  for (int s = 0; s < 6000; ++s) {
    sim.step();
    if (s == 3000) {  // a removal, then the lid goes before the lists are rebuilt
      sim.remove_if([&](std::size_t i) { return sim.particles().position[i].y > 0.04; }, &removed);
      sim.set_wall_active(sim.walls().size() - 1, false);
    }
    if (s == 4000) {  // the top rows leave, with their films and half their bridges; twice before a rebuild
      sim.remove_if([&](std::size_t i) { return sim.particles().position[i].y > 0.03; }, &removed);
      const std::size_t first = removed.size();
      sim.remove_if([&](std::size_t i) { return sim.particles().position[i].y > 0.02; }, &removed);
      EXPECT_GT(first, 0u);
      EXPECT_GT(removed.size(), first);
    }
    if (s % 50 == 0 || s == 4000) {
      const LiquidTotals t = sim.liquid_totals();
      worst = std::max(worst, std::abs(t.total() - added) / added);
      for (double v : sim.particles().liquid) ASSERT_GE(v, 0.0);
    }
  }
  const LiquidTotals t = sim.liquid_totals();
  worst = std::max(worst, std::abs(t.total() - added) / added);
  std::printf("dense box: %llu bridges formed, %llu ruptured, %zu removed; films %.6g, bridges %.6g, removed %.6g "
              "m^3; worst relative imbalance %.3g\n",
              static_cast<unsigned long long>(sim.events().bridges_formed),
              static_cast<unsigned long long>(sim.events().bridges_ruptured), removed.size(), t.films, t.bridges,
              t.removed, worst);
  EXPECT_GT(sim.events().bridges_formed, 100u);
  EXPECT_GT(sim.events().bridges_ruptured, 50u);
  EXPECT_GT(removed.size(), 0u);
  EXPECT_GT(t.removed, 0.0);
  EXPECT_GT(t.bridges, 0.0);
  EXPECT_LT(worst, 1e-13);
}

TEST(LiquidMigration, ConfigKeyOnlyWithCapillaryLaws) {
  const std::string base = testing::small_silo_toml(5.0, 1);
  const auto error_of = [&](const std::string& extra) -> std::string {
    try {
      testing::spec_from_toml(base + extra);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_EQ(error_of("[contact]\nmodel = \"bridge_linear\"\nmax_bridge_force = 1.0\nrupture_distance = 2e-5\n"
                     "liquid_per_particle = 1e-12\n"),
            "config error: contact.liquid_per_particle is set but contact.model = \"bridge_linear\" does not use it "
            "(only willett, rabinovich, soulie do)");
  EXPECT_EQ(error_of("[contact]\nmodel = \"willett\"\nbridge_volume = 1e-12\nliquid_per_particle = 0\n"),
            "config error: contact.liquid_per_particle = 0: expected a value > 0 (m^3, initial liquid film of "
            "every particle (turns liquid migration on; contact.bridge_volume is then the largest bridge volume))");
  const SiloSpec s = testing::spec_from_toml(
      base + "[contact]\nmodel = \"rabinovich\"\nbridge_volume = 1e-12\nliquid_per_particle = 2e-13\n");
  EXPECT_EQ(s.contact.params.number_or("liquid_per_particle", 0.0), 2e-13);
  EXPECT_TRUE(is_engine_of<RabinovichMigrationModel>(make_law(s.contact)));
  EXPECT_FALSE(testing::spec_from_toml(base + "[contact]\nmodel = \"willett\"\nbridge_volume = 1e-12\n")
                   .contact.params.has("liquid_per_particle"));
}

TEST(LiquidMigration, SummaryAndTimeseriesReportTheLiquid) {
  SiloResult r;
  SiloSpec spec;
  r.rows.resize(1);
  r.rows[0].liquid_films = 3e-12;
  r.rows[0].liquid_bridges = 1e-12;
  EXPECT_EQ(summary_json(r, spec).count("liquid"), 0u);  // not a migrating model: as before
  EXPECT_EQ(timeseries_csv(r).find("liquid"), std::string::npos);
  r.liquid_migration = true;
  r.liquid = {2e-12, 1e-12, 1e-12, 4e-12};
  const auto j = summary_json(r, spec);
  ASSERT_EQ(j.count("liquid"), 1u);
  EXPECT_EQ(j["liquid"]["films_m3"].get<double>(), 2e-12);
  EXPECT_EQ(j["liquid"]["removed_m3"].get<double>(), 1e-12);
  EXPECT_NEAR(j["liquid"]["imbalance_relative"].get<double>(), 0.0, 1e-15);
  const std::string csv = timeseries_csv(r);
  EXPECT_NE(csv.find(",liquid_films_m3,liquid_bridges_m3\n"), std::string::npos);
  EXPECT_NE(csv.find(",3e-12,1e-12\n"), std::string::npos);
}

}  // namespace
}  // namespace wetsilo
