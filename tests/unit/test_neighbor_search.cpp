// The pair list of NeighborSearch::build against a search of every pair:
// exactly the pairs closer than their radii plus the cut, each once, owned by
// the smaller id, each row ordered by partner id; the same list for any
// number of threads.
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

}  // namespace
}  // namespace wetsilo
