// Threads inside one simulation change nothing in the result, bit for bit:
// the threaded force loop sums each particle's contact forces in the serial
// loop's order (src/wetsilo/sim/simulation.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

#include "wetsilo/core/binary_io.hpp"
#include "wetsilo/sim/dense_box.hpp"

namespace wetsilo {
namespace {

struct FinalState {
  std::vector<ParticleId> id;
  std::vector<Vec> position, velocity, force;
  std::vector<double> omega;
  ContactEvents events;
  std::uint64_t builds = 0;
  std::uint64_t force_hash = 0;  ///< of the force and torque bits after every step
  std::size_t cross = 0;         ///< cross-block entries at the end
  std::size_t entries_min = 0, entries_max = 0;  ///< pair entries over the run (big_box_with_removals)
};

// FNV-1a over raw bytes: any difference in any bit of any step shows.
void hash_bytes(std::uint64_t& h, const void* data, std::size_t n) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (std::size_t k = 0; k < n; ++k) h = (h ^ b[k]) * 1099511628211ull;
}

ContactSpec linear_bridges() {
  ContactSpec c;
  c.model = "bridge_linear";
  c.params.set("max_bridge_force", 5e-4);
  c.params.set("rupture_distance", 2e-5);
  return c;
}

// Contact bonds at every contact when wetting starts: a bonded pair pulled
// apart is held (in tension) until the bond breaks, out of any reach.
ContactSpec bonds() {
  ContactSpec c;
  c.model = "bond";
  c.params.set("max_bridge_force", 2e-3);
  return c;
}

// Liquid migration: films move into bridges and back after the force pass,
// in a fixed order; the films are hashed too.
ContactSpec migrating_bridges() {
  ContactSpec c;
  c.model = "willett";
  c.params.set("bridge_volume", 0.5e-12);
  c.params.set("liquid_per_particle", 1.5e-12);
  c.wet_walls = true;
  return c;
}

// Polydisperse (unequal masses), wet with liquid bridges that form, stretch
// and rupture, fast enough to rebuild and re-sort the lists several times.
// Force blocks of 128 particles: 6 blocks, so that threads share them out and
// the entries between blocks take the deferred path.
// advance > 0: the steps are taken by Simulation::advance in runs of that
// many (the fused kicks), the hashes taken in its hook.
// shuffle: DenseBoxSpec::shuffle_ids (entries point to lower and higher slots).
// max_force_blocks 0 (no limit) by default, so that force_block is the block
// size the tests name (700 disks in blocks of 16 would otherwise be blocks
// of 22).
Simulation moving_box(std::size_t count, std::uint64_t seed, int threads, const ContactSpec& contact, int force_block,
                      bool shuffle, ForceWay way = ForceWay::automatic,
                      std::size_t screen_entries = SimulationParams{}.screen_entries,
                      double screen_max_in_reach = SimulationParams{}.screen_max_in_reach,
                      int max_force_blocks = 0) {
  DenseBoxSpec b;
  b.max_force_blocks = max_force_blocks;
  b.force_way = way;
  b.screen_entries = screen_entries;
  b.screen_max_in_reach = screen_max_in_reach;
  b.force_block = force_block;
  b.shuffle_ids = shuffle;
  b.count = count;
  b.speed = 2.0;
  b.seed = seed;
  b.threads = threads;
  b.floor_segments = 7;
  b.contact = contact;
  Simulation sim = make_dense_box(b);
  sim.initialize();
  sim.start_wetting();
  return sim;
}

FinalState final_state(const Simulation& sim, std::uint64_t force_hash) {
  const Particles& p = sim.particles();
  return {p.id,         p.position, p.velocity, p.force, p.angular_velocity, sim.events(), sim.list_builds(),
          force_hash, sim.cross_block_entries()};
}

FinalState run_with_threads(int threads, const ContactSpec& contact = linear_bridges(), int steps = 3000,
                            int force_block = 128, int advance = 0, bool shuffle = false,
                            ForceWay way = ForceWay::automatic) {
  Simulation sim = moving_box(700, 5, threads, contact, force_block, shuffle, way);
  const Particles& p = sim.particles();
  std::uint64_t h = 14695981039346656037ull;
  const auto hash_step = [&] {
    hash_bytes(h, p.force.data(), p.force.size() * sizeof(Vec));
    hash_bytes(h, p.torque.data(), p.torque.size() * sizeof(double));
    hash_bytes(h, p.liquid.data(), p.liquid.size() * sizeof(double));
  };
  int hooks = 0;
  for (int s = 0; s < steps;) {
    if (advance > 0) {
      const int run = std::min(advance, steps - s);
      sim.advance(static_cast<std::uint64_t>(run), [&] {
        hash_step();
        ++hooks;
      });
      s += run;
    } else {
      sim.step();
      hash_step();
      ++hooks;
      ++s;
    }
  }
  EXPECT_EQ(hooks, steps);
  return final_state(sim, h);
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void expect_identical(const FinalState& a, const FinalState& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_TRUE(same_bits(a.position, b.position));
  EXPECT_TRUE(same_bits(a.velocity, b.velocity));
  EXPECT_TRUE(same_bits(a.force, b.force));
  EXPECT_EQ(a.force_hash, b.force_hash);
  EXPECT_TRUE(same_bits(a.omega, b.omega));
  EXPECT_EQ(a.events.bridges_formed, b.events.bridges_formed);
  EXPECT_EQ(a.events.bridges_ruptured, b.events.bridges_ruptured);
}

// Two runs of 1500 steps whose sums ran in another order (a different
// force hash) but agree to round-off: positions within 1e-12 m (the disks
// are 1 mm), velocities within 1e-9 m/s.
void expect_round_off_apart(const FinalState& a, const FinalState& b) {
  ASSERT_EQ(a.id, b.id);
  EXPECT_NE(a.force_hash, b.force_hash);
  double dx = 0.0, dv = 0.0;
  for (std::size_t i = 0; i < a.position.size(); ++i) {
    dx = std::max(dx, norm(a.position[i] - b.position[i]));
    dv = std::max(dv, norm(a.velocity[i] - b.velocity[i]));
  }
  EXPECT_LT(dx, 1e-12);
  EXPECT_LT(dv, 1e-9);
}

TEST(Threads, TwoAndThreeThreadsGiveTheSerialBits) {
  const FinalState one = run_with_threads(1);
  ASSERT_GE(one.builds, 3u);                   // lists rebuilt (and sorted) on the way
  ASSERT_GT(one.cross, 50u);                   // many entries between blocks
  ASSERT_GT(one.events.bridges_ruptured, 0u);  // bridges formed and broke
  expect_identical(one, run_with_threads(2));
  expect_identical(one, run_with_threads(3));
}

// With ids in random order, entries point from a block to the one before it
// as well as after: the serial loop adds a block's incoming entries only once
// the blocks on both sides are done, as the threads do after all blocks.
TEST(Threads, EntriesPointingBothWaysGiveTheSerialBits) {
  const FinalState one = run_with_threads(1, linear_bridges(), 3000, 128, 0, true);
  ASSERT_GE(one.builds, 3u);
  ASSERT_GT(one.cross, 50u);
  expect_identical(one, run_with_threads(2, linear_bridges(), 3000, 128, 0, true));
}

// Blocks of 16 disks, shorter than a row of the packing, and ids in random
// order: entries join blocks two and more apart in both directions, and the
// serial loop must then add the cross entries after all blocks, as the
// threads do (adding them after the next block would be early for some).
TEST(Threads, EntriesBeyondTheNextBlockGiveTheSerialBits) {
  const FinalState one = run_with_threads(1, linear_bridges(), 1500, 16, 0, true);
  ASSERT_GT(one.cross, 300u);
  expect_identical(one, run_with_threads(2, linear_bridges(), 1500, 16, 0, true));
}

// The lanes way gathers each particle's sums from the entries whose partner
// it is (split into the rows before its own and after it) instead of
// scattering them: with blocks of 16 and ids in random order, where entries
// join rows on both sides and blocks two and more apart, it must give the
// rows way's bits, on one thread and on two.
TEST(Threads, LanesWayGivesTheRowsWaysBitsAcrossBlocks) {
  const FinalState rows = run_with_threads(1, linear_bridges(), 1500, 16, 0, true, ForceWay::rows);
  ASSERT_GT(rows.cross, 300u);
  ASSERT_GT(rows.events.bridges_ruptured, 0u);
  expect_identical(rows, run_with_threads(1, linear_bridges(), 1500, 16, 0, true, ForceWay::lanes));
  expect_identical(rows, run_with_threads(2, linear_bridges(), 1500, 16, 0, true, ForceWay::lanes));
  // One block of all 700: no cross entry, every partner in the block.
  const FinalState rows1 = run_with_threads(1, linear_bridges(), 1500, 1024, 0, true, ForceWay::rows);
  ASSERT_EQ(rows1.cross, 0u);
  expect_identical(rows1, run_with_threads(1, linear_bridges(), 1500, 1024, 0, true, ForceWay::lanes));
}

// Fixed-volume capillary bridges between unequal spheres: the law keeps a
// cache of the last radii seen, so each thread needs its own copy of it.
TEST(Threads, CapillaryLawCacheIsNotShared) {
  ContactSpec c;
  c.model = "willett";
  c.params.set("bridge_volume", 0.5e-12);
  c.wet_walls = true;
  const FinalState one = run_with_threads(1, c, 1500);
  ASSERT_GT(one.events.bridges_formed, 0u);
  expect_identical(one, run_with_threads(2, c, 1500));
  expect_identical(one, run_with_threads(3, c, 1500));
}

TEST(Threads, LiquidMigrationGivesTheSerialBits) {
  const FinalState one = run_with_threads(1, migrating_bridges(), 2000);
  ASSERT_GE(one.builds, 3u);
  ASSERT_GT(one.events.bridges_ruptured, 0u);
  expect_identical(one, run_with_threads(2, migrating_bridges(), 2000));
  expect_identical(one, run_with_threads(3, migrating_bridges(), 2000));
}

// Above NeighborSearch::kParallelBuildMin particles the threads build the
// lists and archive the histories in bands; the lists come out in the
// serial order. Particles leave on the way (the lists are compacted), ids
// in random order so that rows are sorted by id, not slot.
// way automatic with screen_entries > 0: screened while the lists hold at
// least that many entries, whatever the fraction in reach.
FinalState big_box_with_removals(int threads, ForceWay way = ForceWay::automatic, std::size_t screen_entries = 0) {
  Simulation sim = screen_entries > 0
                       ? moving_box(6000, 9, threads, linear_bridges(), 1024, true, way, screen_entries, 2.0)
                       : moving_box(6000, 9, threads, linear_bridges(), 1024, true, way);
  const Particles& p = sim.particles();
  std::uint64_t h = 14695981039346656037ull;
  double top = 0.0;
  for (const Vec& x : p.position) top = std::max(top, x.y);
  std::size_t lo = sim.pair_contacts().size(), hi = lo;
  for (int run = 0; run < 60; ++run) {
    lo = std::min(lo, sim.pair_contacts().size());
    hi = std::max(hi, sim.pair_contacts().size());
    sim.advance(50, [&] {
      hash_bytes(h, p.force.data(), p.force.size() * sizeof(Vec));
      hash_bytes(h, p.torque.data(), p.torque.size() * sizeof(double));
    });
    const double cut = top * (1.0 - 0.002 * run);  // the top rows leave, a few at a time
    sim.remove_if([&](std::size_t i) { return p.position[i].y > cut; });
  }
  FinalState f = final_state(sim, h);
  f.entries_min = lo;
  f.entries_max = hi;
  return f;
}

TEST(Threads, ParallelListBuildsGiveTheSerialBits) {
  const FinalState one = big_box_with_removals(1);
  ASSERT_GE(one.builds, 3u);
  ASSERT_GE(one.id.size(), NeighborSearch::kParallelBuildMin);
  ASSERT_LT(one.id.size(), 5900u);  // some left
  ASSERT_GT(one.cross, 100u);
  expect_identical(one, big_box_with_removals(2));
  expect_identical(one, big_box_with_removals(3));
}

// The force pass screens the entries of large lists for reach before it
// evaluates them (no branch on the geometry) and takes small lists row by row
// (SimulationParams::force_way). Both ways compute the same terms; they
// add a particle's wall forces at another point of its sum.
constexpr ForceWay kScreenAlways = ForceWay::screen, kScreenNever = ForceWay::rows;

// One evaluation of one state both ways: every spring and every force on a
// particle that touches no wall has the same bits (a skipped or doubled
// entry, a wrong owner or partner shows), and the others agree to round-off.
// The dense box (few disks at its walls), and a row of disks on a floor of 7
// segments (every disk at a wall), ids in random order.
void expect_the_row_loops_forces(Simulation rows, std::size_t min_exact, std::size_t min_walled) {
  rows.set_force_way(kScreenNever);
  Simulation screened = rows;
  screened.set_force_way(kScreenAlways);
  rows.evaluate_forces();
  screened.evaluate_forces();
  const Particles &a = rows.particles(), &b = screened.particles();
  std::vector<char> at_wall(a.size(), 0);
  const ContactList& wl = rows.wall_contacts();
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::uint32_t k = wl.first[i]; k < wl.first[i + 1]; ++k)
      if (rows.wall_loads().normal_force[k] != 0.0) at_wall[i] = 1;
  std::size_t exact = 0, walled = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (at_wall[i] == 0) {
      EXPECT_TRUE(std::memcmp(&a.force[i], &b.force[i], sizeof(Vec)) == 0) << "particle " << i;
      EXPECT_TRUE(std::memcmp(&a.torque[i], &b.torque[i], sizeof(double)) == 0) << "particle " << i;
      ++exact;
    } else {
      EXPECT_LT(norm(a.force[i] - b.force[i]), 1e-13 * norm(a.force[i])) << "particle " << i;
      EXPECT_LT(std::abs(a.torque[i] - b.torque[i]), 1e-13 * (std::abs(a.torque[i]) + 1e-12)) << "particle " << i;
      ++walled;
    }
  }
  EXPECT_GE(exact, min_exact);
  EXPECT_GE(walled, min_walled);
  const ContactList &pa = rows.pair_contacts(), &pb = screened.pair_contacts();
  ASSERT_EQ(pa.size(), pb.size());
  EXPECT_TRUE(std::memcmp(pa.history.data(), pb.history.data(), pa.size() * sizeof(ContactHistory)) == 0);
  const ContactList& wb = screened.wall_contacts();
  ASSERT_EQ(wl.size(), wb.size());
  EXPECT_TRUE(std::memcmp(wl.history.data(), wb.history.data(), wl.size() * sizeof(ContactHistory)) == 0);
}

Simulation floor_row(const ContactSpec& c, double speed, int threads, ForceWay way,
                     std::size_t screen_entries = SimulationParams{}.screen_entries) {
  DenseBoxSpec b;
  b.count = b.columns = 600;
  b.spread = 0.0;  // pitch 1.99 R: every neighbour pressed
  b.floor_segments = 7;
  b.shuffle_ids = true;
  b.force_block = 128;
  b.speed = speed;
  b.contact = c;
  b.threads = threads;
  b.force_way = way;
  b.screen_entries = screen_entries;
  Simulation row = make_dense_box(b);
  row.initialize();
  row.start_wetting();
  return row;
}

TEST(Screen, OneEvaluationGivesTheRowLoopsForces) {
  for (const ContactSpec& c : {ContactSpec{}, bonds(), linear_bridges(), migrating_bridges()}) {
    Simulation box = moving_box(700, 5, 1, c, 128, true, kScreenNever);
    box.advance(400, {});
    expect_the_row_loops_forces(box, 600, 0);
    Simulation row = floor_row(c, 0.02, 1, kScreenNever);
    row.advance(5, {});
    expect_the_row_loops_forces(row, 0, 500);
  }
}

// A bridged pair pulled past the law's reach within one step (the list
// still holds it): the screen must keep the entry for its flags, so that the
// law ruptures the bridge, as the row loop does.
TEST(Screen, KeepsABridgeThatJumpedPastItsReach) {
  Simulation rows = moving_box(700, 5, 1, linear_bridges(), 128, true, kScreenNever);
  rows.advance(400, {});
  const ContactList& pl = rows.pair_contacts();
  Particles& p = rows.particles();
  std::size_t moved = 0;
  for (std::size_t i = 0; i < p.size() && moved < 5; ++i)
    for (std::uint32_t k = pl.first[i]; k < pl.first[i + 1]; ++k) {
      if (!pl.history[k].has(ContactHistory::kBridge)) continue;
      const std::uint32_t j = pl.partner[k];
      const Vec dx = p.position[j] - p.position[i];
      const double gap = norm(dx) - p.radius[i] - p.radius[j];
      // To a gap of 3 rupture distances (a move well within the skin, 0.5 mm).
      p.position[j] += ((3.0 * linear_bridges().params.number_or("rupture_distance", 0.0) - gap) / norm(dx)) * dx;
      ++moved;
      break;
    }
  ASSERT_EQ(moved, 5u);
  Simulation screened = rows;
  screened.set_force_way(kScreenAlways);
  const std::uint64_t before = rows.events().bridges_ruptured;
  rows.evaluate_forces();
  screened.evaluate_forces();
  EXPECT_GE(rows.events().bridges_ruptured, before + 5);
  EXPECT_EQ(screened.events().bridges_ruptured, rows.events().bridges_ruptured);
  EXPECT_TRUE(same_bits(rows.pair_contacts().history, screened.pair_contacts().history));
}

// Dry contacts pulled apart within one step (the lists still hold them):
// the screen must clear their springs, as the row loop does, or a contact
// that closes again would start from the old spring. Entries at every lane
// of the four-wide screen (the partners of rows spread over the box).
TEST(Screen, ClearsTheSpringsOfContactsThatOpened) {
  Simulation rows = floor_row(ContactSpec{}, 0.02, 1, kScreenNever);  // every neighbour pressed
  rows.advance(50, {});
  const ContactList& pl = rows.pair_contacts();
  Particles& p = rows.particles();
  std::vector<std::uint32_t> opened;
  for (std::size_t i = 0; i < p.size() && opened.size() < 12; i += 41)
    for (std::uint32_t k = pl.first[i]; k < pl.first[i + 1]; ++k) {
      const std::uint32_t j = pl.partner[k];
      const Vec dx = p.position[j] - p.position[i];
      const double gap = norm(dx) - p.radius[i] - p.radius[j];
      if (pl.history[k].shear == Tangent{} || gap >= 0.0) continue;
      p.position[j] += ((0.1e-3 - gap) / norm(dx)) * dx;  // to a gap of 0.1 mm (the skin: 0.5 mm)
      opened.push_back(k);
      break;
    }
  ASSERT_GE(opened.size(), 8u);
  Simulation screened = rows;
  screened.set_force_way(kScreenAlways);
  rows.evaluate_forces();
  screened.evaluate_forces();
  for (const std::uint32_t k : opened) EXPECT_EQ(screened.pair_contacts().history[k].shear, Tangent{}) << "entry " << k;
  EXPECT_TRUE(same_bits(rows.pair_contacts().history, screened.pair_contacts().history));
}

// A row of more than eight entries (the screen writes eight owners a row
// at once, the rest one by one): a disk of 10 mm, the owner of every pair
// with its ring of 24 disks of 1 mm (id order), pressed onto it, moving
// round it, in no gravity and no walls. The screened pass gives the row
// loop's forces and springs bit for bit, for ten steps.
TEST(Screen, RowsOfMoreThanEightEntriesGiveTheRowLoopsForces) {
  SimulationParams sp;
  sp.gravity = {0.0, 0.0};
  sp.skin = 0.5e-3;
  const double small_mass = 2000.0 * kPi * 1e-6 * 2e-3;  // a disc 2 mm thick
  sp.dt = 0.02 * contact_period(small_mass / 2, ContactSpec{}.particle.normal_stiffness);
  Simulation rows(sp, make_law(ContactSpec{}));
  rows.add_particle({0.0, 0.0}, 10e-3, 2000.0 * kPi * 1e-4 * 2e-3, 0.5);
  constexpr int kRing = 24;
  for (int a = 0; a < kRing; ++a) {
    const double phi = 2.0 * kPi * a / kRing;
    const double d = 11e-3 - 0.02e-3;  // 0.02 mm into the big disk
    rows.add_particle({d * std::cos(phi), d * std::sin(phi)}, 1e-3, small_mass, 0.5);
    rows.particles().velocity.back() = {0.05 * std::sin(phi), -0.05 * std::cos(phi)};  // around the ring
  }
  rows.set_force_way(kScreenNever);
  rows.initialize();
  const ContactList& pl = rows.pair_contacts();
  ASSERT_EQ(pl.first[1] - pl.first[0], static_cast<std::uint32_t>(kRing));
  Simulation screened = rows;
  screened.set_force_way(kScreenAlways);
  for (int s = 0; s < 10; ++s) {  // a fifth of a contact period: the ring still pressed
    rows.step();
    screened.step();
  }
  EXPECT_EQ(screened.pairs_in_reach(), static_cast<std::size_t>(kRing));
  EXPECT_TRUE(same_bits(rows.particles().force, screened.particles().force));
  EXPECT_TRUE(same_bits(rows.particles().torque, screened.particles().torque));
  EXPECT_TRUE(same_bits(rows.pair_contacts().history, screened.pair_contacts().history));
  EXPECT_NE(screened.pair_contacts().history[0].shear, Tangent{});
}

// The kick-drift sweep of advance() leaves the forces at the weights for the
// force pass that follows. When the step stops between the two (here a disk
// gone NaN: check_health throws), a particle added afterwards must still get
// its weight in the next pass.
TEST(Forces, APassAfterAStepStoppedEarlyStartsFromTheWeights) {
  DenseBoxSpec b;
  b.count = 400;
  Simulation sim = make_dense_box(b);
  sim.initialize();
  sim.advance(5, {});
  sim.particles().position[17] = {std::nan(""), 0.0};
  EXPECT_THROW(sim.advance(1, {}), SimulationError);
  const ParticleId bad = sim.particles().id[17];
  sim.remove_if([&](std::size_t i) { return sim.particles().id[i] == bad; });
  const Vec far{1.0, 1.0};  // well away from the box and its walls
  sim.add_particle(far, 1e-3, 1e-5, 0.5);
  sim.evaluate_forces();
  const Particles& p = sim.particles();
  const Vec weight = p.mass.back() * sim.params().gravity;
  EXPECT_EQ(p.force.back().x, weight.x);
  EXPECT_EQ(p.force.back().y, weight.y);
}

// The count of entries in reach that the automatic choice reads (counted from
// screen_entries entries on: here from 0): the dry entries whose disks
// overlap (a row of disks on a floor, flying apart), either way and on any
// number of threads; a checkpoint carries it, so that a resumed run chooses
// as the original.
TEST(Screen, CountsTheEntriesInReachAndCheckpointsTheCount) {
  for (const ForceWay way : {kScreenNever, kScreenAlways})
    for (const int threads : {1, 2}) {
      Simulation sim = floor_row(ContactSpec{}, 2.0, threads, way, 0);
      sim.advance(1000, {});
      const Particles& p = sim.particles();
      const ContactList& pl = sim.pair_contacts();
      std::size_t touching = 0;
      for (std::size_t i = 0; i < p.size(); ++i)
        for (std::uint32_t k = pl.first[i]; k < pl.first[i + 1]; ++k) {
          const double sum = p.radius[i] + p.radius[pl.partner[k]];
          touching += norm2(p.position[pl.partner[k]] - p.position[i]) < sum * sum ? 1 : 0;
        }
      EXPECT_GT(touching, 5u);
      EXPECT_EQ(sim.pairs_in_reach(), touching);
      BinaryWriter w;
      sim.save_state(w);
      Simulation resumed = floor_row(ContactSpec{}, 2.0, threads, way, 0);
      ASSERT_NE(resumed.pairs_in_reach(), touching);  // the row at the start: more pressed
      BinaryReader r(w.bytes());
      resumed.load_state(r);
      EXPECT_EQ(resumed.pairs_in_reach(), touching);
    }
}

// A broken bond is dry for good: apart, it is a dry pair apart, so the
// engine skips it (ContactBond::live_flags: only an intact bond is seen out
// of reach). The bonded row of disks, flying apart, breaks its bonds; then
// the count of entries evaluated is the count of disks that overlap, as for
// dry disks, on every way, while broken bonds apart are still in the lists.
TEST(Screen, SkipsBrokenBondsApart) {
  for (const ForceWay way : {kScreenNever, kScreenAlways}) {
    Simulation sim = floor_row(bonds(), 2.0, 1, way, 0);
    ASSERT_GT(sim.count_pairs_with(ContactHistory::kBonded), 500u);
    sim.advance(1000, {});
    const Particles& p = sim.particles();
    const ContactList& pl = sim.pair_contacts();
    std::size_t touching = 0, broken_apart = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::uint32_t k = pl.first[i]; k < pl.first[i + 1]; ++k) {
        const double sum = p.radius[i] + p.radius[pl.partner[k]];
        const bool touch = norm2(p.position[pl.partner[k]] - p.position[i]) < sum * sum;
        touching += touch ? 1 : 0;
        broken_apart += !touch && pl.history[k].has(ContactHistory::kBondBroken) ? 1 : 0;
      }
    EXPECT_EQ(sim.count_pairs_with(ContactHistory::kBonded), 0u);
    EXPECT_GT(broken_apart, 10u);
    EXPECT_GT(touching, 5u);
    EXPECT_EQ(sim.pairs_in_reach(), touching);
  }
}

// The screened way on 1 thread and on 2 or 3: the same bits, for the dry law (an
// entry out of reach is dropped), wet laws whose bridges outlive the contact
// (an entry apart but bridged is kept), bonds held in tension, liquid migration, and entries
// between blocks with ids in random order.
TEST(Screen, OtherThreadCountsGiveTheSerialBits) {
  for (const ContactSpec& c : {ContactSpec{}, bonds(), linear_bridges(), migrating_bridges()})
    for (const bool shuffle : {false, true}) {
      const FinalState one = run_with_threads(1, c, 1200, 128, 0, shuffle, kScreenAlways);
      ASSERT_GT(one.cross, 50u);
      ASSERT_GE(one.builds, 2u);
      expect_identical(one, run_with_threads(shuffle ? 3 : 2, c, 1200, 128, 7, shuffle, kScreenAlways));
    }
}

// Over a run the two ways part only by round-off: the row of disks on a
// floor, bouncing (every disk at a wall at times), 1500 steps.
TEST(Screen, ChangesOnlyRoundOff) {
  const auto run = [](int threads, ForceWay way) {
    Simulation sim = floor_row(linear_bridges(), 0.3, threads, way);
    std::uint64_t h = 14695981039346656037ull;
    const Particles& p = sim.particles();
    sim.advance(1500, [&] { hash_bytes(h, p.force.data(), p.force.size() * sizeof(Vec)); });
    return final_state(sim, h);
  };
  // The wall forces do join the sums elsewhere; the disks move at 0.3 m/s.
  expect_round_off_apart(run(1, kScreenNever), run(2, kScreenAlways));
}

// Lists that cross the threshold on the way as particles leave, with
// parallel list builds: the way switches at the same step for any number of
// threads, so the bits are the same.
TEST(Screen, SwitchingWaysWhileParticlesLeaveKeepsTheSerialBits) {
  const FinalState rows = big_box_with_removals(1, kScreenNever);
  ASSERT_LT(rows.entries_min + 100, rows.entries_max);
  const std::size_t mid = (rows.entries_min + rows.entries_max) / 2;
  const FinalState one = big_box_with_removals(1, ForceWay::automatic, mid);
  expect_identical(one, big_box_with_removals(2, ForceWay::automatic, mid));
}

// Blocks sized by the particle count (SimulationParams::max_force_blocks):
// 700 disks in at most 8 blocks of at least 16 are blocks of 88, which shrink
// as disks leave (the top rows, in runs of 100 steps); 1 and 3 threads give
// the same bits, and fewer entries cross blocks than with blocks of 16.
FinalState shrinking_box(int threads, int max_force_blocks,
                         std::vector<std::pair<std::size_t, std::size_t>>* sizes = nullptr) {
  Simulation sim = moving_box(700, 5, threads, linear_bridges(), 16, true, ForceWay::automatic,
                              SimulationParams{}.screen_entries, SimulationParams{}.screen_max_in_reach,
                              max_force_blocks);
  const Particles& p = sim.particles();
  std::uint64_t h = 14695981039346656037ull;
  double top = 0.0;
  for (const Vec& x : p.position) top = std::max(top, x.y);
  std::size_t cross = 0;
  for (int run = 0; run < 12; ++run) {
    if (sizes != nullptr) sizes->emplace_back(p.size(), sim.force_block_size());
    sim.advance(100, [&] {
      hash_bytes(h, p.force.data(), p.force.size() * sizeof(Vec));
      cross += sim.cross_block_entries();
    });
    const double cut = top * (1.0 - 0.02 * run);
    sim.remove_if([&](std::size_t i) { return p.position[i].y > cut; });
  }
  FinalState f = final_state(sim, h);
  f.cross = cross;
  return f;
}

TEST(Threads, BlocksSizedByTheCountGiveTheSerialBits) {
  std::vector<std::pair<std::size_t, std::size_t>> sizes;  // (disks, block) at the start of each run
  const FinalState one = shrinking_box(1, 8, &sizes);
  ASSERT_EQ(sizes.front(), std::make_pair(std::size_t{700}, std::size_t{88}));  // ceil(700 / 8)
  ASSERT_LT(sizes.back().first, 600u);                                         // disks left
  for (const auto& [n, block] : sizes) EXPECT_EQ(block, std::max<std::size_t>(16, (n + 7) / 8)) << n;
  expect_identical(one, shrinking_box(3, 8));
  const FinalState small = shrinking_box(1, 0);  // blocks of 16 throughout
  EXPECT_GT(one.cross, 0u);
  EXPECT_LT(2 * one.cross, small.cross);
}

TEST(Threads, RefusesANegativeBlockLimit) {
  SimulationParams p;
  p.max_force_blocks = -1;
  try {
    Simulation sim(p, make_law(ContactSpec{}));
    FAIL() << "accepted max_force_blocks = -1";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "Simulation: max_force_blocks must be 0 (no limit) or positive");
  }
}

// One block holding everything is the plain serial loop; other block sizes
// change only the order of the sums, i.e. the last bits, not the physics.
TEST(Threads, ForceBlockSizeChangesOnlyRoundOff) {
  const FinalState blocks = run_with_threads(2, linear_bridges(), 1500);
  const FinalState whole = run_with_threads(1, linear_bridges(), 1500, 100000);
  ASSERT_GT(blocks.cross, 50u);
  EXPECT_EQ(whole.cross, 0u);
  expect_round_off_apart(blocks, whole);  // the disks move at about 2 m/s
}

}  // namespace
}  // namespace wetsilo

namespace wetsilo {
namespace {

// Simulation::advance gives the closing half kick of a step together with
// the opening one of the next: the same bits as single steps, with one force
// block and with several (and threads), whatever the run length.
TEST(Advance, GivesTheBitsOfSingleSteps) {
  for (const int block : {100000, 128}) {
    const FinalState single = run_with_threads(1, linear_bridges(), 3000, block);
    ASSERT_GE(single.builds, 3u);
    expect_identical(single, run_with_threads(1, linear_bridges(), 3000, block, 1));
    expect_identical(single, run_with_threads(1, linear_bridges(), 3000, block, 7));
    expect_identical(single, run_with_threads(2, linear_bridges(), 3000, block, 250));
  }
}

}  // namespace
}  // namespace wetsilo
