// The parameters of a Simulation that are not the contact model: the time
// step, gravity, the neighbour skin, and how the force pass is organised
// (threads, blocks, its ways), which is speed, not physics.
#pragma once

#include <cstddef>

#include "wetsilo/core/vec.hpp"

namespace wetsilo {

/// How the force pass takes the pair entries (sim/force_pass_impl.hpp, ForcePass::pass_block).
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
  /// entry (sim/force_pass_impl.hpp, ForcePass::pass_block), when the lists hold at least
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
  /// The force pass evaluates the law four entries at a time (the lanes
  /// way, sim/lanes.hpp's laws only) when at least this share of the
  /// entries was in reach in the previous pass. 0: always, since the lanes
  /// way screens its entries when few are in reach (ForcePass::kScreenLive):
  /// a discharging trial 0.96x the CPU time of 0.5, which kept the rows way
  /// in the discharge (docs/performance.md). Speed, not physics: the same bits.
  double lanes_min_in_reach = 0.0;
  /// Until wetting starts, a law that is the dry law until then
  /// (dry_until_wet_v: the built-in wet laws) is evaluated as the dry law
  /// (sim/law_engine_impl.hpp): the same forces, bit for bit, at the dry
  /// law's cost (fig8 poly-wet-0.0005N/2/0: its filling 0.40 -> 0.27 CPU s,
  /// its settling 0.97 -> 0.77). Speed, not physics; off, the law's own
  /// kernel runs (tests).
  /// The in-reach counts that choose the screen way (above) are then the dry
  /// law's, so a system of screen_entries entries or more may take another
  /// way at another step than the law's own kernel would (the last bits).
  bool dry_before_wetting = true;
  /// Once wetting has started, a law that is the dry law while no contact
  /// holds its flags and that makes none (dry_when_unflagged_v: the bond law
  /// without bond_new_contacts) is evaluated as the dry law when its last
  /// flag is gone (every bond broken or discharged): the same forces, bit
  /// for bit, at the dry law's cost. Speed, not physics; off for tests.
  /// The in-reach counts are then the dry law's, as for dry_before_wetting.
  bool dry_when_spent = true;
};

}  // namespace wetsilo
