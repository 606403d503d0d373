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
#include <stdexcept>
#include <string>
#include <vector>

#include "wetsilo/contact/models.hpp"
#include "wetsilo/core/binary_io.hpp"
#include "wetsilo/core/particles.hpp"
#include "wetsilo/neighbor/contact_list.hpp"
#include "wetsilo/walls/segment.hpp"

namespace wetsilo {

/// A run that has become unphysical (NaN, excessive overlap): it must stop.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// How the force pass takes the pair entries (simulation.cpp, force_block).
enum class ForceWay {
  automatic,  ///< screen when SimulationParams::screen_entries and screen_max_in_reach say so, else
              ///< lanes when lanes_min_in_reach says so and the law has lanes, else rows
  rows,       ///< always row by row, an entry at a time
  screen,     ///< always screened
  lanes,      ///< row by row, the law four entries at a time (sim/lanes.hpp), for the laws that have it;
              ///< the same bits as rows
};

struct SimulationParams {
  double dt = 0.0;                     ///< s
  Vec gravity{0.0, -9.8};              ///< m/s^2
  double skin = 0.0;                   ///< neighbour skin (m)
  double max_overlap_fraction = 0.25;  ///< stop when an overlap exceeds this fraction of the smaller radius
  int sort_every = 25;                 ///< spatially sort particles every this many list builds (0: never)
  /// Threads for the force and integration loops (1: serial). The results are
  /// bit-identical for every value: the threads share out whole force blocks.
  /// Up to one block (force_block particles) everything runs serially.
  int threads = 1;
  /// Particles (consecutive slots) per force block, the unit of work of the
  /// threads. Not physics, but it sets the order of the force sums (the last
  /// bits of the results); the thread count does not.
  int force_block = 4096;
  /// At most this many force blocks (0: no limit): a system of more than
  /// max_force_blocks * force_block particles gets blocks of
  /// ceil(n / max_force_blocks) (Simulation::force_block_size). Entries whose
  /// partner lies in another block take a slower, deferred path, and in a
  /// wide packing (10^6 disks, ~1000 per lattice row) blocks of 4096 make
  /// 12 % of them such entries, blocks of n/32 1.5 %. Like force_block, it
  /// sets the order of the sums, not the physics; it depends on n, not on
  /// the threads.
  int max_force_blocks = 32;
  /// The force pass screens the pair entries for reach before evaluating
  /// them, in one flat loop, instead of a loop per row with a branch per
  /// entry (simulation.cpp, force_block), when the lists hold at least
  /// screen_entries entries and fewer than screen_max_in_reach of them were
  /// in reach in the previous pass. Speed, not physics: the two ways differ
  /// only in the order in which a particle's wall forces join its pair
  /// forces (the last bits), and the choice depends only on the state, not
  /// on the thread count. Measured at 16e7904 (docs/performance.md; AVX2
  /// screen, time(rows) / time(screen)): dense boxes of 10^5 disks 1.30,
  /// 1.28, 0.87 with 20, 51, 95 % of the entries in reach, the 10^5-disk silo
  /// 1.12 at 39 %; 10^4 disks 1.06 and 0.97 at 20 and 51 %, the 1000-disk
  /// silo 0.86.
  ForceWay force_way = ForceWay::automatic;
  std::size_t screen_entries = 1u << 15;
  double screen_max_in_reach = 0.7;
  /// The rows way evaluates the law of every entry four at a time (lanes)
  /// when at least this share of the entries was in reach in the previous
  /// pass (sim/lanes.hpp's laws only). Speed, not physics: the same bits.
  double lanes_min_in_reach = 0.5;
};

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

/// Contact period pi sqrt(m_eff / k) of the linear spring.
double contact_period(double mass_eff, double stiffness);
/// Largest stable step of the explicit integrator for the stiffest contact
/// mode (normal, or tangential with rotation), with a factor 2 margin for
/// several simultaneous contacts. See docs/physics.md §1.
double stable_time_step(double min_mass, double min_radius_inertia_factor, const LinearSpringDashpot& pp,
                        const LinearSpringDashpot& pw);

class Simulation {
 public:
  Simulation(SimulationParams params, AnyModelSet models);

  /// Adds a particle at rest; returns its stable id. Inertia = factor * m R^2.
  /// With liquid migration it carries the model's initial liquid film.
  ParticleId add_particle(Vec position, double radius, double mass, double inertia_factor);
  /// Sets the radius of the particle in `slot`, its mass and inertia kept (a
  /// sample grown in place: silo/experiment.cpp). A growth uses up the
  /// neighbour skin as a displacement does, so the lists stay valid without a
  /// rebuild: call it at most once per particle between two steps.
  void set_radius(std::size_t slot, double radius);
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

  /// Starts wetting: switches the cohesion law on (walls too if the model
  /// says so) and, for bond models, bonds every particle pair in contact now.
  void start_wetting();
  [[nodiscard]] bool wetting_started() const { return wet_; }

  [[nodiscard]] const Particles& particles() const { return p_; }
  [[nodiscard]] Particles& particles() { return p_; }
  [[nodiscard]] const std::vector<Segment>& walls() const { return walls_; }
  [[nodiscard]] const ContactList& pair_contacts() const { return pairs_; }
  [[nodiscard]] const ContactList& wall_contacts() const { return wall_list_; }
  [[nodiscard]] const SimulationParams& params() const { return params_; }
  [[nodiscard]] const AnyModelSet& models() const { return models_; }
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
  [[nodiscard]] bool migrates_liquid() const { return migrating_; }
  /// Particles per force block for the current particle count:
  /// max(force_block, ceil(n / max_force_blocks)).
  [[nodiscard]] std::size_t force_block_size() const;
  /// The first slot of force block b (the particle count past the last block).
  [[nodiscard]] std::size_t block_start(std::size_t b) const { return std::min(p_.size(), b * force_block_size()); }
  /// Pair entries whose partner is in another force block than their owner.
  [[nodiscard]] std::size_t cross_block_entries() const { return cross_in_.size(); }
  /// Pair entries in reach in the last force evaluation (an integer count:
  /// the same for any thread count), counted when the lists held at least
  /// SimulationParams::screen_entries entries or the pass was screened; 0
  /// otherwise.
  [[nodiscard]] std::size_t pairs_in_reach() const { return pairs_in_reach_; }
  /// Largest overlap / smaller radius seen in the last force evaluation.
  [[nodiscard]] double max_overlap_fraction() const { return max_overlap_; }

  /// The complete dynamic state, bit exact (checkpoint.cpp): particles with
  /// forces, contact lists with histories, neighbour-list build state, walls'
  /// active flags, wetting, counters. load_state() expects a Simulation made
  /// from the same spec (same walls and model) and continues exactly as the
  /// saved one would have.
  void save_state(BinaryWriter& w) const;
  void load_state(BinaryReader& r);

 private:
  void rebuild();
  /// The forces of the current state. weights_set: every force already
  /// holds its particle's weight and every torque 0, the start of the sums
  /// (advance's kick-drift sweep sets them, just before), so the pass need
  /// not set them.
  void compute_forces(bool weights_set = false);
  template <class M>
  void compute_forces_with(const ModelSet<M>& m, bool weights_set);
  template <class M, bool Screen, bool Count>
  void force_block(const M& pm, const M& wm, std::size_t b, bool weights_set, bool lanes, ContactEvents& ev,
                   double& max_ov, std::size_t& in_reach);
  /// Whether the next rows-way pass takes lanes (ForceWay::lanes).
  [[nodiscard]] bool lanes_next() const {
    if (params_.force_way != ForceWay::automatic) return params_.force_way == ForceWay::lanes;
    return static_cast<double>(lanes_in_reach_) >= params_.lanes_min_in_reach * static_cast<double>(pairs_.size());
  }
  /// Whether the next force pass screens its pair entries (screen_entries).
  [[nodiscard]] bool screen_next() const {
    if (params_.force_way != ForceWay::automatic) return params_.force_way == ForceWay::screen;
    return counts_in_reach() &&
           static_cast<double>(pairs_in_reach_) < params_.screen_max_in_reach * static_cast<double>(pairs_.size());
  }
  /// Whether a pass counts its entries in reach: the lists are large enough
  /// (screen_entries) for screen_next() to read the count.
  [[nodiscard]] bool counts_in_reach() const { return pairs_.size() >= params_.screen_entries; }
  /// Threads for a per-particle loop over n particles: 1 up to one force
  /// block (the forces run serially there, and threads for the per-particle
  /// loops alone cost more than they give), else SimulationParams::threads.
  [[nodiscard]] int particle_threads(std::size_t n) const {
    return n <= static_cast<std::size_t>(params_.force_block) ? 1 : params_.threads;
  }
  void add_cross(std::size_t j);
  /// pair_root_ for the current lists.
  void refresh_pair_roots();
  template <class Fn>
  void for_ranges(std::size_t n, Fn&& fn, int& flag) const;
  template <class M>
  void move_liquid(const ModelSet<M>& m);
  void release_liquid_of_removed();
  void compact_removed();
  void build_cross_index();
  void check_health() const;

  SimulationParams params_;
  AnyModelSet models_;
  Particles p_;
  std::vector<Segment> walls_;
  std::vector<PreparedSegment> walls_prepared_;  // same order, refreshed at each build
  NeighborSearch search_;
  ContactList pairs_, wall_list_;
  std::vector<Vec> built_at_;
  std::vector<char> keep_;
  bool dirty_ = true;
  bool wet_ = false;
  bool migrating_ = false;
  double liquid_per_particle_ = 0.0;
  double liquid_added_ = 0.0, liquid_removed_ = 0.0;
  std::vector<double> liquid_start_, liquid_scale_;  // scratch of move_liquid
  ParticleId next_id_ = 0;
  double time_ = 0.0;
  std::uint64_t steps_ = 0;
  std::uint64_t builds_ = 0;
  double max_overlap_ = 0.0;
  // Radius growth (set_radius): the most any particle's radius can have grown
  // since the last build, and the largest growth since the last step, added
  // to it when the next step starts; a step's skin test leaves it room.
  double grown_ = 0.0, step_grown_ = 0.0;
  // sqrt(m_eff) of each pair entry (lanes::pair_mass_root), for the batch
  // way of the force pass; cleared whenever the lists change, refilled by the
  // next pass that needs it (a size that differs from the lists': stale).
  std::vector<double> pair_root_;
  // Entries in reach in the last pass of a law with lanes (lanes_next()).
  // Not state: it picks a way, and both ways give the same bits.
  std::size_t lanes_in_reach_ = 0;
  std::size_t pairs_in_reach_ = 0;
  ContactEvents events_;
  // Pair entries whose partner lies in another force block (compute_forces_with):
  // per block its first slot (slots run row after row), per partner the slots
  // it receives, and the slots' force on the owner and torque factor; the
  // particles that receive any (step 2 of the force pass visits only these).
  std::vector<std::uint32_t> cross_block_first_, cross_in_first_, cross_in_, cross_receivers_;
  bool cross_adjacent_ = true;  // every cross entry joins neighbouring blocks (b and b +- 1)
  std::vector<Vec> cross_f_;
  std::vector<double> cross_t_;
  // Two threads: the force blocks [0, split_block_) that thread 0 took in the
  // last force pass (compute_forces_with); for_ranges gives it their slots
  // again. 0: split the particles evenly.
  std::size_t split_block_ = 0;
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
  if (migrating_) release_liquid_of_removed();
  compact_removed();
}

}  // namespace wetsilo
