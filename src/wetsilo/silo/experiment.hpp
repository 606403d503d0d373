// The silo experiment (paper section 3; docs/physics.md §4-5): generate, fill (the loose
// sample falls under gravity), settle with the gate closed until still, open
// the gate, discharge with removal below the outlet, record the wall
// pressure at the probes, detect a jam.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "wetsilo/silo/spec.hpp"
#include "wetsilo/sim/simulation.hpp"

namespace wetsilo {

enum class Phase { filling, settling, discharge };
const char* phase_name(Phase p);

struct TimeseriesRow {
  double time = 0.0;
  Phase phase = Phase::filling;
  std::size_t particles_in_silo = 0;  ///< centres above the outlet line
  double discharged_mass = 0.0;       ///< kg
  double kinetic_energy = 0.0;        ///< J
  std::vector<double> pressure;       ///< Pa, probe 1 (bottom) first
  std::size_t bridges = 0;            ///< liquid bridges alive
  std::size_t bonds = 0;              ///< intact bonds
  std::uint64_t bridges_formed = 0, bridges_ruptured = 0, bonds_broken = 0;  ///< cumulative
  double liquid_films = 0.0, liquid_bridges = 0.0;  ///< m^3, with liquid migration only
};

struct ProbeSummary {
  double start = 0.0, end = 0.0;  ///< arc length along the right wall (m)
  Vec point;                      ///< centre
  double peak = 0.0;              ///< Pa
  double peak_time = 0.0;         ///< s
  Phase peak_phase = Phase::filling;
};

struct ArchInfo {
  std::vector<ParticleId> particles;  ///< the chain spanning the outlet, left to right
};

/// What one stretch of a run cost: CPU seconds of the thread that runs the
/// experiment (with parallel.threads = 1, the whole cost of the physics),
/// simulated seconds, particle-steps. A resumed run counts only this
/// process's part.
struct PhaseCost {
  double cpu_s = 0.0;
  double simulated_s = 0.0;
  double particle_steps = 0.0;
};

/// The stretches of a run: filling, settling, discharge (gate opening to
/// the last exit) and after the last exit (the jam window of a jam). What
/// the callbacks that draw and write take (SiloCallbacks: on_row,
/// on_gate_open, progress, on_checkpoint; the pictures of `wetsilo run`) is
/// in none of them but in outputs_cpu_s, so that a stretch's cost is that of
/// the experiment alone whatever a run draws.
struct RunCosts {
  PhaseCost filling, settling, discharge, after_last_exit;
  double outputs_cpu_s = 0.0;
};

struct SiloResult {
  std::string outcome;  ///< discharged | jammed | timeout
  std::size_t particles = 0;
  double mean_radius = 0.0;
  double xi = 0.0;  ///< D / (2 R_ave)
  double dt = 0.0;
  double fill_end_time = 0.0, gate_open_time = 0.0;
  bool settled = false;  ///< the KE criterion held before settle.max_time
  double settled_ke_per_particle = 0.0;
  double fill_height = 0.0;      ///< m, settled free surface at the right wall
  double settled_porosity = 0.0;  ///< below the fill height
  std::size_t discharged = 0;
  double discharged_mass = 0.0;
  double discharge_time = 0.0;  ///< from gate opening to the last exit (s)
  std::optional<double> empty_time;  ///< from gate opening to the first row with no centre above the outlet (s)
  std::optional<double> flow_rate;  ///< kg/s, steady part (20 % - 80 % of the discharged mass)
  ArchInfo arch;
  std::vector<ProbeSummary> probes;
  std::vector<TimeseriesRow> rows;
  std::vector<std::pair<double, double>> exits;  ///< (time after gate opening, mass) per removed particle
  std::uint64_t steps = 0;
  double particle_steps = 0.0;        ///< sum over steps of the particles simulated, from t = 0 (a resumed run too)
  double wall_seconds = 0.0;          ///< of this process (a resumed run: since the resume)
  double particle_steps_per_s = 0.0;  ///< this process's particle-steps / wall_seconds
  std::uint64_t list_builds = 0;
  RunCosts costs;
  ContactEvents events;
  std::size_t bridges_end = 0, bonds_end = 0;
  bool liquid_migration = false;  ///< the model moves liquid between films and bridges
  LiquidTotals liquid;            ///< at the end
  /// run_silo_group: from simulated time shared_at on, this discharge was
  /// that of specs[*shared_from], taken bit for bit (the two runs' states
  /// were the same there); nullopt: run to its end. Its costs, wall_seconds
  /// and particle_steps_per_s are then those of its own part.
  std::optional<std::size_t> shared_from;
  double shared_at = 0.0;
};

struct Progress {
  Phase phase;
  double time;
  std::size_t particles_in_silo;
  std::size_t particles_total;
  double particle_steps_per_s;
};

struct SiloCallbacks {
  std::function<void(const Progress&)> progress;  ///< about once per second of wall time
  std::function<void(const std::string&)> warning;
  /// Called at each output row with the live simulation (snapshots, frames).
  std::function<void(const Simulation&, const TimeseriesRow&)> on_row;
  /// Called once the sample has settled, just before the gate opens, with
  /// the centres of the probes (bottom first) that are now fixed.
  std::function<void(const Simulation&, const std::vector<Vec>& probe_points)> on_gate_open;
  /// Called at the end with the final state and the complete result.
  std::function<void(const Simulation&, const SiloResult&)> on_finish;
  /// Polled after every output row; once it returns true the run hands a
  /// checkpoint to on_checkpoint (if set) and throws RunStopped.
  std::function<bool(double time)> stop;
  /// Simulated seconds between checkpoints (0: none). At the first output
  /// row at or after each multiple, the complete run state (resume_silo's
  /// input) is handed to on_checkpoint.
  double checkpoint_every = 0.0;
  std::function<void(const std::string& state, double time)> on_checkpoint;
  /// A discharge kept going (the avalanche run, docs/avalanches.md): called
  /// after each removal of discharged particles with the live simulation
  /// (between steps, its state complete) and the exits (id, mass), so that
  /// it may put particles back.
  std::function<void(Simulation&, const std::vector<std::pair<ParticleId, double>>& exits)> on_exits;
  /// Called when the jam criterion holds, with the live simulation and the
  /// arch; true: the clog was broken and the discharge goes on (the quiet
  /// time counts again from now); false: the run ends jammed.
  std::function<bool(Simulation&, const ArchInfo& arch)> on_jam;
};

/// Thrown by run_silo when cb.stop asked it to stop.
class RunStopped : public std::runtime_error {
 public:
  RunStopped(const std::string& what, double time, bool checkpointed)
      : std::runtime_error(what), time_(time), checkpointed_(checkpointed) {}
  [[nodiscard]] double time() const { return time_; }
  [[nodiscard]] bool checkpointed() const { return checkpointed_; }

 private:
  double time_;
  bool checkpointed_;
};

/// The mass and inertia factor (I = factor m R^2) of a disk of radius r.
double particle_mass(const SampleSpec& s, double thickness, double r);
double inertia_factor(const SampleSpec& s);

/// Builds the simulation of a silo (walls, model, time step) without
/// particles. With spec.dry_until_gate its law is the dry law of
/// spec.contact's spring-dashpots; the run puts contact.model in at the gate.
Simulation make_silo_simulation(const SiloSpec& spec);

/// Why spec cannot be made dry until the gate (SiloSpec::dry_until_gate), or
/// "" when it can: wetting must start at the gate, the law must be the dry
/// law until wetting (LawEngine::dry_until_wet) and must not move liquid
/// (its films come with the particles), and the sample must be generated
/// (not read from a file).
std::string dry_until_gate_refusal(const SiloSpec& spec);

/// What makes a run's settled sample: `spec` with what acts only from the
/// gate opening on cleared (the cohesion law, for a spec that is or may be
/// made dry until the gate; discharge.*, jam.*; the seed). Two specs whose
/// sample_key is equal, run with dry_until_gate (or the dry law) and the same
/// seed, open the gate on the same sample, bit for bit; a study's paired
/// samples are made once for all such conditions (run_silo_group).
SiloSpec sample_key(const SiloSpec& spec);

/// Runs the experiment for several specs that share their sample (equal
/// sample_key and seed, each dry_until_gate or dry): the sample is made and
/// settled once, with specs[0], and each spec discharges it from the gate
/// on. results[i] equals run_silo(specs[i]) bit for bit (except the
/// wall-clock and cost fields: a result's filling and settling costs are
/// the shared sample's). wall_s[i]: the sample's wall seconds divided among
/// the specs plus spec i's own discharge. cb applies to each spec's part.
///
/// With share_discharges, two specs that differ only in their cohesion law
/// (equal future_key) share their discharge where they can: at the row
/// boundaries 1, 2, 4, 8, ... rows after the gate, a run whose law runs as
/// the dry law (a dry spec, or a bond law whose bonds are all broken)
/// compares the digest of its state (Simulation::save_state_as_dry and the
/// run's own) with an earlier spec's at the same boundary; when they are
/// equal the two runs go on the same, bit for bit, and its result is
/// completed from the earlier one's (SiloResult::shared_from) instead of
/// run on. The results are those of the runs run apart. Not with callbacks
/// that watch or change the live run (on_row, on_exits, on_jam, on_finish,
/// checkpoints, stop): then every spec runs to its end.
/// Throws std::invalid_argument for specs that do not share a sample.
std::vector<SiloResult> run_silo_group(const std::vector<SiloSpec>& specs, std::vector<double>& wall_s,
                                       const SiloCallbacks& cb = {}, bool share_discharges = true);

/// What makes a run's discharge from a given state: sample_key(spec) with
/// the seed, discharge.* and jam.* put back. Two specs with equal keys
/// differ at most in their cohesion law.
SiloSpec future_key(const SiloSpec& spec);

/// Runs the whole experiment. Throws SimulationError if the run blows up.
SiloResult run_silo(const SiloSpec& spec, const SiloCallbacks& cb = {});
/// Continues a run from a state handed to cb.on_checkpoint by a run of the
/// same spec; the result equals the uninterrupted run's bit for bit (except
/// the wall-clock fields). Throws std::runtime_error for a state that does
/// not fit the spec.
SiloResult resume_silo(const SiloSpec& spec, std::string_view state, const SiloCallbacks& cb = {});

/// The shortest chain of touching particles from the left to the right
/// hopper wall across the outlet (empty if none).
ArchInfo find_arch(const Simulation& sim, double outlet_width);

}  // namespace wetsilo
