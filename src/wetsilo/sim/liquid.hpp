// The liquid's bookkeeping for the laws that migrate it (docs/physics.md
// §3.4, contact/laws/liquid_migration.hpp): where each bridge's liquid comes
// from when it forms, where it goes when it ruptures, a wall is switched off
// or a particle leaves, and the budget films + bridges + removed == added.
// One place: Simulation calls it, the laws only record what happened.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "wetsilo/contact/history.hpp"
#include "wetsilo/contact/laws/liquid_migration.hpp"
#include "wetsilo/core/particles.hpp"
#include "wetsilo/neighbor/contact_list.hpp"

namespace wetsilo {

/// Where the liquid is (m^3), for models with liquid migration
/// (contact/laws/liquid_migration.hpp); films + bridges + removed == added
/// up to round-off.
struct LiquidTotals {
  double films = 0.0;    ///< in the films of the particles present
  double bridges = 0.0;  ///< in living bridges (pairs and walls)
  double removed = 0.0;  ///< carried off by removed (discharged) particles
  double added = 0.0;    ///< brought in with the particles' initial films
  [[nodiscard]] double total() const { return films + bridges + removed; }
};

class LiquidBook {
 public:
  /// per_particle: every new particle's initial film (m^3); off: no liquid moves.
  void configure(bool migrating, double per_particle) {
    migrating_ = migrating;
    per_particle_ = per_particle;
  }
  [[nodiscard]] bool migrating() const { return migrating_; }

  /// The newest particle of p gets its initial film.
  void film_new_particle(Particles& p);
  /// A bridge's liquid goes back to its particles: all of it to i for a wall
  /// bridge (j empty), LiquidMigration::pair_return_to_i of it to i and the
  /// rest to j for a pair; the bridge is left holding none.
  static void return_bridge(std::vector<double>& film, ContactHistory& h, std::size_t i,
                            std::optional<std::size_t> j);
  /// After a force pass in which bridges formed or ruptured: formations take
  /// their liquid from the films, ruptures give it back (liquid.cpp).
  void move(const LiquidMigration& pair_rules, const LiquidMigration& wall_rules, Particles& p, ContactList& pairs,
            ContactList& walls);
  /// Wall `wall` is switched off: its bridges rupture.
  void release_wall(std::size_t wall, Particles& p, ContactList& walls, ContactEvents& ev);
  /// Before the particles with keep[i] == 0 leave: their bridges rupture
  /// (a partner that stays gets its share), their films count as removed.
  void release_removed(const std::vector<char>& keep, Particles& p, ContactList& pairs, ContactList& walls,
                       ContactEvents& ev);
  [[nodiscard]] LiquidTotals totals(const Particles& p, const ContactList& pairs, const ContactList& walls) const;

  // The budget's running sums (checkpoints keep them).
  double added = 0.0, removed = 0.0;

 private:
  bool migrating_ = false;
  double per_particle_ = 0.0;
  std::vector<double> start_, scale_;  // scratch of move()
};

}  // namespace wetsilo
