// Kernels on the state of a discharging silo (examples/paper/dry.toml, 0.3 s
// after the gate opened): unlike the dense box, most list entries here are
// not touching and many particles fly free, as in the runs of a study.
//   SiloForces  the force evaluation alone, positions fixed
//   SiloStep    whole steps (kicks, drift, forces, rebuilds) with the
//               experiment's removal below the outlet every 20 steps
//   SiloListBuild  one list build of that state (a trial's discharge
//               builds every 100 steps or so)
// and on settled piles: SettledSilo* (the fall's pile of dry.toml, wet and
// bonded), StudyPileStep (the denser piles that the paper studies make by
// radius expansion).
//   build/release/bench/wetsilo_bench --benchmark_filter=Silo
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "list_builds.hpp"
#include "wetsilo/core/rng.hpp"
#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/pictures/run_pictures.hpp"
#include "wetsilo/config/silo_config.hpp"
#include "wetsilo/silo/experiment.hpp"
#include "wetsilo/silo/geometry.hpp"

#ifndef WETSILO_SOURCE_DIR
#define WETSILO_SOURCE_DIR "."
#endif

namespace {

double removal_y = 0.0;
double big_removal_y = 0.0;

// The run's state `after` seconds after the gate opened.
wetsilo::Simulation state_after_gate(const wetsilo::SiloSpec& spec, double after) {
  std::optional<wetsilo::Simulation> state;
  wetsilo::SiloCallbacks cb;
  double gate = -1.0;
  cb.on_gate_open = [&](const wetsilo::Simulation& sim, const std::vector<wetsilo::Vec>&) { gate = sim.time(); };
  cb.on_row = [&](const wetsilo::Simulation& sim, const wetsilo::TimeseriesRow&) {
    if (gate >= 0.0 && !state && sim.time() >= gate + after) state.emplace(sim);
  };
  cb.stop = [&](double) { return state.has_value(); };
  try {
    (void)wetsilo::run_silo(spec, cb);
  } catch (const wetsilo::RunStopped&) {
  }
  if (!state) throw std::runtime_error("bench: the silo run ended before the state was taken");
  return *std::move(state);
}

// The silo of examples/paper/NAME.toml.
wetsilo::SiloSpec paper_spec(const char* name) {
  wetsilo::ConfigReader r(
      wetsilo::parse_config_file(std::string(WETSILO_SOURCE_DIR "/examples/paper/") + name + ".toml"));
  const wetsilo::SiloSpec spec = wetsilo::read_silo_spec(r);
  (void)wetsilo::io::read_picture_options(r);
  r.finish();
  return spec;
}

wetsilo::SiloSpec paper_dry_spec() { return paper_spec("dry"); }

// The silo of examples/paper/dry.toml with config overrides (key=value).
wetsilo::SiloSpec paper_dry_spec_with(std::initializer_list<const char*> overrides) {
  toml::table cfg = wetsilo::parse_config_file(WETSILO_SOURCE_DIR "/examples/paper/dry.toml");
  for (const char* o : overrides) wetsilo::apply_override(cfg, o);
  wetsilo::ConfigReader r(std::move(cfg));
  const wetsilo::SiloSpec spec = wetsilo::read_silo_spec(r);
  (void)wetsilo::io::read_picture_options(r);
  r.finish();
  return spec;
}

const wetsilo::Simulation& discharging_silo() {
  static std::optional<wetsilo::Simulation> state;
  if (state) return *state;
  const wetsilo::SiloSpec spec = paper_dry_spec();
  removal_y = -spec.discharge.removal_depth;
  state.emplace(state_after_gate(spec, 0.3));
  return *state;
}

void counters(benchmark::State& state, const wetsilo::Simulation& sim) {
  const auto n = static_cast<double>(sim.particles().size());
  state.counters["particle_steps_per_s"] =
      benchmark::Counter(n * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["pair_entries_per_particle"] = static_cast<double>(sim.pair_contacts().size()) / n;
  state.counters["wall_entries_per_particle"] = static_cast<double>(sim.wall_contacts().size()) / n;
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

// The list build of the discharging silo (NeighborSearch: the histories
// archived, the pair and wall lists searched, ordered and given their
// histories), as Simulation::rebuild runs it, without the spatial sort of
// every sort_every-th build. A trial's discharge builds its lists every
// 100 steps or so (4313 times in the 435088 steps of fig7 mono-dry/6/0).
void BM_SiloListBuild(benchmark::State& state) {
  const wetsilo::Simulation& sim = discharging_silo();
  const std::size_t entries = wetsilo_bench::time_list_builds(state, sim);
  state.counters["particles"] = static_cast<double>(sim.particles().size());
  state.counters["pair_entries"] = static_cast<double>(entries);
}
BENCHMARK(BM_SiloListBuild)->Unit(benchmark::kMicrosecond);

// The settled pile just before the gate opens (the same run): every contact
// of the packing in reach, as in a trial's settling and jam window.
wetsilo::Simulation settled_pile(const wetsilo::SiloSpec& spec) {
  std::optional<wetsilo::Simulation> state;
  wetsilo::SiloCallbacks cb;
  cb.on_gate_open = [&](const wetsilo::Simulation& sim, const std::vector<wetsilo::Vec>&) { state.emplace(sim); };
  cb.stop = [&](double) { return state.has_value(); };
  try {
    (void)wetsilo::run_silo(spec, cb);
  } catch (const wetsilo::RunStopped&) {
  }
  if (!state) throw std::runtime_error("bench: the silo never opened its gate");
  return *std::move(state);
}

const wetsilo::Simulation& settled_silo() {
  static const wetsilo::Simulation state = settled_pile(paper_dry_spec());
  return state;
}

// The same pile of examples/paper/NAME.toml, wetted with the gate still
// closed and run 200 steps: a bridge or a bond at every contact, as in a wet
// trial's jam window.
wetsilo::Simulation wetted_pile(const char* name) {
  wetsilo::Simulation sim = settled_pile(paper_spec(name));
  sim.start_wetting();
  sim.advance(200, {});
  return sim;
}

// The paper's bridge law (wet-0.0005N.toml, F_cmax = 0.0005 N) and its
// contact bond (bond.toml).
const wetsilo::Simulation& wet_settled_silo() {
  static const wetsilo::Simulation state = wetted_pile("wet-0.0005N");
  return state;
}
const wetsilo::Simulation& bonded_settled_silo() {
  static const wetsilo::Simulation state = wetted_pile("bond");
  return state;
}

/// The share of the pair entries whose disks overlap.
double touching_share(const wetsilo::Simulation& sim) {
  const wetsilo::Particles& p = sim.particles();
  const wetsilo::ContactList& l = sim.pair_contacts();
  std::size_t on = 0;
  for (std::size_t i = 0; i + 1 < l.first.size(); ++i)
    for (std::uint32_t k = l.first[i]; k < l.first[i + 1]; ++k) {
      const std::uint32_t j = l.partner[k];
      on += wetsilo::norm(p.position[j] - p.position[i]) < p.radius[i] + p.radius[j] ? 1 : 0;
    }
  return l.size() > 0 ? static_cast<double>(on) / static_cast<double>(l.size()) : 0.0;
}

// way 0: rows (an entry at a time), 1: lanes (the law four at a time).
wetsilo::ForceWay way_of(const benchmark::State& state) {
  return state.range(0) != 0 ? wetsilo::ForceWay::lanes : wetsilo::ForceWay::rows;
}

// The force pass of a copy of `state0`, the way the benchmark's argument names.
void forces_by_way(benchmark::State& state, const wetsilo::Simulation& state0) {
  wetsilo::Simulation sim = state0;
  sim.set_force_way(way_of(state));
  for (auto _ : state) {
    sim.evaluate_forces();
    benchmark::DoNotOptimize(sim.particles().force.data());
  }
  counters(state, sim);
  state.counters["touching_share"] = touching_share(sim);
}

void BM_SettledSiloForces(benchmark::State& state) { forces_by_way(state, settled_silo()); }
BENCHMARK(BM_SettledSiloForces)->ArgName("lanes")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The discharging silo's force pass by way (BM_SiloForces takes the automatic choice).
void BM_SiloForcesWays(benchmark::State& state) { forces_by_way(state, discharging_silo()); }
BENCHMARK(BM_SiloForcesWays)->ArgName("lanes")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// Whole steps of a settled pile, runs of 20 (the gate closed).
void settled_steps(benchmark::State& state, const wetsilo::Simulation& pile) {
  wetsilo::Simulation sim = pile;
  for (auto _ : state) sim.advance(20, {});
  counters(state, sim);
  state.counters["particle_steps_per_s"] = benchmark::Counter(
      20.0 * static_cast<double>(sim.particles().size()) * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate);
  state.counters["touching_share"] = touching_share(sim);
}

// The dry pile (a trial's settling).
void BM_SettledSiloStep(benchmark::State& state) { settled_steps(state, settled_silo()); }
BENCHMARK(BM_SettledSiloStep)->Unit(benchmark::kMicrosecond);

// The piles of the paper's jamming studies (examples/paper/study-fig7.toml and
// study-fig8.toml): made in place by radius expansion (sample.generation =
// "expansion"), denser than the fall's pile (porosity 0.19 for equal disks,
// against 0.25), so more of its entries touch. study:0 the equal disks of
// Fig. 7's mono conditions (R = 1 mm), study:1 the polydisperse ones (R in
// [0.8, 1.25] mm). A trial's settling and a jam's quiet window run on such
// a pile.
const wetsilo::Simulation& study_pile(bool poly) {
  static std::optional<wetsilo::Simulation> mono, spread;
  std::optional<wetsilo::Simulation>& state = poly ? spread : mono;
  if (!state)
    state.emplace(settled_pile(poly ? paper_dry_spec_with({"sample.generation=expansion",
                                                          "sample.radius_min=0.0008", "sample.radius_max=0.00125"})
                                    : paper_dry_spec_with({"sample.generation=expansion"})));
  return *state;
}
void BM_StudyPileStep(benchmark::State& state) { settled_steps(state, study_pile(state.range(0) != 0)); }
BENCHMARK(BM_StudyPileStep)->ArgName("poly")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The wet pile (wet_settled_silo): the bridge law's kernel.
void BM_WetSettledSiloStep(benchmark::State& state) {
  settled_steps(state, wet_settled_silo());
  state.counters["bridges_formed_at_wetting"] = static_cast<double>(wet_settled_silo().events().bridges_formed);
}
BENCHMARK(BM_WetSettledSiloStep)->Unit(benchmark::kMicrosecond);

// The bonded pile (bonded_settled_silo): the contact bond's kernel.
void BM_BondedSettledSiloStep(benchmark::State& state) { settled_steps(state, bonded_settled_silo()); }
BENCHMARK(BM_BondedSettledSiloStep)->Unit(benchmark::kMicrosecond);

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

// A silo of 10^5 disks (the thread target): the paper's contacts and
// density, radii uniform in [0.9, 1.1] mm, a silo 0.5 m wide and 1.1 m high
// with a 60 degree hopper and a 30 mm outlet (xi = 15). The disks start on a
// triangular lattice of pitch 2.2 mm filling the interior from the gate up,
// settle for 0.02 s, and the state is taken 0.1 s after the gate opened, when
// the flow through the outlet has started and disks are being removed.
constexpr std::size_t kBigSiloDisks = 100000;

std::vector<wetsilo::InitialDisk> lattice_in(const wetsilo::SiloGeometry& geo, double pitch, double rmax,
                                             std::size_t count, double rmin, wetsilo::Rng& rng) {
  std::vector<wetsilo::InitialDisk> disks;
  const double dy = pitch * std::sqrt(3.0) / 2.0;
  for (std::size_t row = 0; disks.size() < count; ++row) {
    const double y = rmax * 1.01 + static_cast<double>(row) * dy;
    if (y > geo.height - rmax) throw std::runtime_error("big silo: the lattice does not fit");
    const double x0 = -0.5 * geo.width + rmax + (row % 2 == 1 ? 0.5 * pitch : 0.0);
    for (double x = x0; x < 0.5 * geo.width - rmax && disks.size() < count; x += pitch)
      if (geo.clearance({x, y}) > rmax * 1.01) disks.push_back({{x, y}, rng.uniform(rmin, rmax), {}, 0.0});
  }
  return disks;
}

const wetsilo::Simulation& big_silo() {
  static std::optional<wetsilo::Simulation> state;
  if (state) return *state;
  toml::table cfg = wetsilo::parse_config_file(WETSILO_SOURCE_DIR "/examples/paper/dry.toml");
  for (const char* o : {"silo.width=0.5", "silo.height=1.1", "silo.outlet_width=0.03", "sample.radius_min=0.0009",
                        "sample.radius_max=0.0011", "settle.min_time=0.02", "settle.max_time=0.02",
                        "parallel.threads=2"})
    wetsilo::apply_override(cfg, o);
  wetsilo::ConfigReader r(std::move(cfg));
  wetsilo::SiloSpec spec = wetsilo::read_silo_spec(r);
  (void)wetsilo::io::read_picture_options(r);
  r.finish();
  wetsilo::Rng rng(spec.seed);
  spec.sample.source = "file";
  spec.sample.file_settled = false;
  spec.sample.initial = lattice_in(wetsilo::SiloGeometry(spec.geometry), 2.2e-3, spec.sample.radius_max,
                                   kBigSiloDisks, spec.sample.radius_min, rng);
  spec.sample.count = spec.sample.initial.size();
  big_removal_y = -spec.discharge.removal_depth;
  state.emplace(state_after_gate(spec, 0.1));
  return *state;
}

void BM_BigSiloForces(benchmark::State& state) {
  wetsilo::Simulation sim = big_silo();
  sim.set_threads(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    sim.evaluate_forces();
    benchmark::DoNotOptimize(sim.particles().force.data());
  }
  counters(state, sim);
}
BENCHMARK(BM_BigSiloForces)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Whole steps of the 10^5-disk silo, in runs of 20 with the removal, for 1
// and 2 threads: 25 runs (500 steps) from the same state, so both thread
// counts compute the same (bit-identical) trajectory.
void BM_BigSiloStep(benchmark::State& state) {
  wetsilo::Simulation sim = big_silo();
  sim.set_threads(static_cast<int>(state.range(0)));
  double particle_steps = 0.0;
  const std::uint64_t builds0 = sim.list_builds();
  double pair_entries = 0.0, wall_entries = 0.0;
  for (auto _ : state) {
    sim.advance(20, [&] { particle_steps += static_cast<double>(sim.particles().size()); });
    pair_entries += static_cast<double>(sim.pair_contacts().size());
    wall_entries += static_cast<double>(sim.wall_contacts().size());
    const wetsilo::Particles& p = sim.particles();
    sim.remove_if([&](std::size_t i) { return p.position[i].y < big_removal_y; });
  }
  counters(state, sim);
  const double runs = static_cast<double>(state.iterations()) * static_cast<double>(sim.particles().size());
  state.counters["pair_entries_per_particle"] = pair_entries / runs;
  state.counters["wall_entries_per_particle"] = wall_entries / runs;
  state.counters["particle_steps_per_s"] = benchmark::Counter(particle_steps, benchmark::Counter::kIsRate);
  state.counters["list_builds"] = static_cast<double>(sim.list_builds() - builds0);
}
BENCHMARK(BM_BigSiloStep)->ArgName("threads")->Arg(1)->Arg(2)->Iterations(25)->Unit(benchmark::kMillisecond)->UseRealTime();

// Two copies of a state stepped in turns (the order swapped every turn), so
// that both see the same load on a shared machine. Counters: speedup =
// time(first) / time(second) over all turns; turn_speedup = the median over
// the turns of the same ratio for one turn (the copies do the same work turn
// by turn, and a burst of load on the machine then spoils one turn's ratio,
// not the median); and the rates named by `names`. With `differ` set, an
// error when the copies end in other positions.
template <class Turn>
void interleave_copies(benchmark::State& state, wetsilo::Simulation (&sims)[2], Turn&& turn,
                       const char* const (&names)[2], const char* differ) {
  using clock = std::chrono::steady_clock;
  double seconds[2] = {0.0, 0.0};
  double particle_steps = 0.0;
  std::vector<double> ratios;
  int k = 0;
  for (auto _ : state) {
    double took[2] = {0.0, 0.0};
    for (const int s : {k % 2, 1 - k % 2}) {
      const auto start = clock::now();
      const double steps = turn(sims[s]);
      took[s] = std::chrono::duration<double>(clock::now() - start).count();
      seconds[s] += took[s];
      if (s == 0) particle_steps += steps;
    }
    ratios.push_back(took[0] / took[1]);
    ++k;
  }
  if (!ratios.empty()) {
    const auto mid = ratios.begin() + static_cast<std::ptrdiff_t>(ratios.size() / 2);
    std::nth_element(ratios.begin(), mid, ratios.end());
    state.counters["turn_speedup"] = *mid;
  }
  if (differ != nullptr && sims[0].particles().position != sims[1].particles().position) state.SkipWithError(differ);
  state.counters["speedup"] = seconds[0] / seconds[1];
  state.counters[names[0]] = particle_steps / seconds[0];
  state.counters[names[1]] = particle_steps / seconds[1];
}

// Two threads against one on the 10^5-disk silo, interleaved: the copies
// compute the same thing bit for bit. speedup = time(1) / time(2).
template <class Turn>
void interleave_threads(benchmark::State& state, Turn&& turn) {
  wetsilo::Simulation sims[2] = {big_silo(), big_silo()};
  sims[0].set_threads(1);
  sims[1].set_threads(2);
  interleave_copies(state, sims, turn, {"steps_per_s_1_thread", "steps_per_s_2_threads"}, "1 and 2 threads differ");
}

// The force pass taken row by row against screened (SimulationParams::
// force_way), one thread, interleaved, `evals` evaluations a turn: speedup =
// time(rows) / time(screen). (The two part by round-off, so the copies are
// not compared.) in_reach: counted by the screened copy (the row way counts
// only from screen_entries entries on).
void interleave_ways(benchmark::State& state, const wetsilo::Simulation& base, int evals) {
  wetsilo::Simulation sims[2] = {base, base};
  sims[0].set_force_way(wetsilo::ForceWay::rows);
  sims[1].set_force_way(wetsilo::ForceWay::screen);
  for (wetsilo::Simulation& sim : sims) sim.set_threads(1);
  interleave_copies(
      state, sims,
      [evals](wetsilo::Simulation& sim) {
        for (int e = 0; e < evals; ++e) sim.evaluate_forces();
        return evals * static_cast<double>(sim.particles().size());
      },
      {"steps_per_s_rows", "steps_per_s_screen"}, nullptr);
  state.counters["in_reach"] = static_cast<double>(sims[1].pairs_in_reach()) /
                               static_cast<double>(sims[1].pair_contacts().size());
}

void BM_BigSiloWays(benchmark::State& state) { interleave_ways(state, big_silo(), 10); }
BENCHMARK(BM_BigSiloWays)->Iterations(30)->Unit(benchmark::kMillisecond)->UseRealTime();

// Whole steps: 20 and the removal per turn, 50 turns.
void BM_BigSiloThreads(benchmark::State& state) {
  interleave_threads(state, [](wetsilo::Simulation& sim) {
    const double n = static_cast<double>(sim.particles().size());
    sim.advance(20, {});
    const wetsilo::Particles& p = sim.particles();
    sim.remove_if([&](std::size_t i) { return p.position[i].y < big_removal_y; });
    return 20.0 * n;
  });
}
BENCHMARK(BM_BigSiloThreads)->Iterations(50)->Unit(benchmark::kMillisecond)->UseRealTime();

// The force pass alone: 10 evaluations per turn, 30 turns.
void BM_BigSiloForcesThreads(benchmark::State& state) {
  interleave_threads(state, [](wetsilo::Simulation& sim) {
    for (int e = 0; e < 10; ++e) sim.evaluate_forces();
    return 10.0 * static_cast<double>(sim.particles().size());
  });
}
BENCHMARK(BM_BigSiloForcesThreads)->Iterations(30)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

namespace {
// The same for the paper silo (examples/paper/dry.toml, 0.3 s after the gate
// opened, 1000 disks).
void BM_SiloWays(benchmark::State& state) { interleave_ways(state, discharging_silo(), 1000); }
BENCHMARK(BM_SiloWays)->Iterations(30)->Unit(benchmark::kMillisecond)->UseRealTime();
}  // namespace
