// End-to-end speed of the paper's default dry discharge (examples/paper/dry.toml):
// fill, settle, discharge, reported as particle-steps per second.
//   build/release/bench/wetsilo_bench --benchmark_filter=DefaultDischarge
#include <benchmark/benchmark.h>

#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/pictures/run_pictures.hpp"
#include "wetsilo/config/silo_config.hpp"
#include "wetsilo/silo/experiment.hpp"

#ifndef WETSILO_SOURCE_DIR
#define WETSILO_SOURCE_DIR "."
#endif

namespace {

wetsilo::SiloSpec default_spec() {
  wetsilo::ConfigReader r(wetsilo::parse_config_file(WETSILO_SOURCE_DIR "/examples/paper/dry.toml"));
  wetsilo::SiloSpec s = wetsilo::read_silo_spec(r);
  (void)wetsilo::io::read_picture_options(r);  // the example's [output] pictures: read, and not drawn here
  r.finish();
  return s;
}

void BM_DefaultDischarge(benchmark::State& state) {
  const wetsilo::SiloSpec spec = default_spec();
  double particle_steps = 0.0;
  for (auto _ : state) {
    const wetsilo::SiloResult r = wetsilo::run_silo(spec);
    particle_steps += r.particle_steps;
    benchmark::DoNotOptimize(r.discharge_time);
  }
  state.counters["particle_steps_per_s"] = benchmark::Counter(particle_steps, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DefaultDischarge)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
