// The pair list of NeighborSearch::build against a search of every pair:
// exactly the pairs closer than their radii plus the cut, each once, owned by
// the smaller id, each row ordered by partner id; the same list for any
// number of threads. The wall list against a test of every wall.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "wetsilo/neighbor/contact_list.hpp"

namespace wetsilo {
namespace {

// Disks of radii in [0.8, 1.25] mm: a dense cluster (gaps of a few
// microns to a skin), a sparse stream below it (most of the grid's cells
// empty) and, with `stray`, one disk far away (so that the grid's cells grow
// well past the cut: the cap on their number). Ids are shuffled, so the
// owner is not the smaller slot.
Particles scattered_disks(std::size_t dense, std::size_t sparse, bool stray, std::uint32_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Particles p;
  std::vector<ParticleId> ids(dense + sparse + (stray ? 1 : 0));
  for (std::size_t k = 0; k < ids.size(); ++k) ids[k] = static_cast<ParticleId>(k);
  std::shuffle(ids.begin(), ids.end(), rng);
  std::size_t next = 0;
  const auto add = [&](Vec x) {
    const double r = 0.8e-3 + 0.45e-3 * u(rng);
    p.add(ids[next++], x, r, 1.0, 1.0);
  };
  const auto side = static_cast<std::size_t>(std::sqrt(static_cast<double>(dense))) + 1;
  for (std::size_t k = 0; k < dense; ++k)  // a jittered lattice of pitch 2.3 mm
    add({2.3e-3 * static_cast<double>(k % side) + 0.3e-3 * u(rng),
         2.3e-3 * static_cast<double>(k / side) + 0.3e-3 * u(rng)});
  for (std::size_t k = 0; k < sparse; ++k) add({0.05 * u(rng), -0.1 * u(rng)});
  if (stray) add({5.0, 7.0});
  return p;
}

// Every pair (owner id, partner id) closer than r_i + r_j + cut.
std::set<std::pair<ParticleId, ParticleId>> every_close_pair(const Particles& p, double cut) {
  std::set<std::pair<ParticleId, ParticleId>> out;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double c = p.radius[i] + p.radius[j] + cut;
      if (norm2(p.position[j] - p.position[i]) < c * c)
        out.insert({std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])});
    }
  return out;
}

ContactList built(const Particles& p, const NeighborParams& np, int threads) {
  NeighborSearch s;
  s.set_threads(threads);
  ContactList pairs, walls;
  s.build(p, {}, np, pairs, walls);
  return pairs;
}

void expect_every_close_pair(std::size_t dense, std::size_t sparse, bool stray, std::uint32_t seed) {
  const Particles p = scattered_disks(dense, sparse, stray, seed);
  const NeighborParams np{0.5e-3, 0.02e-3, 0.0};
  const ContactList list = built(p, np, 1);
  const auto want = every_close_pair(p, np.skin + np.pair_reach);
  ASSERT_GT(want.size(), dense);  // the cluster is in contact range
  std::set<std::pair<ParticleId, ParticleId>> got;
  ASSERT_EQ(list.first.size(), p.size() + 1);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::uint32_t k = list.first[i]; k < list.first[i + 1]; ++k) {
      const std::uint32_t j = list.partner[k];
      EXPECT_LT(p.id[i], p.id[j]) << "entry " << k << ": the owner has the smaller id";
      if (k > list.first[i]) {
        EXPECT_LT(p.id[list.partner[k - 1]], p.id[j]) << "row " << i << " ordered by id";
      }
      EXPECT_TRUE(got.insert({p.id[i], p.id[j]}).second) << "pair listed twice";
    }
  EXPECT_EQ(got, want);
  EXPECT_EQ(list.size(), want.size());
  // Threads take bands of cell rows above NeighborSearch::kParallelBuildMin:
  // the same list.
  if (p.size() >= NeighborSearch::kParallelBuildMin)
    for (int threads : {2, 3}) {
      const ContactList other = built(p, np, threads);
      EXPECT_EQ(other.first, list.first) << threads << " threads";
      EXPECT_EQ(other.partner, list.partner) << threads << " threads";
    }
}

TEST(NeighborSearch, ListsExactlyThePairsWithinTheCut) { expect_every_close_pair(900, 100, false, 11); }

TEST(NeighborSearch, ListsExactlyThePairsWithinTheCutInBands) { expect_every_close_pair(4800, 200, false, 12); }

TEST(NeighborSearch, ListsExactlyThePairsWithinTheCutInCappedCells) { expect_every_close_pair(900, 100, true, 13); }

// The wall list against a test of every particle with every wall: exactly
// the active walls within r_i plus the cut, each row ascending by wall.
// Slanted walls through the cluster and the stream (as a hopper's), a
// horizontal and a vertical one, walls with open ends, a point, an inactive
// wall and one far from every disk: the cells a wall is binned in must hold
// every particle within reach of it, whichever way it runs.
void expect_every_close_wall(bool stray, std::uint32_t seed) {
  const Particles p = scattered_disks(900, 100, stray, seed);
  const NeighborParams np{0.5e-3, 0.0, 0.02e-3};
  // (a, b, open ends, inactive)
  const auto wall = [](Vec a, Vec b, bool open = false, bool active = true) {
    Segment w;
    w.a = a;
    w.b = b;
    w.cap_a = w.cap_b = !open;
    w.active = active;
    return w;
  };
  const std::vector<Segment> walls = {
      wall({-0.01, 0.08}, {0.08, -0.02}),               // slanted, down to the right
      wall({0.0, -0.12}, {0.06, 0.09}),                 // slanted, steep
      wall({0.012, 0.05}, {0.031, 0.0473}),             // slanted, nearly flat
      wall({-0.02, 0.0301}, {0.09, 0.0301}),            // horizontal through the cluster
      wall({0.0405, -0.11}, {0.0405, 0.08}),            // vertical through both
      wall({0.01, -0.05}, {0.03, -0.03}, true),         // open ends
      wall({0.02, 0.02}, {0.02, 0.02}),                 // a point
      wall({0.0, 0.0}, {0.07, 0.07}, false, false),     // inactive
      wall({3.0, 3.0}, {3.1, 3.2}),                     // away from every disk
  };
  NeighborSearch s;
  ContactList pairs, list;
  s.build(p, walls, np, pairs, list);
  std::set<std::pair<ParticleId, std::uint32_t>> want, got;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::uint32_t w = 0; w < walls.size(); ++w) {
      const double cut = p.radius[i] + np.skin + np.wall_reach;
      if (walls[w].active && closest_on_segment2(prepare(walls[w]), p.position[i]).distance2 < cut * cut)
        want.insert({p.id[i], w});
    }
  ASSERT_GT(want.size(), 150u);  // the walls through the disks have some in reach
  ASSERT_EQ(list.first.size(), p.size() + 1);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::uint32_t k = list.first[i]; k < list.first[i + 1]; ++k) {
      if (k > list.first[i]) {
        EXPECT_LT(list.partner[k - 1], list.partner[k]) << "row " << i << " ascending by wall";
      }
      EXPECT_TRUE(got.insert({p.id[i], list.partner[k]}).second) << "wall listed twice";
    }
  for (std::uint32_t w = 0; w < walls.size(); ++w) {
    const auto count = [&](const auto& set) {
      return std::count_if(set.begin(), set.end(), [&](const auto& e) { return e.second == w; });
    };
    EXPECT_EQ(count(got), count(want)) << "wall " << w;
  }
  EXPECT_EQ(got, want);
}

TEST(NeighborSearch, ListsExactlyTheWallsWithinTheCut) { expect_every_close_wall(false, 21); }

TEST(NeighborSearch, ListsExactlyTheWallsWithinTheCutInCappedCells) { expect_every_close_wall(true, 22); }

}  // namespace
}  // namespace wetsilo
