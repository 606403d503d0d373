// Kernels of one time step on a dense 2D packing (src/wetsilo/sim/dense_box),
// for 10^3 .. 10^6 disks:
//   ContactLoop   the force evaluation (pairs + walls), positions fixed
//   Step          whole velocity-Verlet steps (kicks, drift, forces, list
//                 rebuilds when the skin is used up), in runs of 10 as
//                 Simulation::advance takes them, 1 and 2 threads
//   NeighborBuild the Verlet-list build with history transfer
//   WallContacts  one row of disks resting on a floor of N/10 segments
// Counters: particle_steps_per_s (disks x evaluations / s) and
// bytes_per_particle (Simulation::memory_bytes() / N: every array it holds).
//   build/release/bench/wetsilo_bench --benchmark_filter='ContactLoop|Step|Neighbor|Wall'
#include <benchmark/benchmark.h>

#include "wetsilo/sim/dense_box.hpp"

namespace {

using wetsilo::DenseBoxSpec;
using wetsilo::Simulation;

void set_counters(benchmark::State& state, const Simulation& sim, int steps_per_iteration = 1) {
  const auto n = static_cast<double>(sim.particles().size());
  state.counters["particle_steps_per_s"] = benchmark::Counter(
      n * static_cast<double>(state.iterations()) * steps_per_iteration, benchmark::Counter::kIsRate);
  state.counters["bytes_per_particle"] = static_cast<double>(sim.memory_bytes()) / n;
}

DenseBoxSpec box(benchmark::State& state) {
  DenseBoxSpec b;
  b.count = static_cast<std::size_t>(state.range(0));
  b.speed = 0.05;
  return b;
}

void BM_ContactLoop(benchmark::State& state) {
  Simulation sim = wetsilo::make_dense_box(box(state));
  sim.initialize();
  for (auto _ : state) {
    sim.evaluate_forces();
    benchmark::DoNotOptimize(sim.particles().force.data());
  }
  set_counters(state, sim);
}
BENCHMARK(BM_ContactLoop)->RangeMultiplier(10)->Range(1000, 1000000)->Unit(benchmark::kMillisecond);

void BM_Step(benchmark::State& state) {
  DenseBoxSpec b = box(state);
  b.threads = static_cast<int>(state.range(1));
  Simulation sim = wetsilo::make_dense_box(b);
  sim.initialize();
  for (int s = 0; s < 5; ++s) sim.step();
  // As the experiment steps: runs of kSteps (Simulation::advance, whose
  // closing half kicks go with the next opening ones).
  constexpr int kSteps = 10;
  for (auto _ : state) sim.advance(kSteps, {});
  set_counters(state, sim, kSteps);
  state.counters["list_builds"] = static_cast<double>(sim.list_builds());
}
BENCHMARK(BM_Step)
    ->ArgsProduct({{1000, 10000, 100000, 1000000}, {1, 2}})
    ->ArgNames({"n", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_NeighborBuild(benchmark::State& state) {
  Simulation sim = wetsilo::make_dense_box(box(state));
  sim.initialize();
  wetsilo::NeighborSearch search;
  wetsilo::ContactList pairs = sim.pair_contacts(), walls = sim.wall_contacts();
  const wetsilo::NeighborParams np{sim.params().skin, 0.0, 0.0};
  for (auto _ : state) {
    search.archive(sim.particles(), pairs, walls);
    search.build(sim.particles(), sim.walls(), np, pairs, walls);
    benchmark::DoNotOptimize(pairs.partner.data());
  }
  set_counters(state, sim);
  state.counters["pair_entries_per_particle"] =
      static_cast<double>(pairs.size()) / static_cast<double>(sim.particles().size());
}
BENCHMARK(BM_NeighborBuild)->RangeMultiplier(10)->Range(1000, 1000000)->Unit(benchmark::kMillisecond);

void BM_WallContacts(benchmark::State& state) {
  DenseBoxSpec b = box(state);
  b.columns = b.count;
  b.floor_segments = b.count / 10;
  Simulation sim = wetsilo::make_dense_box(b);
  sim.initialize();
  for (auto _ : state) {
    sim.evaluate_forces();
    benchmark::DoNotOptimize(sim.particles().force.data());
  }
  set_counters(state, sim);
  state.counters["wall_entries_per_particle"] =
      static_cast<double>(sim.wall_contacts().size()) / static_cast<double>(sim.particles().size());
}
BENCHMARK(BM_WallContacts)->RangeMultiplier(10)->Range(1000, 1000000)->Unit(benchmark::kMillisecond);

}  // namespace
