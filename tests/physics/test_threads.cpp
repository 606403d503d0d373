// Threads inside one simulation change nothing in the result, bit for bit:
// the threaded force loop sums each particle's contact forces in the serial
// loop's order (src/wetsilo/sim/simulation.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <vector>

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
};

// FNV-1a over raw bytes: any difference in any bit of any step shows.
void hash_bytes(std::uint64_t& h, const void* data, std::size_t n) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (std::size_t k = 0; k < n; ++k) h = (h ^ b[k]) * 1099511628211ull;
}

ContactSpec linear_bridges() {
  ContactSpec c;
  c.model = "bridge_linear";
  c.max_bridge_force = 5e-4;
  c.rupture_distance = 2e-5;
  return c;
}

// Liquid migration: films move into bridges and back after the force pass,
// in a fixed order; the films are hashed too.
ContactSpec migrating_bridges() {
  ContactSpec c;
  c.model = "willett";
  c.bridge_volume = 0.5e-12;
  c.liquid_per_particle = 1.5e-12;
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
Simulation moving_box(std::size_t count, std::uint64_t seed, int threads, const ContactSpec& contact, int force_block,
                      bool shuffle) {
  DenseBoxSpec b;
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
                            int force_block = 128, int advance = 0, bool shuffle = false) {
  Simulation sim = moving_box(700, 5, threads, contact, force_block, shuffle);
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

// Fixed-volume capillary bridges between unequal spheres: the law keeps a
// cache of the last radii seen, so each thread needs its own copy of it.
TEST(Threads, CapillaryLawCacheIsNotShared) {
  ContactSpec c;
  c.model = "willett";
  c.bridge_volume = 0.5e-12;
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
FinalState big_box_with_removals(int threads) {
  Simulation sim = moving_box(6000, 9, threads, linear_bridges(), 1024, true);
  const Particles& p = sim.particles();
  std::uint64_t h = 14695981039346656037ull;
  double top = 0.0;
  for (const Vec& x : p.position) top = std::max(top, x.y);
  for (int run = 0; run < 60; ++run) {
    sim.advance(50, [&] {
      hash_bytes(h, p.force.data(), p.force.size() * sizeof(Vec));
      hash_bytes(h, p.torque.data(), p.torque.size() * sizeof(double));
    });
    const double cut = top * (1.0 - 0.002 * run);  // the top rows leave, a few at a time
    sim.remove_if([&](std::size_t i) { return p.position[i].y > cut; });
  }
  return final_state(sim, h);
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

// One block holding everything is the plain serial loop; other block sizes
// change only the order of the sums, i.e. the last bits, not the physics.
TEST(Threads, ForceBlockSizeChangesOnlyRoundOff) {
  const FinalState blocks = run_with_threads(2, linear_bridges(), 1500);
  const FinalState whole = run_with_threads(1, linear_bridges(), 1500, 100000);
  ASSERT_GT(blocks.cross, 50u);
  EXPECT_EQ(whole.cross, 0u);
  ASSERT_EQ(blocks.id, whole.id);
  EXPECT_NE(blocks.force_hash, whole.force_hash);  // the sums do run in another order
  double dx = 0.0, dv = 0.0;
  for (std::size_t i = 0; i < whole.position.size(); ++i) {
    dx = std::max(dx, norm(blocks.position[i] - whole.position[i]));
    dv = std::max(dv, norm(blocks.velocity[i] - whole.velocity[i]));
  }
  EXPECT_LT(dx, 1e-12);  // m, after 1500 steps; the disks are 1 mm
  EXPECT_LT(dv, 1e-9);   // m/s; they move at about 2 m/s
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
