// A Simulation owns all the state of one DEM run: particles, walls, contact
// model, neighbour lists with contact histories, time. No globals: a study
// runs many side by side (docs/architecture.md).
//
// Time integration is velocity Verlet (as LAMMPS nve/sphere): half kick,
// drift, forces, half kick; the contact forces see the half-step velocities.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "wetsilo/core/binary_io.hpp"
#include "wetsilo/core/particles.hpp"
#include "wetsilo/neighbor/contact_list.hpp"
#include "wetsilo/sim/force_pass.hpp"
#include "wetsilo/sim/law_engine.hpp"
#include "wetsilo/sim/laws.hpp"
#include "wetsilo/sim/liquid.hpp"
#include "wetsilo/sim/simulation_params.hpp"
#include "wetsilo/walls/segment.hpp"

namespace wetsilo {

/// A run that has become unphysical (NaN, excessive overlap): it must stop.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Contact period pi sqrt(m_eff / k) of the linear spring.
double contact_period(double mass_eff, double stiffness);
/// Largest stable step of the explicit integrator for the stiffest contact
/// mode (normal, or tangential with rotation), with a factor 2 margin for
/// several simultaneous contacts. See docs/physics.md §1.
double stable_time_step(double min_mass, double min_radius_inertia_factor, const LinearSpringDashpot& pp,
                        const LinearSpringDashpot& pw);

class Simulation {
 public:
  /// law: from make_law (sim/laws.hpp).
  Simulation(SimulationParams params, LawHandle law);

  /// Adds a particle at rest; returns its stable id. Inertia = factor * m R^2.
  /// With liquid migration it carries the model's initial liquid film.
  ParticleId add_particle(Vec position, double radius, double mass, double inertia_factor);
  /// Sets the radius of the particle in `slot`, its mass and inertia kept (a
  /// sample grown in place: silo/experiment.cpp). A growth uses up the
  /// neighbour skin as a displacement does, so the lists stay valid without a
  /// rebuild: call it at most once per particle between two steps.
  void set_radius(std::size_t slot, double radius);
  /// set_radius for every slot at once: radius[slot] (size() of them).
  void set_radii(const std::vector<double>& radius);
  std::size_t add_wall(Segment s);
  /// Deactivating a wall ruptures its liquid-migration bridges (the liquid
  /// goes back to the particles).
  void set_wall_active(std::size_t wall, bool active);

  /// Threads for the loops from now on (>= 1; the results do not depend on it).
  void set_threads(int threads);
  /// Gravity from the next step on (a sample grown in place grows without it).
  void set_gravity(Vec g) { params_.gravity = g; }
  /// SimulationParams::force_way, from the next force pass on.
  void set_force_way(ForceWay way) { params_.force_way = way; }
  /// SimulationParams::dry_before_wetting, from the next force pass on.
  void set_dry_before_wetting(bool on) { params_.dry_before_wetting = on; }
  /// SimulationParams::dry_when_spent, from the next force pass on.
  void set_dry_when_spent(bool on) {
    params_.dry_when_spent = on;
    update_spent();
  }

  /// Builds the lists and computes the forces of the current state.
  void initialize();
  /// One time step.
  void step();
  /// `count` time steps, calling after_step() after each. The closing half
  /// kick of a step is then given together with the opening half kick of the
  /// next (one sweep over the particles less, the same bits as step()), so
  /// inside after_step the velocities and spins lack it: the hook may read
  /// positions and contact forces (the wall pressure probes), not velocities.
  /// On return the state is complete, as after step().
  void advance(std::uint64_t count, const std::function<void()>& after_step);
  /// Recomputes the forces of the current state without moving anything
  /// (rebuilding the lists first if needed); for benchmarks and tests.
  void evaluate_forces();

  /// Removes the particles for which pred(slot) is true; returns their ids
  /// and masses through `removed`. The lists keep their entries between the
  /// particles that stay, with their histories, and stay valid (what the
  /// skin covers does not change): no rebuild is needed for it.
  template <class Pred>
  void remove_if(Pred pred, std::vector<std::pair<ParticleId, double>>* removed = nullptr);

  /// Replaces the contact law before wetting has started (a sample made with
  /// the dry law, then discharged with a wet one: silo/experiment.cpp,
  /// contact.dry_until_gate). The lists are rebuilt for the new law's reach
  /// at the next step. Throws std::logic_error once wetting has started, or
  /// when either law moves liquid (its films are made with the particles).
  void set_law(LawHandle law);

  /// Starts wetting: switches the cohesion law on (walls too if the model
  /// says so) and, for bond models, bonds every particle pair in contact now.
  void start_wetting();
  [[nodiscard]] bool wetting_started() const { return wet_; }
  /// Wetting has started, and no contact (pair or wall, listed or archived)
  /// holds a flag of the law's spent_without(): the law's cohesion is gone
  /// for good and the force pass runs the dry law (with
  /// SimulationParams::dry_when_spent). Derived from the histories.
  [[nodiscard]] bool cohesion_spent() const { return spent_; }

  [[nodiscard]] const Particles& particles() const { return p_; }
  [[nodiscard]] Particles& particles() { return p_; }
  [[nodiscard]] const std::vector<Segment>& walls() const { return walls_; }
  [[nodiscard]] const ContactList& pair_contacts() const { return pairs_; }
  [[nodiscard]] const ContactList& wall_contacts() const { return wall_list_; }
  /// What the last force pass found at each wall contact, entry by entry of
  /// wall_contacts() (force_pass.hpp).
  [[nodiscard]] const WallLoads& wall_loads() const { return force_.wall_loads(); }
  [[nodiscard]] const SimulationParams& params() const { return params_; }
  [[nodiscard]] const LawEngine& law() const { return *law_; }
  [[nodiscard]] double time() const { return time_; }
  [[nodiscard]] std::uint64_t step_count() const { return steps_; }
  [[nodiscard]] std::uint64_t list_builds() const { return builds_; }
  [[nodiscard]] const ContactEvents& events() const { return events_; }
  /// Translational + rotational kinetic energy (J).
  [[nodiscard]] double kinetic_energy() const;
  /// Per pair entry (pair_contacts() order), the normal force (N, + repulsive)
  /// its law gives in the current state (positions, velocities and histories
  /// as they are now; nothing is changed); 0 out of reach. The force loop
  /// does not store it: outputs ask for it.
  [[nodiscard]] std::vector<double> pair_normal_forces() const;
  /// Number of pair entries with the given history flag set.
  [[nodiscard]] std::size_t count_pairs_with(std::uint32_t flag) const;
  /// Bytes held by the particles, lists, search structures and buffers.
  [[nodiscard]] std::size_t memory_bytes() const;
  /// The liquid budget (all zero unless the model migrates liquid).
  [[nodiscard]] LiquidTotals liquid_totals() const;
  [[nodiscard]] bool migrates_liquid() const { return liquid_.migrating(); }
  /// Particles per force block for the current particle count:
  /// max(force_block, ceil(n / max_force_blocks)).
  [[nodiscard]] std::size_t force_block_size() const { return ForcePass::block_size(p_.size(), params_); }
  /// The first slot of force block b (the particle count past the last block).
  [[nodiscard]] std::size_t block_start(std::size_t b) const { return std::min(p_.size(), b * force_block_size()); }
  /// Pair entries whose partner is in another force block than their owner.
  [[nodiscard]] std::size_t cross_block_entries() const { return force_.cross_entries(); }
  /// Pair entries in reach in the last force evaluation (an integer count:
  /// the same for any thread count), counted when the lists held at least
  /// SimulationParams::screen_entries entries or the pass was screened; 0
  /// otherwise.
  [[nodiscard]] std::size_t pairs_in_reach() const { return force_.pairs_in_reach(); }
  /// Largest overlap / smaller radius seen in the last force evaluation.
  [[nodiscard]] double max_overlap_fraction() const { return force_.max_overlap(); }

  /// The complete dynamic state, bit exact (checkpoint.cpp): particles with
  /// forces, contact lists with histories, neighbour-list build state, walls'
  /// active flags, wetting, counters. load_state() expects a Simulation made
  /// from the same spec (same walls and model) and continues exactly as the
  /// saved one would have.
  void save_state(BinaryWriter& w) const;
  void load_state(BinaryReader& r);
  /// What save_state() holds of a run whose law runs as the dry law (a dry
  /// law, or one spent): all of it less the law's keyword, the wetting
  /// switch, the event counters and the history flags that no output counts
  /// (kBridge and kBonded are kept), none of which the dry law reads. Two
  /// runs of the same spring-dashpots and parameters (SimulationParams) that
  /// write the same bytes here go on the same, bit for bit (run_silo_group's
  /// shared discharges, silo/experiment.hpp). Not a checkpoint: load_state
  /// does not read it. Throws std::logic_error while the law is not dry.
  void save_state_as_dry(BinaryWriter& w) const;

 private:
  void rebuild();
  /// The forces of the current state (force_pass.hpp); weights_set: the
  /// kick-drift sweep has just set every force to its particle's weight.
  void compute_forces(bool weights_set = false);
  /// Threads for a per-particle loop over n particles: 1 up to one force
  /// block (the forces run serially there, and threads for the per-particle
  /// loops alone cost more than they give), else SimulationParams::threads.
  [[nodiscard]] int particle_threads(std::size_t n) const {
    return n <= static_cast<std::size_t>(params_.force_block) ? 1 : params_.threads;
  }
  template <class Fn>
  void for_ranges(std::size_t n, Fn&& fn, int& flag) const;
  void compact_removed();  // removal.cpp
  /// spent_ from the histories (after wetting, a pass that broke bonds, a
  /// build, a load).
  void update_spent();
  void check_health() const;
  void write_state(BinaryWriter& w, bool as_dry) const;

  SimulationParams params_;
  LawHandle law_;
  Particles p_;
  std::vector<Segment> walls_;
  std::vector<PreparedSegment> walls_prepared_;  // same order, refreshed at each build
  NeighborSearch search_;
  ContactList pairs_, wall_list_;
  std::vector<Vec> built_at_;
  std::vector<char> keep_;
  ForcePass force_;
  LiquidBook liquid_;
  bool dirty_ = true;
  bool wet_ = false;
  bool spent_ = false;  // cohesion_spent()
  ParticleId next_id_ = 0;
  double time_ = 0.0;
  std::uint64_t steps_ = 0;
  std::uint64_t builds_ = 0;
  // Radius growth (set_radius): the most any particle's radius can have grown
  // since the last build, and the largest growth since the last step, added
  // to it when the next step starts; a step's skin test leaves it room.
  double grown_ = 0.0, step_grown_ = 0.0;
  std::uint64_t radius_changes_ = 0;  // set_radius calls (ForceInputs::radius_changes)
  ContactEvents events_;
};

template <class Pred>
void Simulation::remove_if(Pred pred, std::vector<std::pair<ParticleId, double>>* removed) {
  bool any = false;
  keep_.assign(p_.size(), 1);
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (pred(i)) {
      keep_[i] = 0;
      any = true;
      if (removed) removed->emplace_back(p_.id[i], p_.mass[i]);
    }
  if (!any) return;
  liquid_.release_removed(keep_, p_, pairs_, wall_list_, events_);
  compact_removed();
}

}  // namespace wetsilo
