// A contact model as the engine sees it (docs/architecture.md §3, "Adding a cohesion
// law"): one interface, implemented once for every law by LawEngineOf
// (law_engine_impl.hpp), so that Simulation, checkpoints and pictures never
// name a model. The force pass inside is still a template over the model,
// chosen once per pass by one virtual call.
#pragma once

#include <cstdint>
#include <memory>
#include <string_view>
#include <utility>
#include <vector>

#include "wetsilo/contact/history.hpp"
#include "wetsilo/contact/laws/liquid_migration.hpp"
#include "wetsilo/sim/force_pass.hpp"

namespace wetsilo {

class LawEngine {
 public:
  virtual ~LawEngine() = default;
  [[nodiscard]] virtual std::unique_ptr<LawEngine> clone() const = 0;
  /// contact.model's keyword (checkpoints name the model by it).
  [[nodiscard]] virtual std::string_view keyword() const = 0;
  /// The law has a cohesion that wetting switches on.
  [[nodiscard]] virtual bool wet() const = 0;
  /// The law is the dry law, bit for bit, until wetting starts
  /// (contact/law_concept.hpp, dry_until_wet_v).
  [[nodiscard]] virtual bool dry_until_wet() const = 0;
  /// The history flags whose absence from every contact makes the law the
  /// dry law for good once wetting has started (dry_when_unflagged_v: a bond
  /// law that bonds no new contacts, kBonded); 0 for none.
  [[nodiscard]] virtual std::uint32_t spent_without() const = 0;
  /// Wetting bonds every pair (and, with wet walls, wall contact) in contact.
  [[nodiscard]] virtual bool bonds_at_wetting() const = 0;
  /// The cohesion acts on wall contacts once wetting starts.
  [[nodiscard]] virtual bool wet_walls() const = 0;
  /// The history flag of what pictures draw as the law's links, and their name ("bonds"); 0 and "" for none.
  [[nodiscard]] virtual std::uint32_t drawn_flag() const = 0;
  [[nodiscard]] virtual std::string_view drawn_name() const = 0;
  /// Largest surface gap at which the law may act: pairs, walls.
  [[nodiscard]] virtual double pair_reach() const = 0;
  [[nodiscard]] virtual double wall_reach() const = 0;
  /// The same, of the law once spent (cohesion_spent: the dry law, which
  /// acts only on touching surfaces): the lists are then built as the dry
  /// law's, slot order and entries alike.
  [[nodiscard]] virtual double spent_pair_reach() const = 0;
  [[nodiscard]] virtual double spent_wall_reach() const = 0;
  /// The pair and wall rules of a law that moves liquid; nulls otherwise.
  [[nodiscard]] virtual std::pair<const LiquidMigration*, const LiquidMigration*> migration() const = 0;
  /// Switches the cohesion on or off (walls only with wet_walls()).
  virtual void set_wet(bool wet) = 0;
  /// One force pass (force_pass.hpp); returns its events.
  virtual ContactEvents compute_forces(ForcePass& pass, const ForceInputs& in) const = 0;
  /// Per pair entry the normal force (N, + repulsive) its law gives in the
  /// current state, on a copy of the histories; 0 out of reach.
  [[nodiscard]] virtual std::vector<double> pair_normal_forces(const Particles& p, const ContactList& pairs,
                                                               double dt) const = 0;
};

/// A LawEngine held by value: copying clones it.
class LawHandle {
 public:
  LawHandle() = default;
  explicit LawHandle(std::unique_ptr<LawEngine> e) : e_(std::move(e)) {}
  LawHandle(const LawHandle& o) : e_(o.e_ ? o.e_->clone() : nullptr) {}
  LawHandle& operator=(const LawHandle& o) {
    if (this != &o) e_ = o.e_ ? o.e_->clone() : nullptr;
    return *this;
  }
  LawHandle(LawHandle&&) noexcept = default;
  LawHandle& operator=(LawHandle&&) noexcept = default;
  LawEngine* operator->() const { return e_.get(); }
  LawEngine& operator*() const { return *e_; }
  explicit operator bool() const { return e_ != nullptr; }

 private:
  std::unique_ptr<LawEngine> e_;
};

}  // namespace wetsilo
