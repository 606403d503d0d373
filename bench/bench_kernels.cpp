// Kernels of one time step on a dense 2D packing (src/wetsilo/sim/dense_box),
// for 10^3 .. 10^6 disks:
//   ContactLoop   the force evaluation (pairs + walls), positions fixed;
//                 counters: entries in reach, entries across force blocks
//   Step          whole velocity-Verlet steps (kicks, drift, forces, list
//                 rebuilds when the skin is used up), in runs of 10 as
//                 Simulation::advance takes them, 1 and 2 threads
//   NeighborBuild the Verlet-list build with history transfer
//   WallContacts  one row of disks resting on a floor of N/10 segments
//   ContactLoopWays  the force evaluation taken row by row (screen 0) or
//                 screened (screen 1) at any size (SimulationParams::
//                 force_way; automatic picks one by the list's size and the
//                 entries in reach)
//   Scaling       a 10^4 and a 10^6 box in turns, so that both see the same
//                 load on a shared machine: the cost of a particle-step at
//                 10^6 over that at 10^4 (kernel 0: contact loop, 1: step)
//   WaysInterleaved  the same box twice, one copy taken row by row and one
//                 screened, in turns: speedup = time(rows) / time(screen);
//                 radii spread (per mille) 200 as elsewhere, or less for more
//                 entries in reach (0: every lattice neighbour pressed)
//   ContactLoopCopies  copies of the 10^4 box evaluated in turn, all the same
//                 state (seeds 0) or each its own (seeds 1): the same memory,
//                 the same work; the copies that are alike let the branch
//                 predictor learn which entries are in reach
// Counters: particle_steps_per_s (disks x evaluations / s) and
// bytes_per_particle (Simulation::memory_bytes() / N: every array it holds).
//   build/release/bench/wetsilo_bench --benchmark_filter='ContactLoop|Step|Neighbor|Wall'
#include <benchmark/benchmark.h>

#include <chrono>
#include <utility>
#include <vector>

#include "list_builds.hpp"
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

void contact_loop(benchmark::State& state, const DenseBoxSpec& b) {
  Simulation sim = wetsilo::make_dense_box(b);
  sim.initialize();
  for (auto _ : state) {
    sim.evaluate_forces();
    benchmark::DoNotOptimize(sim.particles().force.data());
  }
  set_counters(state, sim);
  state.counters["pair_entries"] = static_cast<double>(sim.pair_contacts().size());
  state.counters["in_reach"] =
      static_cast<double>(sim.pairs_in_reach()) / static_cast<double>(sim.pair_contacts().size());
  // Entries whose partner is in another force block (the deferred path).
  state.counters["cross_block"] =
      static_cast<double>(sim.cross_block_entries()) / static_cast<double>(sim.pair_contacts().size());
}

void BM_ContactLoop(benchmark::State& state) { contact_loop(state, box(state)); }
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
  const std::size_t entries = wetsilo_bench::time_list_builds(state, sim);
  set_counters(state, sim);
  state.counters["pair_entries_per_particle"] =
      static_cast<double>(entries) / static_cast<double>(sim.particles().size());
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

void BM_ContactLoopWays(benchmark::State& state) {
  DenseBoxSpec b = box(state);
  b.force_way = state.range(1) != 0 ? wetsilo::ForceWay::screen : wetsilo::ForceWay::rows;
  contact_loop(state, b);
}
BENCHMARK(BM_ContactLoopWays)
    ->ArgsProduct({{1000, 10000, 30000, 100000, 1000000}, {0, 1}})
    ->ArgNames({"n", "screen"})
    ->Unit(benchmark::kMillisecond);

// Two simulations in turns, the order swapped every turn; turn(sim, which)
// advances one and returns its particle-steps. Seconds and particle-steps of
// each.
template <class Turn>
std::pair<double, double> interleave(benchmark::State& state, Simulation (&sims)[2], Turn&& turn, double (&work)[2]) {
  using clock = std::chrono::steady_clock;
  double seconds[2] = {0.0, 0.0};
  work[0] = work[1] = 0.0;
  int k = 0;
  for (auto _ : state) {
    for (const int s : {k % 2, 1 - k % 2}) {
      const auto start = clock::now();
      work[s] += turn(sims[s], s);
      seconds[s] += std::chrono::duration<double>(clock::now() - start).count();
    }
    ++k;
  }
  return {seconds[0], seconds[1]};
}

// One unit of a kernel on sim: a force evaluation (kernel 0) or a run of 10
// steps (kernel 1); returns its particle-steps.
double kernel_unit(Simulation& sim, int kernel) {
  const auto n = static_cast<double>(sim.particles().size());
  if (kernel == 0) {
    sim.evaluate_forces();
    benchmark::DoNotOptimize(sim.particles().force.data());
    return n;
  }
  sim.advance(10, {});
  return 10.0 * n;
}

void BM_Scaling(benchmark::State& state) {
  const int kernel = static_cast<int>(state.range(0));
  DenseBoxSpec small, large;
  small.count = 10000;
  large.count = 1000000;
  small.speed = large.speed = 0.05;
  Simulation sims[2] = {wetsilo::make_dense_box(small), wetsilo::make_dense_box(large)};
  for (Simulation& sim : sims) sim.initialize();
  double work[2];
  // 100 units of the small box per unit of the large one: equal work.
  const auto [t_small, t_large] = interleave(
      state, sims,
      [&](Simulation& sim, int s) {
        double w = 0.0;
        for (int r = 0; r < (s == 0 ? 100 : 1); ++r) w += kernel_unit(sim, kernel);
        return w;
      },
      work);
  state.counters["rate_1e4"] = work[0] / t_small;
  state.counters["rate_1e6"] = work[1] / t_large;
  state.counters["cost_ratio"] = (t_large / work[1]) / (t_small / work[0]);
}
BENCHMARK(BM_Scaling)->ArgName("kernel")->Arg(0)->Arg(1)->Iterations(30)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_WaysInterleaved(benchmark::State& state) {
  DenseBoxSpec b = box(state);
  const int kernel = static_cast<int>(state.range(1));
  b.spread = static_cast<double>(state.range(2)) / 1000.0;  // 0: every lattice neighbour pressed
  b.force_way = wetsilo::ForceWay::rows;
  Simulation rows = wetsilo::make_dense_box(b);
  b.force_way = wetsilo::ForceWay::screen;
  Simulation sims[2] = {std::move(rows), wetsilo::make_dense_box(b)};
  for (Simulation& sim : sims) sim.initialize();
  const int reps = static_cast<int>(std::max<std::int64_t>(1, 1000000 / state.range(0)));
  double work[2];
  const auto [t_rows, t_screen] = interleave(
      state, sims,
      [&](Simulation& sim, int) {
        double w = 0.0;
        for (int r = 0; r < reps; ++r) w += kernel_unit(sim, kernel);
        return w;
      },
      work);
  state.counters["rate_rows"] = work[0] / t_rows;
  state.counters["rate_screen"] = work[1] / t_screen;
  state.counters["speedup"] = (t_rows / work[0]) / (t_screen / work[1]);
  state.counters["in_reach"] = static_cast<double>(sims[1].pairs_in_reach()) /
                               static_cast<double>(sims[1].pair_contacts().size());
}
BENCHMARK(BM_WaysInterleaved)
    ->ArgsProduct({{1000, 10000, 30000, 100000, 1000000}, {0, 1}, {200}})
    ->ArgsProduct({{10000, 100000}, {0}, {0, 3, 5, 8}})
    ->ArgNames({"n", "kernel", "spread_permille"})
    ->Iterations(20)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_ContactLoopCopies(benchmark::State& state) {
  const auto copies = static_cast<std::size_t>(state.range(0));
  std::vector<Simulation> sims;
  for (std::size_t c = 0; c < copies; ++c) {
    DenseBoxSpec b;
    b.count = 10000;
    b.speed = 0.05;
    b.seed = state.range(1) != 0 ? 1 + c : 1;
    b.force_way = state.range(2) != 0 ? wetsilo::ForceWay::screen : wetsilo::ForceWay::rows;
    sims.push_back(wetsilo::make_dense_box(b));
    sims.back().initialize();
  }
  for (auto _ : state)
    for (Simulation& sim : sims) {
      sim.evaluate_forces();
      benchmark::DoNotOptimize(sim.particles().force.data());
    }
  state.counters["particle_steps_per_s"] = benchmark::Counter(
      1e4 * static_cast<double>(copies) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ContactLoopCopies)
    ->ArgsProduct({{10}, {0, 1}, {0, 1}})
    ->ArgNames({"copies", "seeds", "screen"})
    ->Unit(benchmark::kMillisecond);

}  // namespace
