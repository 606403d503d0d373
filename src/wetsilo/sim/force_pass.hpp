// The force pass (docs/architecture.md §1, "The rooms"): the contact
// forces of the current state, in blocks of consecutive slots, with the
// cross-block index that makes the sums the same for any thread count. It
// owns what only the pass needs (the cross-block slots, the entries' mass
// roots for the lanes way, the counts that choose a way) and reads and writes
// the particles and the contact lists that Simulation hands it.
//
// The pass is a template over the contact model; its body is in
// force_pass_impl.hpp, which sim/laws.cpp (the built-in laws) and a test that
// adds its own law include: every other file needs only this one.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "wetsilo/contact/history.hpp"
#include "wetsilo/contact/models.hpp"
#include "wetsilo/core/particles.hpp"
#include "wetsilo/neighbor/contact_list.hpp"
#include "wetsilo/walls/segment.hpp"

namespace wetsilo {

struct SimulationParams;

/// What the last force pass found at each wall contact, by wall-list entry
/// (Simulation::wall_contacts() gives each entry's particle row and wall):
/// the record the pressure probes, the jam detector and the pictures read.
/// An entry out of reach holds zeros.
struct WallLoads {
  std::vector<double> normal_force;  ///< N, + repulsive
  std::vector<Vec> point;            ///< the contact point on the wall
  std::vector<Vec> force;            ///< the wall's total force on the particle
  [[nodiscard]] std::size_t size() const { return normal_force.size(); }
  /// n entries, all zero (a new wall list).
  void reset(std::size_t n) {
    normal_force.assign(n, 0.0);
    point.assign(n, Vec{});
    force.assign(n, Vec{});
  }
};

/// One evaluated pair entry of the lanes way: the force on a particle, the
/// torque factor (the torque is the particle's radius times t) and the
/// overlap. 32 bytes, so that a particle's sums read one cache line a record
/// and add it as one four-lane vector.
struct alignas(32) PairRecord {
  double fx, fy, t, overlap;
};

/// The records of an entry out of reach, for its owner and its partner: a
/// force and torque factor of -0, which change no sum (the partner's force
/// negated, +0), and an overlap of -inf, never the largest.
inline constexpr PairRecord kOutOfReach{-0.0, -0.0, -0.0, -std::numeric_limits<double>::infinity()};
inline constexpr PairRecord kOutOfReachPartner{-1.0 * -0.0, -1.0 * -0.0, -0.0,
                                               -std::numeric_limits<double>::infinity()};

/// A wall as the lanes way reads it (ForcePass::wall_seg_): a, b - a,
/// 1/|b - a|^2, 1 where the end at a is open (and the wall not a point),
/// 1 where the end at b is open, and a spare 0.
inline constexpr std::uint32_t kWallSegWidth = 8;

/// What one force pass reads and writes.
struct ForceInputs {
  Particles& p;
  ContactList& pairs;
  ContactList& walls;
  const std::vector<PreparedSegment>& prepared;  ///< the walls, in the wall list's partner numbering
  const SimulationParams& params;
  /// Every force already holds its particle's weight and every torque 0
  /// (advance's kick-drift sweep sets them just before): the pass need not.
  bool weights_set = false;
  /// The largest radius growth since the lists were built (m).
  double grown = 0.0;
  /// The positions at the last build of the lists (Simulation's), n long.
  const Vec* built_at = nullptr;
  /// How many radii were set so far (Simulation::set_radius): the same
  /// count as at a pick of the live entries means the same radii.
  std::uint64_t radius_changes = 0;
  /// Wetting has started and no contact holds the flags of the law's
  /// LawEngine::spent_without() (Simulation::cohesion_spent()).
  bool cohesion_spent = false;
};

class ForcePass {
 public:
  /// Particles per force block for n particles: max(force_block, ceil(n / max_force_blocks)).
  static std::size_t block_size(std::size_t n, const SimulationParams& params);

  /// The forces of the current state under `models`; returns the events of
  /// this pass (bonds broken, bridges formed and ruptured).
  template <class M>
  ContactEvents run(const ModelSet<M>& models, const ForceInputs& in);

  /// The cross-block index of freshly built or compacted lists.
  void index(const ContactList& pairs, std::size_t n, const SimulationParams& params);
  /// The lists changed (build, compaction, load): the per-entry mass roots
  /// and the lanes way's live entries and gather lists are stale.
  void lists_changed() {
    pair_root_.clear();
    live_stale_ = true;
    live_moved_ = false;
  }

  /// The lanes way's live entries (below) hold while each particle i stays
  /// within allow[i] - (g - grown) of at[i], where they were picked, with g
  /// the radius growth since the lists were built (Simulation's); at is
  /// nullptr when none are kept (stale, or never picked), else n long.
  /// While g = grown, a particle within sqrt(filter[i]) of at[i] (strictly)
  /// is both within its bound and within half the skin of where the lists
  /// were built: one test for the two.
  struct LiveBounds {
    const Vec* at;
    const double* allow;
    const double* filter;
    double grown;
  };
  [[nodiscard]] LiveBounds live_bounds(std::size_t n) const {
    if (live_stale_ || live_at_.size() != n) return {nullptr, nullptr, nullptr, 0.0};
    return {live_at_.data(), live_allow_.data(), live_filter_.data(), live_grown_};
  }
  /// A particle moved past its bound: the next lanes pass picks them anew.
  void positions_moved() {
    live_stale_ = true;
    live_moved_ = true;
  }

  [[nodiscard]] double max_overlap() const { return max_overlap_; }
  void set_max_overlap(double v) { max_overlap_ = v; }
  [[nodiscard]] std::size_t pairs_in_reach() const { return pairs_in_reach_; }
  void set_pairs_in_reach(std::size_t n) { pairs_in_reach_ = n; }
  [[nodiscard]] std::size_t cross_entries() const { return cross_in_.size(); }
  [[nodiscard]] const WallLoads& wall_loads() const { return loads_; }
  /// For a new wall list (a build), for compaction and checkpoints.
  [[nodiscard]] WallLoads& wall_loads() { return loads_; }
  [[nodiscard]] std::size_t memory_bytes() const;

 private:
  struct BlockFrame;
  struct SumArrays;
  SumArrays sum_arrays(const ForceInputs& in);
  /// One force block b, the way chosen (force_pass_impl.hpp says which way when).
  template <class M, bool Screen, bool Count>
  void pass_block(const M& pm, const M& wm, std::size_t b, bool lanes, const ForceInputs& in, ContactEvents& ev,
                  double& max_ov, std::size_t& in_reach);
  template <class M, bool Count>
  void rows_way(const M& pm, const M& wm, const BlockFrame& f, const ForceInputs& in, ContactEvents& ev,
                double& max_ov, std::size_t& in_reach);
  template <class M, bool Count>
  void lanes_way(const M& pm, const M& wm, const BlockFrame& f, const ForceInputs& in, ContactEvents& ev,
                 double& max_ov, std::size_t& in_reach);
  template <class M>
  void add_walls(const M& wm, const BlockFrame& f, const ForceInputs& in, ContactEvents& ev, double& max_ov,
                 std::size_t i, Vec& fi, double& ti);
  template <class M>
  void screen_way(const M& pm, const M& wm, const BlockFrame& f, const ForceInputs& in, ContactEvents& ev,
                  double& max_ov, std::size_t& in_reach);
  template <class M, class RunBlock>
  void run_threads(const ModelSet<M>& models, Particles& p, int threads, std::size_t blocks, std::size_t block,
                   RunBlock&& run_block, ContactEvents& ev, double& max_ov, std::size_t& in_reach);
  /// Step 2 of the pass for particle j: the cross-block entries whose partner it is.
  void add_cross(Particles& p, std::size_t j) const;
  void refresh_pair_roots(const Particles& p, const ContactList& pairs);
  void pick_live(const Particles& p, ContactList& pairs, const ContactList& walls, const Vec* built_at, double reach,
                 double grown, double skin, std::size_t block, std::uint64_t radius_changes);
  void pick_gather(std::size_t n, const ContactList& walls, std::size_t block);
  /// wall_seg_ from the prepared walls.
  void fill_wall_segments(const std::vector<PreparedSegment>& walls);
  [[nodiscard]] bool lanes_next(const SimulationParams& params, std::size_t entries) const;
  [[nodiscard]] bool screen_next(const SimulationParams& params, std::size_t entries) const;
  [[nodiscard]] static bool counts_in_reach(const SimulationParams& params, std::size_t entries);

  double max_overlap_ = 0.0;  ///< largest overlap / smaller radius of the last pass
  WallLoads loads_;
  // Entries in reach in the last pass, counted when the lists are large
  // enough for screen_next() (or the pass was screened); 0 otherwise. State:
  // it picks the next pass's way, so checkpoints keep it.
  std::size_t pairs_in_reach_ = 0;
  // Entries in reach in the last pass of a law with lanes (lanes_next()).
  // Not state: it picks a way, and both ways give the same bits.
  std::size_t lanes_in_reach_ = 0;
  // sqrt(m_eff) of each pair entry (lanes::pair_mass_root), for the lanes
  // way; cleared whenever the lists change, refilled by the next pass that
  // needs it (a size that differs from the lists': stale).
  std::vector<double> pair_root_;
  // The lanes way's live entries: those of the lists within the margin
  // live_skin_ beyond reach at live_at_, where they were picked (pick_live),
  // and those a bond or bridge keeps in reach. Every other entry is out of
  // reach until a particle moves past live_allow_: a pass would only clear
  // its spring (done when it is left out) and add -0 to the sums, so leaving
  // it out changes no bit. By ascending entry: the entry, its row and partner,
  // its mass root; per row the first live entry; per cross slot the live
  // entry (kNotLive: none). Derived data, like pair_root_: picked again by
  // the next lanes pass after a change of the lists or a move
  // (positions_moved()); not kept in checkpoints.
  std::vector<std::uint32_t> live_k_, live_first_, live_owner_, live_partner_, live_cross_;
  std::vector<double> live_root_;
  std::vector<Vec> live_at_;
  // Per particle how far it may move: half the smallest gap beyond reach of
  // its entries left out (each at least half the margin), +inf for none.
  std::vector<double> live_allow_;
  std::vector<double> live_filter_;  // LiveBounds::filter
  double live_skin_ = 0.0;   ///< the margin beyond reach of the last pick (m)
  double live_reach_ = -1.0;  ///< the pair law's reach at the last pick (another law's: stale)
  double live_grown_ = 0.0;  ///< the lists' radius growth at the last pick
  std::uint64_t live_passes_ = 0;  ///< lanes passes since the last pick
  bool live_stale_ = true;
  // This pass screens the live entries before evaluating those in reach
  // (when fewer than kScreenLive of them were in reach in the last pass).
  bool live_screened_ = false;
  static constexpr double kScreenLive = 0.6;
  bool live_moved_ = false;  ///< the last pick ended by a move, not a change of the lists
  static constexpr std::uint32_t kNotLive = 0xffffffffu;
  // The margin's rule (pick_live): a pick ended by a move within kLiveShort
  // passes doubles it, one that lasts kLiveLong passes halves it; from
  // kLiveFirst of the skin, within [kLiveLeast, 1] of it.
  static constexpr std::uint64_t kLiveShort = 64, kLiveLong = 128;
  static constexpr double kLiveFirst = 1.0 / 8.0, kLiveLeast = 1.0 / 32.0;
  // The lanes way's sums, gathered per particle instead of scattered to the
  // partners (pick_gather). Each evaluated live entry gives two records
  // (dense_chunk): its force on the owner, and on the partner, the force
  // negated; each wall entry k one, record wall_records_ + k (wall_chunk);
  // record 0 adds nothing. Per particle the records its sums read, by index
  // in records_, in the rows way's order (slot_, rows slot_first_ by the
  // particle's place in rest_), and, for a particle with at most 8 records,
  // the same in 2, 4, 6 or 8 fixed slots (fixed_), padded with record 0, so
  // that its gather has no branch. rest_: the particles that keep the rows.
  // wall_owner_: each wall entry's particle; wall_seg_: each wall as
  // kWallSegWidth numbers (wall_chunk), refilled at each pick.
  struct FixedGather {
    std::vector<std::uint32_t> ids, slots;
  };
  std::vector<std::uint32_t> slot_first_, slot_, rest_, wall_owner_;
  std::vector<std::uint32_t> gather_count_;  // pick_gather's records per particle
  std::vector<std::uint32_t*> gather_at_;    // and each one's next slot
  std::vector<double> wall_seg_;
  std::uint32_t wall_records_ = 1;
  // Tier t holds the particles of 2 t + 1 or 2 t + 2 records, in 2 t + 2
  // slots; a particle without records has nothing to gather.
  static constexpr std::size_t kTiers = 4;
  FixedGather fixed_[kTiers];
  // The records of the live entries (lanes_way: 2 q + 1 and 2 q + 2, record
  // 0 adds nothing), kept from pass to pass; per block, the live entries the
  // last screened pass evaluated (in listed_[listed_side_[b]], at
  // live_first_ of its first row + kListPad b, with kListPad to spare: the
  // screen stores up to 8 lanes at once), their count, and
  // whether they are the only entries whose records are not those of an
  // entry out of reach and whose springs may be set (after a screened pass).
  static constexpr std::uint32_t kListPad = 8;
  std::vector<PairRecord> records_;
  std::vector<std::uint32_t> listed_[2], listed_count_;
  std::vector<unsigned char> listed_valid_, listed_side_;
  // Per live entry its (R_i + R_j + reach)^2 at the pick, its row's and
  // partner's radii, and the radii's count then
  // (ForceInputs::radius_changes): the screen's cut and dense_chunk's radii
  // while no radius has changed since.
  std::vector<double> live_cut2_, live_ri_, live_rj_;
  std::uint64_t live_radius_changes_ = 0;
  // Pair entries whose partner lies in another force block: per block its
  // first slot (slots run row after row), per partner the slots it receives,
  // and the slots' force on the owner and torque factor; the particles that
  // receive any (step 2 of the pass visits only these).
  std::vector<std::uint32_t> cross_block_first_, cross_in_first_, cross_in_, cross_receivers_;
  std::vector<std::uint32_t> cross_entry_;  // the pair entry of each slot, in slot order
  bool cross_adjacent_ = true;  // every cross entry joins neighbouring blocks (b and b +- 1)
  std::vector<Vec> cross_f_;
  std::vector<double> cross_t_;
  // Two threads: the force blocks [0, split_block_) that thread 0 took in the
  // last pass. 0: split the particles evenly. Simulation's per-particle
  // sweeps give each thread the same particles again (split()).
  std::size_t split_block_ = 0;

 public:
  /// The first force block of thread 1 in the last two-thread pass (0: none).
  [[nodiscard]] std::size_t split() const { return split_block_; }
};

}  // namespace wetsilo
