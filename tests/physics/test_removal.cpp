// Removing particles (the silo's outflow) keeps the neighbour lists: the rows
// of the leavers and the entries pointing to them go, the rest keep their
// order and histories, and no rebuild is needed (Simulation::remove_if).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "wetsilo/sim/dense_box.hpp"

namespace wetsilo {
namespace {

using PairKey = std::pair<ParticleId, ParticleId>;

// (owner id, partner id) -> shear history of every pair entry.
std::map<PairKey, double> pair_histories(const Simulation& sim) {
  const Particles& p = sim.particles();
  const ContactList& l = sim.pair_contacts();
  std::map<PairKey, double> h;
  for (std::size_t i = 0; i + 1 < l.first.size(); ++i)
    for (std::uint32_t k = l.first[i]; k < l.first[i + 1]; ++k) h[{p.id[i], p.id[l.partner[k]]}] = l.history[k].shear;
  return h;
}

std::map<ParticleId, Vec> forces_by_id(const Simulation& sim) {
  std::map<ParticleId, Vec> f;
  for (std::size_t i = 0; i < sim.particles().size(); ++i) f[sim.particles().id[i]] = sim.particles().force[i];
  return f;
}

// A polydisperse frictional packing in motion, with sheared contacts, and
// force blocks of 64 so that the removal shifts the block boundaries.
Simulation sheared_box() {
  DenseBoxSpec b;
  b.count = 600;
  b.spread = 0.005;  // radii 0.995-1.005 mm on a 2.0 mm lattice: most neighbours touch
  b.speed = 0.3;
  b.seed = 11;
  b.force_block = 64;
  b.floor_segments = 5;
  Simulation sim = make_dense_box(b);
  sim.initialize();
  for (int s = 0; s < 1000; ++s) sim.step();
  return sim;
}

bool leaves(const Simulation& sim, std::size_t i) {
  const Vec x = sim.particles().position[i];
  return x.x < 0.012 || (x.y > 0.02 && x.y < 0.026);  // a band at the side and one across
}

TEST(Removal, KeepsTheEntriesBetweenStayersWithTheirHistories) {
  Simulation sim = sheared_box();
  const std::map<PairKey, double> before = pair_histories(sim);
  std::size_t sheared = 0;
  for (const auto& [k, s] : before) sheared += s != 0.0 ? 1 : 0;
  ASSERT_GT(sheared, 200u);  // the histories matter
  const std::uint64_t builds = sim.list_builds();
  std::vector<std::pair<ParticleId, double>> removed;
  sim.remove_if([&](std::size_t i) { return leaves(sim, i); }, &removed);
  ASSERT_GT(removed.size(), 60u);
  ASSERT_LT(removed.size(), 350u);
  std::vector<ParticleId> gone;
  for (const auto& r : removed) gone.push_back(r.first);
  std::sort(gone.begin(), gone.end());
  const auto left = [&](ParticleId id) { return std::binary_search(gone.begin(), gone.end(), id); };
  std::map<PairKey, double> expected;
  for (const auto& [k, s] : before)
    if (!left(k.first) && !left(k.second)) expected[k] = s;
  EXPECT_EQ(pair_histories(sim), expected);  // the same entries, the same history bits
  EXPECT_EQ(sim.list_builds(), builds);
  sim.evaluate_forces();
  EXPECT_EQ(sim.list_builds(), builds);  // still valid: no rebuild
}

// The compacted lists give the forces of lists rebuilt from scratch at the
// same state (histories carried over by id), up to the order of the sums:
// the partner slots follow the particles' new slots.
TEST(Removal, ForcesMatchARebuiltList) {
  Simulation kept = sheared_box();
  kept.remove_if([&](std::size_t i) { return leaves(kept, i); });
  Simulation rebuilt = kept;
  rebuilt.set_wall_active(0, true);  // marks the lists stale: rebuilt at the next force evaluation
  const std::uint64_t builds = kept.list_builds();
  for (int s = 0; s < 20; ++s) {
    kept.step();
    rebuilt.step();
  }
  ASSERT_EQ(rebuilt.list_builds(), builds + 1);
  ASSERT_EQ(kept.list_builds(), builds);
  const auto fk = forces_by_id(kept), fr = forces_by_id(rebuilt);
  ASSERT_EQ(fk.size(), fr.size());
  double fmax = 0.0, diff = 0.0;
  for (const auto& [id, f] : fk) {
    fmax = std::max(fmax, norm(f));
    diff = std::max(diff, norm(f - fr.at(id)));
  }
  ASSERT_GT(fmax, 0.0);
  EXPECT_LT(diff, 1e-9 * fmax) << diff << " N of " << fmax;  // a wrong partner slot: percents
}

}  // namespace
}  // namespace wetsilo
