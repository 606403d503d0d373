#include "wetsilo/silo/experiment.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <ctime>
#include <deque>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "wetsilo/core/binary_io.hpp"
#include "wetsilo/core/constants.hpp"
#include "wetsilo/core/cpu_time.hpp"
#include "wetsilo/core/digest.hpp"
#include "wetsilo/core/rng.hpp"
#include "wetsilo/silo/geometry.hpp"
#include "wetsilo/silo/probes.hpp"
#include "wetsilo/silo/sample.hpp"

namespace wetsilo {

const char* phase_name(Phase p) {
  switch (p) {
    case Phase::filling: return "filling";
    case Phase::settling: return "settling";
    case Phase::discharge: return "discharge";
  }
  return "?";
}

double particle_mass(const SampleSpec& s, double thickness, double r) {
  if (s.mass_model == "sphere") return s.density * 4.0 / 3.0 * kPi * r * r * r;
  return s.density * kPi * r * r * thickness;
}

double inertia_factor(const SampleSpec& s) { return s.mass_model == "sphere" ? 0.4 : 0.5; }

namespace {

/// contact's dry law: its spring-dashpots, no cohesion.
ContactSpec dry_contact(const ContactSpec& contact) {
  ContactSpec dry;
  dry.particle = contact.particle;
  dry.wall = contact.wall;
  return dry;
}

}  // namespace

std::string dry_until_gate_refusal(const SiloSpec& spec) {
  if (spec.sample.source == "file")
    return "sample.source = \"file\": the sample is read, not made";
  if (!is_wet_model(spec.contact.model)) return "";
  if (spec.wetting_start != "discharge")
    return fmt::format("contact.wetting_start = \"{}\": the cohesion acts before the gate opens", spec.wetting_start);
  const LawHandle law = make_law(spec.contact);
  if (!law->dry_until_wet())
    return fmt::format("contact.model = \"{}\" does not say it is the dry law until wetting", spec.contact.model);
  if (law->migration().first)
    return fmt::format("contact.model = \"{}\" moves liquid: its films come with the particles",
                       spec.contact.model);
  return "";
}

SiloSpec sample_key(const SiloSpec& spec) {
  SiloSpec k = spec;
  k.seed = 0;
  k.discharge = {};
  k.jam = {};
  if (dry_until_gate_refusal(spec).empty()) {
    k.contact = dry_contact(spec.contact);
    k.wetting_start = "discharge";
    k.dry_until_gate = false;
  }
  return k;
}

Simulation make_silo_simulation(const SiloSpec& spec) {
  SimulationParams p;
  p.dt = spec.dt;
  p.gravity = {0.0, -spec.gravity};
  p.skin = spec.skin;
  p.max_overlap_fraction = spec.max_overlap_fraction;
  p.sort_every = spec.sort_every;
  p.threads = spec.threads;
  Simulation sim(p, make_law(spec.dry_until_gate ? dry_contact(spec.contact) : spec.contact));
  const SiloGeometry g(spec.geometry);
  for (const Segment& w : g.walls()) sim.add_wall(w);
  return sim;
}

ArchInfo find_arch(const Simulation& sim, double outlet_width) {
  const Particles& p = sim.particles();
  const std::size_t n = p.size();
  double rmax = 0.0;
  for (double r : p.radius) rmax = std::max(rmax, r);
  // Only particles low over the outlet can form the arch that blocks it.
  const double band_x = 0.5 * outlet_width + 6.0 * rmax;
  const double band_y = 2.0 * outlet_width + 6.0 * rmax;
  std::vector<char> near(n, 0), left(n, 0), right(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    near[i] = std::abs(p.position[i].x) < band_x && p.position[i].y < band_y && p.position[i].y > -rmax;
  const ContactList& wl = sim.wall_contacts();
  const WallLoads& loads = sim.wall_loads();
  for (std::size_t i = 0; i + 1 < wl.first.size(); ++i)
    for (std::uint32_t k = wl.first[i]; k < wl.first[i + 1]; ++k) {
      if (loads.normal_force[k] == 0.0 || !near[i]) continue;
      if (wl.partner[k] == SiloGeometry::kLeftHopper) left[i] = 1;
      if (wl.partner[k] == SiloGeometry::kRightHopper) right[i] = 1;
    }
  std::vector<std::vector<std::uint32_t>> adj(n);
  const ContactList& pl = sim.pair_contacts();
  const std::vector<double> fn = sim.pair_normal_forces();
  for (std::size_t i = 0; i + 1 < pl.first.size(); ++i)
    for (std::uint32_t k = pl.first[i]; k < pl.first[i + 1]; ++k) {
      const std::uint32_t j = pl.partner[k];
      if (fn[k] == 0.0 || !near[i] || !near[j]) continue;
      adj[i].push_back(j);
      adj[j].push_back(static_cast<std::uint32_t>(i));
    }
  // Breadth-first search from every left-touching particle at once.
  std::vector<std::int64_t> from(n, -2);
  std::deque<std::size_t> q;
  for (std::size_t i = 0; i < n; ++i)
    if (left[i]) {
      from[i] = -1;
      q.push_back(i);
    }
  while (!q.empty()) {
    const std::size_t i = q.front();
    q.pop_front();
    if (right[i]) {
      ArchInfo a;
      for (std::int64_t c = static_cast<std::int64_t>(i); c >= 0; c = from[static_cast<std::size_t>(c)])
        a.particles.push_back(p.id[static_cast<std::size_t>(c)]);
      std::reverse(a.particles.begin(), a.particles.end());
      return a;
    }
    for (std::uint32_t j : adj[i])
      if (from[j] == -2) {
        from[j] = static_cast<std::int64_t>(i);
        q.push_back(j);
      }
  }
  return {};
}

namespace {

/// Marks of (cpu, simulated time, particle-steps) at which each stretch of
/// RunCosts starts, closed into it when the next one starts; the CPU time
/// of the outputs (apart) is taken out of the stretch it falls in.
struct CostClock {
  double cpu = 0.0, time = 0.0, steps = 0.0;
  double outputs = 0.0;  // the outputs' CPU seconds since the mark
  void start(double t, double ps) {
    cpu = thread_cpu_seconds();
    time = t;
    steps = ps;
    outputs = 0.0;
  }
  /// Adds [mark, now) less the outputs in it to `into` and starts the next
  /// stretch now.
  void close(PhaseCost& into, double t, double ps) {
    const double c = thread_cpu_seconds();
    into.cpu_s += (c - cpu) - outputs;
    into.simulated_s += t - time;
    into.particle_steps += ps - steps;
    cpu = c;
    time = t;
    steps = ps;
    outputs = 0.0;
  }
  /// Runs an output (a callback that draws or writes), its CPU seconds added
  /// to `total` and left out of the stretch.
  template <class F>
  void apart(double& total, F&& output) {
    const double c0 = thread_cpu_seconds();
    std::forward<F>(output)();
    const double d = thread_cpu_seconds() - c0;
    outputs += d;
    total += d;
  }
};

std::size_t count_above(const Particles& p) {
  std::size_t c = 0;
  for (const Vec& x : p.position) c += x.y > 0.0 ? 1 : 0;
  return c;
}

/// Least-squares slope of mass(t) between 20 % and 80 % of the final mass.
std::optional<double> steady_flow_rate(const std::vector<std::pair<double, double>>& exits) {
  if (exits.size() < 10) return std::nullopt;
  double total = 0.0;
  for (const auto& e : exits) total += e.second;
  double m = 0.0, st = 0, sm = 0, stt = 0, stm = 0, k = 0;
  for (const auto& [t, dm] : exits) {
    m += dm;
    if (m < 0.2 * total || m > 0.8 * total) continue;
    st += t;
    sm += m;
    stt += t * t;
    stm += t * m;
    k += 1;
  }
  if (k < 5) return std::nullopt;
  const double den = k * stt - st * st;
  if (den <= 0.0) return std::nullopt;
  return (k * stm - st * sm) / den;
}


constexpr std::uint32_t kRunMagic = 0x4E555257;  // "WRUN"
constexpr std::uint32_t kRunVersion = 3;  // 2: liquid totals in the rows; 3: radius growth (expansion)

void put_row(BinaryWriter& w, const TimeseriesRow& r) {
  w.put(r.time);
  w.put(r.phase);
  w.put<std::uint64_t>(r.particles_in_silo);
  w.put(r.discharged_mass);
  w.put(r.kinetic_energy);
  w.put_vector(r.pressure);
  w.put<std::uint64_t>(r.bridges);
  w.put<std::uint64_t>(r.bonds);
  w.put(r.bridges_formed);
  w.put(r.bridges_ruptured);
  w.put(r.bonds_broken);
  w.put(r.liquid_films);
  w.put(r.liquid_bridges);
}

TimeseriesRow get_row(BinaryReader& rd) {
  TimeseriesRow r;
  rd.get(r.time);
  rd.get(r.phase);
  r.particles_in_silo = static_cast<std::size_t>(rd.get<std::uint64_t>());
  rd.get(r.discharged_mass);
  rd.get(r.kinetic_energy);
  rd.get_vector(r.pressure);
  r.bridges = static_cast<std::size_t>(rd.get<std::uint64_t>());
  r.bonds = static_cast<std::size_t>(rd.get<std::uint64_t>());
  rd.get(r.bridges_formed);
  rd.get(r.bridges_ruptured);
  rd.get(r.bonds_broken);
  rd.get(r.liquid_films);
  rd.get(r.liquid_bridges);
  return r;
}

/// Bin width of the probes' force bins: the spec's, or half the smallest radius.
double probe_bin_width(const SiloSpec& spec) {
  return spec.probes.bin_width > 0.0 ? spec.probes.bin_width : 0.5 * spec.sample.radius_min;
}

/// One run of the experiment (docs/architecture.md §2, "One run"): the state
/// the phases share, and one member function per phase, called by run() in
/// the experiment's order. The state is what a checkpoint holds
/// (save_state/load_state) plus what this process alone measures (wall
/// clock, costs).
struct SiloRun {
  using Clock = std::chrono::steady_clock;
  static constexpr std::uint64_t kRemoveEvery = 20;

  const SiloSpec& spec;
  const SiloCallbacks& cb;
  const Clock::time_point wall_start = Clock::now();
  const SiloGeometry geo{spec.geometry};
  Simulation sim = make_silo_simulation(spec);
  Rng rng{spec.seed};
  SiloResult res;
  double disk_area = 0.0;
  ProbeRecorder probes{geo, probe_bin_width(spec), spec.geometry.thickness};
  const std::uint64_t steps_per_row =
      std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(spec.output_interval / spec.dt)));

  Phase phase = Phase::filling;
  double ke_peak = 0.0;
  double particle_steps = 0.0;
  double steps_before = 0.0;  // particle_steps done before a resume, by the run that checkpointed
  double discharged_mass = 0.0;
  double last_exit = 0.0;
  double next_checkpoint = cb.checkpoint_every;
  // generation = expansion: the drawn radius of each particle (by id), grown
  // to from scale x it over expansion_time, while `growing`, without gravity
  // (as PFC grows a sample: the disks do not fall through the gaps of the
  // placement), which is switched on once they have grown.
  const bool expansion = spec.sample.source != "file" && spec.sample.generation == "expansion";
  const double scale = expansion_scale(spec.sample);
  std::vector<double> drawn_radius;
  std::vector<double> grown_radius;  // grow_radii's, per slot
  bool growing = false;

  Clock::time_point last_progress;
  // The cost of each stretch; the discharge stretch is closed at each exit,
  // so that what follows the last one is the after-last-exit stretch.
  CostClock cost;
  std::vector<std::pair<ParticleId, double>> removed;
  const double removal_y = -spec.discharge.removal_depth;

  // run_silo_group: the sample's run stops where the gate would open, with
  // the state there in gate_state (save_state, phase settling); a spec's
  // run starts from it with open_gate().
  bool stop_at_gate = false;
  std::string gate_state;

  // run_silo_group's shared discharges: at the row boundaries 1, 2, 4, 8,
  // ... rows after the gate, while the law runs as the dry law, the digest
  // of the run's state (state_digest), kept when a later spec may share this
  // discharge (record_digests; index: log2 of the rows), and compared with
  // those of the earlier runs that this one may share (sources). On a match
  // this run's discharge from there on is the source's, bit for bit.
  struct ShareSource {
    std::size_t spec;                                   // its index in the group
    const std::vector<std::optional<Digest>>* digests;  // its state_digest()s
    const SiloResult* result;                           // its complete result
  };
  bool record_digests = false;
  std::vector<std::optional<Digest>> digests;
  std::vector<ShareSource> sources;
  std::size_t gate_rows = 0;  // rows made before the gate opened

  SiloRun(const SiloSpec& s, const SiloCallbacks& c) : spec(s), cb(c) {}

  /// The whole experiment; `resume` empty: from the start, else from a
  /// checkpoint (at_gate: from a gate_state, the gate opening first).
  SiloResult run(std::string_view resume, bool at_gate = false) {
    if (resume.empty())
      place_sample();
    else
      load_state(resume);
    res.dt = spec.dt;
    last_progress = Clock::now();
    cost.start(sim.time(), particle_steps);
    if (resume.empty() && spec.sample.source == "file" && spec.sample.file_settled) open_settled_packing();
    if (at_gate) open_gate();
    for (;;) {
      // Row boundary: the state here is complete (a resumed run starts here).
      checkpoint_or_stop();
      if (const ShareSource* from = phase == Phase::discharge ? shared_source() : nullptr) return finish_shared(*from);
      advance_row();
      res.rows.push_back(make_row(probes.close_interval()));
      const TimeseriesRow& row = res.rows.back();
      if (cb.on_row) output([&] { cb.on_row(sim, row); });
      const double n = static_cast<double>(std::max<std::size_t>(sim.particles().size(), 1));
      const double t = sim.time();
      report_progress(row, t);
      if (phase == Phase::filling) end_filling_when_done(row, t);
      if (open_gate_when_settled(row, n, t)) {
        if (stop_at_gate) return std::move(res);
        continue;
      }
      if (phase == Phase::discharge && discharge_ended(row, n, t)) break;
    }
    return finish();
  }

  /// Generation: the disks of the file, or drawn at random (at the reduced
  /// radii for expansion), and the engine's lists built over them.
  void place_sample() {
    std::vector<InitialDisk> disks = spec.sample.initial;
    if (spec.sample.source != "file")
      for (const Disk& d : generate_sample(geo, spec.sample, rng)) disks.push_back({d.position, d.radius, {}, 0.0});
    double radius_sum = 0.0;
    for (const InitialDisk& d : disks) {
      sim.add_particle(d.position, d.radius, particle_mass(spec.sample, spec.geometry.thickness, d.radius),
                       inertia_factor(spec.sample));
      sim.particles().velocity.back() = d.velocity;
      sim.particles().angular_velocity.back() = d.spin;
      radius_sum += d.radius;
      disk_area += kPi * d.radius * d.radius;
    }
    res.particles = disks.size();
    res.mean_radius = radius_sum / static_cast<double>(disks.size());
    res.xi = spec.geometry.outlet_width / (2.0 * res.mean_radius);
    if (expansion) {  // placed at the reduced radii, with the drawn mass and inertia
      growing = true;
      for (const InitialDisk& d : disks) drawn_radius.push_back(d.radius);
      for (std::size_t i = 0; i < disks.size(); ++i) sim.set_radius(i, scale * disks[i].radius);
      sim.set_gravity({0.0, 0.0});
    }
    sim.initialize();
    if (spec.wetting_start == "generation") sim.start_wetting();
  }

  /// Everything the loop of run() reads or accumulates, bit exact; load_state
  /// reads it back in the same order.
  std::string save_state() const {
    BinaryWriter w;
    w.put(kRunMagic);
    w.put(kRunVersion);
    put_scalars(w);
    w.put<std::uint64_t>(res.rows.size());
    for (const TimeseriesRow& r : res.rows) put_row(w, r);
    put_exits(w);
    probes.save_state(w);
    sim.save_state(w);
    return w.take();
  }

  /// save_state's run state before the rows (load_state reads it so).
  void put_scalars(BinaryWriter& w) const {
    w.put(rng);
    w.put(phase);
    w.put(ke_peak);
    w.put(particle_steps);
    w.put(discharged_mass);
    w.put(last_exit);
    w.put(disk_area);
    w.put<std::uint64_t>(res.particles);
    w.put(res.mean_radius);
    w.put(res.xi);
    w.put(res.fill_end_time);
    w.put(res.gate_open_time);
    w.put<std::uint8_t>(res.settled ? 1 : 0);
    w.put(res.settled_ke_per_particle);
    w.put(res.fill_height);
    w.put(res.settled_porosity);
    w.put<std::uint8_t>(res.empty_time ? 1 : 0);
    w.put(res.empty_time.value_or(0.0));
    w.put<std::uint8_t>(growing ? 1 : 0);
    w.put_vector(drawn_radius);
  }

  void put_exits(BinaryWriter& w) const {
    w.put<std::uint64_t>(res.exits.size());
    for (const auto& [t, m] : res.exits) {
      w.put(t);
      w.put(m);
    }
  }

  /// Resume: the state save_state() wrote, checked as it is read.
  void load_state(std::string_view state) {
    BinaryReader r(state);
    if (r.get<std::uint32_t>() != kRunMagic) throw std::runtime_error("checkpoint: not a silo run state");
    if (r.get<std::uint32_t>() != kRunVersion) throw std::runtime_error("checkpoint: unsupported run state version");
    r.get(rng);
    r.get(phase);
    if (phase != Phase::filling && phase != Phase::settling && phase != Phase::discharge)
      throw std::runtime_error("checkpoint: corrupt phase");
    if (spec.dry_until_gate && phase == Phase::discharge) sim.set_law(make_law(spec.contact));  // as open_gate()
    r.get(ke_peak);
    r.get(particle_steps);
    r.get(discharged_mass);
    r.get(last_exit);
    r.get(disk_area);
    res.particles = static_cast<std::size_t>(r.get<std::uint64_t>());
    r.get(res.mean_radius);
    r.get(res.xi);
    r.get(res.fill_end_time);
    r.get(res.gate_open_time);
    res.settled = r.get<std::uint8_t>() != 0;
    r.get(res.settled_ke_per_particle);
    r.get(res.fill_height);
    r.get(res.settled_porosity);
    const bool has_empty = r.get<std::uint8_t>() != 0;
    const double empty = r.get<double>();
    if (has_empty) res.empty_time = empty;
    growing = r.get<std::uint8_t>() != 0;
    r.get_vector(drawn_radius);
    if (growing && drawn_radius.size() != res.particles) throw std::runtime_error("checkpoint: corrupt radius growth");
    if (growing) sim.set_gravity({0.0, 0.0});
    const auto nrows = r.get<std::uint64_t>();
    for (std::uint64_t k = 0; k < nrows; ++k) res.rows.push_back(get_row(r));
    const auto nexits = r.get<std::uint64_t>();
    for (std::uint64_t k = 0; k < nexits; ++k) {
      const double t = r.get<double>();
      res.exits.emplace_back(t, r.get<double>());
    }
    probes.load_state(r);
    sim.load_state(r);
    steps_before = particle_steps;  // the rates below are this process's
    if (!r.at_end()) throw std::runtime_error("checkpoint: trailing bytes");
    if (cb.checkpoint_every > 0.0)
      next_checkpoint = cb.checkpoint_every * (std::floor(sim.time() / cb.checkpoint_every) + 1.0);
  }

  PhaseCost& phase_cost() {
    switch (phase) {
      case Phase::filling: return res.costs.filling;
      case Phase::settling: return res.costs.settling;
      case Phase::discharge: break;
    }
    return res.costs.discharge;
  }

  TimeseriesRow make_row(std::vector<double> pressure) const {
    TimeseriesRow r;
    r.time = sim.time();
    r.phase = phase;
    r.particles_in_silo = count_above(sim.particles());
    r.discharged_mass = discharged_mass;
    r.kinetic_energy = sim.kinetic_energy();
    r.pressure = std::move(pressure);
    r.bridges = sim.count_pairs_with(ContactHistory::kBridge);
    r.bonds = sim.count_pairs_with(ContactHistory::kBonded);
    r.bridges_formed = sim.events().bridges_formed;
    r.bridges_ruptured = sim.events().bridges_ruptured;
    r.bonds_broken = sim.events().bonds_broken;
    if (sim.migrates_liquid()) {
      const LiquidTotals lt = sim.liquid_totals();
      r.liquid_films = lt.films;
      r.liquid_bridges = lt.bridges;
    }
    return r;
  }

  /// The settled fill: its height (the top of the highest particle near the
  /// right wall, where the probes' default range ends) and its porosity.
  void measure_fill() {
    double rmax = spec.sample.radius_max;
    double top = 0.0;
    const Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (geo.half_width(std::max(p.position[i].y, 0.0)) - p.position[i].x < 8.0 * rmax)
        top = std::max(top, p.position[i].y + p.radius[i]);
    res.fill_height = top;
    const double cover = geo.area_below(top);
    res.settled_porosity = cover > 0.0 ? 1.0 - disk_area / cover : 0.0;
  }

  /// Fixes the probe range (default from the outlet edge to the fill height
  /// along the right wall) and turns the rows kept in bins so far into pressures.
  void fix_probes() {
    double s0 = 0.0, s1 = geo.arc_length_at_height(res.fill_height);
    if (spec.probes.range == "wall") s1 = geo.right_wall_length();
    if (spec.probes.range == "custom") {
      s0 = spec.probes.start;
      s1 = spec.probes.end;
    }
    auto pressures = probes.define(s0, s1, spec.probes.count);
    for (std::size_t r = 0; r < pressures.size(); ++r) res.rows[r].pressure = std::move(pressures[r]);
  }

  /// Gate opening: fill measured, probes fixed, the gate wall off, wetting
  /// started if it starts at the discharge; the discharge phase begins.
  void open_gate() {
    measure_fill();
    fix_probes();
    if (cb.on_gate_open) {
      std::vector<Vec> points;
      for (std::size_t k = 0; k < spec.probes.count; ++k) points.push_back(probes.probe_point(k));
      output([&] { cb.on_gate_open(sim, points); });
    }
    if (spec.dry_until_gate) sim.set_law(make_law(spec.contact));  // before the gate's rebuild
    sim.set_wall_active(SiloGeometry::kGate, false);
    cost.close(phase_cost(), sim.time(), particle_steps);
    res.gate_open_time = sim.time();
    gate_rows = res.rows.size();
    last_exit = sim.time();
    if (spec.wetting_start == "discharge") sim.start_wetting();
    phase = Phase::discharge;
  }

  /// A settled packing from a file: no filling or settling here.
  void open_settled_packing() {
    res.settled = true;
    res.settled_ke_per_particle = sim.kinetic_energy() / static_cast<double>(std::max<std::size_t>(res.particles, 1));
    open_gate();
  }

  /// At a row boundary: a checkpoint when one is due; a stop when asked for
  /// (with a checkpoint to resume from, if checkpoints are taken).
  void checkpoint_or_stop() {
    if (cb.on_checkpoint && cb.checkpoint_every > 0.0 && sim.time() >= next_checkpoint) {
      output([&] { cb.on_checkpoint(save_state(), sim.time()); });
      next_checkpoint = cb.checkpoint_every * (std::floor(sim.time() / cb.checkpoint_every) + 1.0);
    }
    if (cb.stop && cb.stop(sim.time())) {
      if (cb.on_checkpoint) cb.on_checkpoint(save_state(), sim.time());
      throw RunStopped(fmt::format("stopped at t = {:.6g} s ({} phase)", sim.time(), phase_name(phase)), sim.time(),
                       static_cast<bool>(cb.on_checkpoint));
    }
  }

  /// A callback that draws or writes, its CPU time in the outputs and in no
  /// stretch (CostClock::apart).
  template <class F>
  void output(F&& f) {
    cost.apart(res.costs.outputs_cpu_s, std::forward<F>(f));
  }

  /// After each step: the step's particles counted, the probes fed the wall
  /// forces (Simulation::advance: not its velocities), the disks grown.
  void after_step() {
    particle_steps += static_cast<double>(sim.particles().size());
    probes.accumulate(sim);
    if (growing) grow_radii();
  }

  /// Expansion: linear growth from scale x R to R over expansion_time; then
  /// R exactly, and gravity on.
  void grow_radii() {
    const double T = spec.sample.expansion_time;
    const double tt = sim.time();
    growing = tt < T;
    const double f = scale + (1.0 - scale) * (tt / T);
    const std::vector<ParticleId>& ids = sim.particles().id;
    grown_radius.resize(ids.size());
    for (std::size_t i = 0; i < ids.size(); ++i) grown_radius[i] = growing ? f * drawn_radius[ids[i]] : drawn_radius[ids[i]];
    sim.set_radii(grown_radius);
    if (!growing) sim.set_gravity({0.0, -spec.gravity});
  }

  /// One output row's steps, in runs up to the next removal while discharging.
  void advance_row() {
    const auto hook = [this] { after_step(); };
    for (std::uint64_t s = 0; s < steps_per_row;) {
      std::uint64_t count = steps_per_row - s;
      if (phase == Phase::discharge) count = std::min(count, kRemoveEvery - sim.step_count() % kRemoveEvery);
      sim.advance(count, hook);
      s += count;
      if (phase == Phase::discharge && sim.step_count() % kRemoveEvery == 0) remove_discharged();
    }
  }

  /// Discharge: the particles below the removal depth leave, each an exit.
  void remove_discharged() {
    removed.clear();
    const Particles& p = sim.particles();
    sim.remove_if([&](std::size_t i) { return p.position[i].y < removal_y; }, &removed);
    for (const auto& [id, m] : removed) {
      discharged_mass += m;
      res.exits.emplace_back(sim.time() - res.gate_open_time, m);
      last_exit = sim.time();
    }
    if (!removed.empty()) cost.close(res.costs.discharge, sim.time(), particle_steps);
    if (!removed.empty() && cb.on_exits) cb.on_exits(sim, removed);
  }

  /// About once a second of wall time, this process's progress.
  void report_progress(const TimeseriesRow& row, double t) {
    if (!cb.progress || Clock::now() - last_progress <= std::chrono::seconds(1)) return;
    last_progress = Clock::now();
    const double el = std::chrono::duration<double>(last_progress - wall_start).count();
    const Progress now{phase, t, row.particles_in_silo, sim.particles().size(), (particle_steps - steps_before) / el};
    output([&] { cb.progress(now); });
  }

  /// Filling ends when the disks have grown (expansion: the overlaps then
  /// relax and the pile settles), or when the fall's kinetic energy has
  /// dropped below a fraction of its peak.
  void end_filling_when_done(const TimeseriesRow& row, double t) {
    if (!expansion) ke_peak = std::max(ke_peak, row.kinetic_energy);
    if (expansion ? !growing : row.kinetic_energy < spec.settle.fill_end_ke_ratio * ke_peak) {
      cost.close(res.costs.filling, t, particle_steps);
      phase = Phase::settling;
      res.fill_end_time = t;
    }
  }

  /// Settling ends after settle.min_time once the kinetic energy per
  /// particle is low, or at settle.max_time (filling too) with a warning;
  /// then the gate opens. True when it did.
  bool open_gate_when_settled(const TimeseriesRow& row, double n, double t) {
    if (!(phase == Phase::settling || (phase == Phase::filling && t >= spec.settle.max_time))) return false;
    const double ke_pp = row.kinetic_energy / n;
    const bool still = t >= spec.settle.min_time && ke_pp < spec.settle.ke_per_particle;
    if (!(still || t >= spec.settle.max_time)) return false;
    res.settled = still;
    res.settled_ke_per_particle = ke_pp;
    if (phase == Phase::filling) res.fill_end_time = t;
    if (!still && cb.warning)
      cb.warning(fmt::format("settling did not reach {} J per particle by settle.max_time = {} s "
                             "(kinetic energy per particle {:.3g} J); opening the gate anyway",
                             spec.settle.ke_per_particle, spec.settle.max_time, ke_pp));
    if (stop_at_gate) {
      cost.close(phase_cost(), sim.time(), particle_steps);
      gate_state = save_state();
      return true;
    }
    open_gate();
    return true;
  }

  /// The end of the discharge, with res.outcome set: discharged (no
  /// particle left), timeout (discharge.max_time), or jammed (no exit for
  /// jam.quiet_time, particles above the outlet, still; with the arch).
  bool discharge_ended(const TimeseriesRow& row, double n, double t) {
    if (!res.empty_time && row.particles_in_silo == 0) res.empty_time = t - res.gate_open_time;
    if (sim.particles().empty()) {
      res.outcome = "discharged";
      return true;
    }
    if (t - res.gate_open_time > spec.discharge.max_time) {
      res.outcome = "timeout";
      return true;
    }
    if (t - last_exit >= spec.jam.quiet_time && row.particles_in_silo > 0 &&
        row.kinetic_energy / n < spec.jam.ke_per_particle) {
      ArchInfo arch = find_arch(sim, spec.geometry.outlet_width);
      if (cb.on_jam && cb.on_jam(sim, arch)) {
        last_exit = sim.time();
        return false;
      }
      res.outcome = "jammed";
      res.arch = std::move(arch);
      return true;
    }
    return false;
  }

  /// Everything of the run's state that its future reads, as the dry law
  /// sees it (save_state less the rows, which only the result reads, with
  /// Simulation::save_state_as_dry), digested.
  Digest state_digest() const {
    BinaryWriter w;
    put_scalars(w);
    put_exits(w);
    probes.save_state(w);
    sim.save_state_as_dry(w);
    return digest_of(w.bytes());
  }

  /// At a row boundary of the discharge: the source whose discharge this
  /// run takes from here on, or null (digests kept when record_digests).
  const ShareSource* shared_source() {
    if (!record_digests && sources.empty()) return nullptr;
    const std::size_t k = res.rows.size() - gate_rows;
    if (!std::has_single_bit(k)) return nullptr;
    if (sim.law().wet() && !sim.cohesion_spent()) return nullptr;  // not the dry law (yet)
    const auto slot = static_cast<std::size_t>(std::countr_zero(k));
    const Digest d = state_digest();
    if (record_digests) {
      digests.resize(slot + 1);
      digests[slot] = d;
    }
    for (const ShareSource& s : sources)
      if (slot < s.digests->size() && (*s.digests)[slot] == d) return &s;
    return nullptr;
  }

  /// The result's totals, rates and probe peaks; on_finish sees it complete.
  SiloResult finish() {
    cost.close(phase == Phase::discharge ? res.costs.after_last_exit : phase_cost(), sim.time(), particle_steps);
    res.discharged_mass = discharged_mass;
    res.steps = sim.step_count();
    res.particle_steps = particle_steps;
    res.list_builds = sim.list_builds();
    res.events = sim.events();
    res.bridges_end = sim.count_pairs_with(ContactHistory::kBridge);
    res.bonds_end = sim.count_pairs_with(ContactHistory::kBonded);
    res.liquid_migration = sim.migrates_liquid();
    res.liquid = sim.liquid_totals();
    close_result();
    if (cb.on_finish) cb.on_finish(sim, res);
    return std::move(res);
  }

  /// The result of a run whose state at this row boundary is `from`'s at
  /// the same one (shared_source): its own rows and costs so far, `from`'s
  /// rows, exits, outcome and totals after, the event counters continued
  /// from its own (the two runs' events differ only before: bonds broken,
  /// bridges formed before the law ran as the dry law).
  SiloResult finish_shared(const ShareSource& from) {
    cost.close(res.costs.discharge, sim.time(), particle_steps);
    const SiloResult& f = *from.result;
    const std::size_t at = res.rows.size();
    const ContactEvents mine = sim.events();
    const TimeseriesRow& last = f.rows[at - 1];  // their counters here
    const ContactEvents theirs{last.bridges_formed, last.bridges_ruptured, last.bonds_broken};
    // Their count x, continued from ours.
    const auto moved = [&](const ContactEvents& x) {
      return ContactEvents{mine.bridges_formed + (x.bridges_formed - theirs.bridges_formed),
                           mine.bridges_ruptured + (x.bridges_ruptured - theirs.bridges_ruptured),
                           mine.bonds_broken + (x.bonds_broken - theirs.bonds_broken)};
    };
    for (std::size_t j = at; j < f.rows.size(); ++j) {
      TimeseriesRow r = f.rows[j];
      const ContactEvents e = moved({r.bridges_formed, r.bridges_ruptured, r.bonds_broken});
      r.bridges_formed = e.bridges_formed;
      r.bridges_ruptured = e.bridges_ruptured;
      r.bonds_broken = e.bonds_broken;
      res.rows.push_back(std::move(r));
    }
    res.exits.insert(res.exits.end(), f.exits.begin() + static_cast<std::ptrdiff_t>(res.exits.size()), f.exits.end());
    res.outcome = f.outcome;
    res.arch = f.arch;
    res.empty_time = f.empty_time;
    res.discharged_mass = f.discharged_mass;
    res.steps = f.steps;
    res.particle_steps = f.particle_steps;
    res.list_builds = f.list_builds;
    res.events = moved(f.events);
    res.bridges_end = f.bridges_end;
    res.bonds_end = f.bonds_end;
    res.liquid_migration = f.liquid_migration;
    res.liquid = f.liquid;
    res.shared_from = from.spec;
    res.shared_at = sim.time();
    close_result();
    return std::move(res);
  }

  /// What finish() and finish_shared() derive alike: exit totals, this
  /// process's wall time and rate, the probe peaks.
  void close_result() {
    res.discharged = res.exits.size();
    res.discharge_time = res.exits.empty() ? 0.0 : res.exits.back().first;
    res.flow_rate = steady_flow_rate(res.exits);
    res.wall_seconds = std::chrono::duration<double>(Clock::now() - wall_start).count();
    // This process's rate: a resumed run's wall time starts at the resume.
    res.particle_steps_per_s = res.wall_seconds > 0.0 ? (particle_steps - steps_before) / res.wall_seconds : 0.0;
    summarize_probes();
  }

  /// Each probe's range, centre and peak pressure (the first row that reached it).
  void summarize_probes() {
    for (std::size_t k = 0; k < spec.probes.count; ++k) {
      ProbeSummary ps;
      ps.start = probes.probe_start(k);
      ps.end = probes.probe_end(k);
      ps.point = probes.probe_point(k);
      ps.peak = -1.0;
      for (const TimeseriesRow& r : res.rows)
        if (k < r.pressure.size() && r.pressure[k] > ps.peak) {
          ps.peak = r.pressure[k];
          ps.peak_time = r.time;
          ps.peak_phase = r.phase;
        }
      res.probes.push_back(ps);
    }
  }
};

}  // namespace

SiloResult run_silo(const SiloSpec& spec, const SiloCallbacks& cb) { return SiloRun(spec, cb).run({}); }

std::vector<SiloResult> run_silo_group(const std::vector<SiloSpec>& specs, std::vector<double>& wall_s,
                                       const SiloCallbacks& cb, bool share_discharges) {
  if (specs.empty()) throw std::invalid_argument("run_silo_group: no specs");
  const SiloSpec key = sample_key(specs.front());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const SiloSpec& s = specs[i];
    if (s.seed != specs.front().seed || !(sample_key(s) == key))
      throw std::invalid_argument(fmt::format("run_silo_group: spec {} does not share the sample of spec 0", i));
    if (is_wet_model(s.contact.model) && !s.dry_until_gate)
      throw std::invalid_argument(fmt::format("run_silo_group: spec {} (contact.model = \"{}\") is not made dry until "
                                              "the gate", i, s.contact.model));
  }
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  SiloRun sample(specs.front(), cb);
  sample.stop_at_gate = true;
  SiloResult made = sample.run({});
  const double shared = std::chrono::duration<double>(Clock::now() - t0).count();
  std::vector<SiloResult> out;
  out.reserve(specs.size());  // the runs that share a discharge point into it
  wall_s.clear();
  if (sample.gate_state.empty()) {  // cannot happen for a generated sample: the loop ends only at the gate
    throw std::logic_error("run_silo_group: the sample's run ended before the gate opened");
  }
  const bool share = share_discharges && !cb.on_row && !cb.on_exits && !cb.on_jam && !cb.on_finish &&
                     !cb.on_checkpoint && !cb.stop;
  std::vector<SiloSpec> futures;
  for (const SiloSpec& s : specs) futures.push_back(future_key(s));
  std::vector<std::vector<std::optional<Digest>>> digests(specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const auto t1 = Clock::now();
    SiloRun run(specs[i], cb);
    for (std::size_t j = 0; share && j < specs.size(); ++j) {
      if (j == i || !(futures[j] == futures[i])) continue;
      if (j > i) run.record_digests = true;
      if (j < i && !digests[j].empty()) run.sources.push_back({j, &digests[j], &out[j]});
    }
    SiloResult r = run.run(sample.gate_state, true);
    digests[i] = std::move(run.digests);
    r.costs.filling = made.costs.filling;
    r.costs.settling = made.costs.settling;
    r.costs.outputs_cpu_s += made.costs.outputs_cpu_s;
    out.push_back(std::move(r));
    wall_s.push_back(shared / static_cast<double>(specs.size()) +
                     std::chrono::duration<double>(Clock::now() - t1).count());
  }
  return out;
}

SiloSpec future_key(const SiloSpec& spec) {
  SiloSpec k = sample_key(spec);
  k.seed = spec.seed;
  k.discharge = spec.discharge;
  k.jam = spec.jam;
  return k;
}

SiloResult resume_silo(const SiloSpec& spec, std::string_view state, const SiloCallbacks& cb) {
  if (state.empty()) throw std::runtime_error("checkpoint: empty run state");
  return SiloRun(spec, cb).run(state);
}

}  // namespace wetsilo
