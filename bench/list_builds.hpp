// The list build as Simulation::rebuild runs it (NeighborSearch: the
// histories archived, the pair and wall lists searched, ordered and given
// their histories), timed on a fixed state; shared by the kernel and silo
// suites.
#pragma once

#include <benchmark/benchmark.h>

#include <cstddef>

#include "wetsilo/sim/simulation.hpp"

namespace wetsilo_bench {

/// Builds the lists of `sim`'s current state once per iteration; returns the
/// pair entries of the last build.
inline std::size_t time_list_builds(benchmark::State& state, const wetsilo::Simulation& sim) {
  wetsilo::NeighborSearch search;
  wetsilo::ContactList pairs = sim.pair_contacts(), walls = sim.wall_contacts();
  const wetsilo::NeighborParams np{sim.params().skin, 0.0, 0.0};
  for (auto _ : state) {
    search.archive(sim.particles(), pairs, walls);
    search.build(sim.particles(), sim.walls(), np, pairs, walls);
    benchmark::DoNotOptimize(pairs.partner.data());
  }
  return pairs.size();
}

}  // namespace wetsilo_bench
