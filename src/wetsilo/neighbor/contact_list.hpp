// Verlet lists of candidate contacts, with their histories.
//
// Two lists share one layout (compressed rows by owner slot):
//   pairs: owner = the particle of the pair with the smaller id, partner = the
//          other particle's slot; the normal runs owner -> partner, so a
//          history means the same thing whatever the slots are;
//   walls: owner = the particle, partner = the wall index.
// A list is rebuilt when a particle has moved more than skin/2 since the last
// build (or particles/walls changed); histories are carried over by
// (owner id, partner key) so that slot changes never lose a contact.
#pragma once

#include <cstdint>
#include <vector>

#include "wetsilo/contact/history.hpp"
#include "wetsilo/core/particles.hpp"
#include "wetsilo/walls/segment.hpp"

namespace wetsilo {

struct ContactList {
  std::vector<std::uint32_t> first;    ///< size n_owners + 1
  std::vector<std::uint32_t> partner;  ///< partner slot (pairs) or wall index (walls)
  std::vector<ContactHistory> history;

  [[nodiscard]] std::size_t size() const { return partner.size(); }
  /// Bytes held by the arrays (capacity).
  [[nodiscard]] std::size_t memory_bytes() const;
};

/// Keeps the histories of the previous build, keyed by ids, for the transfer.
struct HistoryArchive {
  std::vector<std::uint32_t> first_by_id;  ///< size max_id + 2
  std::vector<std::uint32_t> key;          ///< partner id (pairs) or wall index (walls)
  std::vector<ContactHistory> history;
  void store(const ContactList& list, const Particles& p, bool pairs, int threads = 1);
  /// The stored history of (owner id, partner key), or nullptr.
  [[nodiscard]] const ContactHistory* find(ParticleId owner, std::uint32_t k) const;
};

struct NeighborParams {
  double skin = 0.0;        ///< m
  double pair_reach = 0.0;  ///< largest gap at which a pair law acts (m)
  double wall_reach = 0.0;  ///< largest gap at which a wall law acts (m)
};

class NeighborSearch {
 public:
  /// Remembers the lists' histories by id. Call while the lists still match
  /// the particle slots, i.e. before particles are removed or reordered.
  void archive(const Particles& p, const ContactList& pairs, const ContactList& wall_list);
  /// Rebuilds both lists for the current positions, carrying over the
  /// histories of the last archive().
  void build(const Particles& p, const std::vector<Segment>& walls, const NeighborParams& np,
             ContactList& pairs, ContactList& wall_list);
  /// Cell-order permutation of the particles (for spatial sorting).
  [[nodiscard]] std::vector<std::size_t> spatial_order(const Particles& p, double cell) const;
  /// Bytes held by the cell grid, the candidates and the archives (capacity).
  [[nodiscard]] std::size_t memory_bytes() const;
  /// Threads for build() and archive() (>= 1); the lists are the same for any.
  void set_threads(int threads) { threads_ = threads < 1 ? 1 : threads; }
  /// Below this many particles build() and archive() run serially.
  static constexpr std::size_t kParallelBuildMin = 4096;
  /// The archived histories (checkpoints; defined in sim/checkpoint.cpp).
  [[nodiscard]] HistoryArchive& archive_pairs() { return archive_pairs_; }
  [[nodiscard]] HistoryArchive& archive_walls() { return archive_walls_; }
  [[nodiscard]] const HistoryArchive& archive_pairs() const { return archive_pairs_; }
  [[nodiscard]] const HistoryArchive& archive_walls() const { return archive_walls_; }

 private:
  std::vector<std::uint32_t> cell_start_, cell_items_, cell_of_;  // particles by cell, and each one's cell
  std::vector<std::uint32_t> cell_column_;                         // each particle's cell's column
  std::vector<std::uint32_t> wall_cell_start_, wall_cell_items_;  // walls by cell (compressed rows)
  std::vector<std::vector<std::uint64_t>> bands_;  // candidates, one vector per thread's band
  int threads_ = 1;
  [[nodiscard]] int threads_for(std::size_t n) const { return n >= kParallelBuildMin ? threads_ : 1; }
  HistoryArchive archive_pairs_, archive_walls_;
};

}  // namespace wetsilo
