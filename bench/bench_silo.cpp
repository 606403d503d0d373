// Kernels on the state of a discharging silo (examples/paper/dry.toml, 0.3 s
// after the gate opened): unlike the dense box, most list entries here are
// not touching and many particles fly free, as in the runs of a study.
//   SiloForces  the force evaluation alone, positions fixed
//   SiloStep    whole steps (kicks, drift, forces, rebuilds) with the
//               experiment's removal below the outlet every 20 steps
//   build/release/bench/wetsilo_bench --benchmark_filter=Silo
#include <benchmark/benchmark.h>

#include <optional>

#include "wetsilo/io/config_reader.hpp"
#include "wetsilo/io/run_pictures.hpp"
#include "wetsilo/io/silo_config.hpp"
#include "wetsilo/silo/experiment.hpp"

#ifndef WETSILO_SOURCE_DIR
#define WETSILO_SOURCE_DIR "."
#endif

namespace {

double removal_y = 0.0;

const wetsilo::Simulation& discharging_silo() {
  static std::optional<wetsilo::Simulation> state;
  if (state) return *state;
  wetsilo::ConfigReader r(wetsilo::parse_config_file(WETSILO_SOURCE_DIR "/examples/paper/dry.toml"));
  const wetsilo::SiloSpec spec = wetsilo::read_silo_spec(r);
  (void)wetsilo::io::read_picture_options(r);
  r.finish();
  removal_y = -spec.discharge.removal_depth;
  wetsilo::SiloCallbacks cb;
  double gate = -1.0;
  cb.on_gate_open = [&](const wetsilo::Simulation& sim, const std::vector<wetsilo::Vec>&) { gate = sim.time(); };
  cb.on_row = [&](const wetsilo::Simulation& sim, const wetsilo::TimeseriesRow&) {
    if (gate >= 0.0 && !state && sim.time() >= gate + 0.3) state.emplace(sim);
  };
  cb.stop = [&](double) { return state.has_value(); };
  try {
    (void)wetsilo::run_silo(spec, cb);
  } catch (const wetsilo::RunStopped&) {
  }
  return *state;
}

void counters(benchmark::State& state, const wetsilo::Simulation& sim) {
  const auto n = static_cast<double>(sim.particles().size());
  state.counters["particle_steps_per_s"] =
      benchmark::Counter(n * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["pair_entries_per_particle"] = static_cast<double>(sim.pair_contacts().size()) / n;
  state.counters["particles"] = n;
}

void BM_SiloForces(benchmark::State& state) {
  wetsilo::Simulation sim = discharging_silo();
  for (auto _ : state) {
    sim.evaluate_forces();
    benchmark::DoNotOptimize(sim.particles().force.data());
  }
  counters(state, sim);
}
BENCHMARK(BM_SiloForces)->Unit(benchmark::kMicrosecond);

void BM_SiloStep(benchmark::State& state) {
  wetsilo::Simulation sim = discharging_silo();
  double particle_steps = 0.0;
  // As the experiment runs it: runs of 20 steps (Simulation::advance), then the removal.
  for (auto _ : state) {
    sim.advance(20, [&] { particle_steps += static_cast<double>(sim.particles().size()); });
    const wetsilo::Particles& p = sim.particles();
    sim.remove_if([&](std::size_t i) { return p.position[i].y < removal_y; });
  }
  counters(state, sim);
  state.counters["particle_steps_per_s"] = benchmark::Counter(particle_steps, benchmark::Counter::kIsRate);
  state.counters["list_builds"] = static_cast<double>(sim.list_builds());
}
BENCHMARK(BM_SiloStep)->Unit(benchmark::kMicrosecond);

}  // namespace
