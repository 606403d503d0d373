// The study layer's vocabulary: what one trial is asked to do (TrialSpec) and
// what it reports (TrialResult). The study layer knows no physics: a trial is
// a callback (TrialFn) that the caller builds from its config.
#pragma once

#include <compare>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

namespace wetsilo {

/// One trial to run. (condition, xi_index, trial) is its key: unique within a
/// study and the canonical sort order of every output.
struct TrialSpec {
  std::size_t condition = 0;   ///< index of the condition in the study
  std::string condition_name;  ///< stable name; written to trials.csv, hashed
                               ///< into the seed
  std::size_t xi_index = 0;    ///< index of xi in the condition's list
  double xi = 0.0;             ///< outlet width / mean diameter
  std::size_t trial = 0;       ///< 0 .. N_trials-1
  std::uint64_t seed = 0;      ///< from derive_trial_seed
};

/// What a silo trial measures beyond trials.csv's columns (written to
/// trial_details.csv by the study, docs/physics.md §4 and §6). Plain numbers:
/// the runners carry them back from a trial, threads or MPI ranks, without
/// reading them.
struct TrialDetails {
  double mean_radius = 0.0;       ///< realised mean radius of the sample (m)
  double outlet_width = 0.0;      ///< D (m)
  bool settled = false;           ///< the settling criterion was met
  double fill_height = 0.0;       ///< m
  double porosity = 0.0;          ///< settled
  double p1_peak_fill = 0.0;      ///< Pa, bottom probe, max over filling and settling
  double p1_peak_settle = 0.0;    ///< Pa, bottom probe, max over settling only (the packing at rest,
                                  ///< without the impacts of the falling sample)
  double p1_peak_discharge = 0.0; ///< Pa, bottom probe, max after the gate opened
};

/// What a trial reports. The runner fills wall_s (it times the callback) and,
/// for a callback that throws, outcome "error" and message.
struct TrialResult {
  std::string outcome;  ///< one of trial_outcome::{discharged, jammed, timeout, error}
  std::size_t particles_discharged = 0;
  double time_s = 0.0;        ///< simulated time to the jam or to empty (or the limit)
  std::size_t arch_size = 0;  ///< particles in the blocking arch (0 if none)
  double wall_s = 0.0;        ///< wall-clock seconds the trial took
  std::string message;        ///< error text; not written to trials.csv
  std::optional<TrialDetails> details;  ///< what the trial measured, if it ran to an end;
                                        ///< not in trials.csv (a resumed trial has none)
  std::string payload;  ///< what a kind of trial returns beyond these fields, as bytes its study
                        ///< encodes and decodes (an avalanche trial: its avalanches,
                        ///< study/avalanche_study.hpp); the runners carry it back unread; not in
                        ///< trials.csv (the study saves it, see RunOptions::is_saved)
};

namespace trial_outcome {
inline constexpr const char* discharged = "discharged";
inline constexpr const char* jammed = "jammed";
inline constexpr const char* timeout = "timeout";
inline constexpr const char* error = "error";
}  // namespace trial_outcome

/// True for the four outcome words above.
bool is_valid_outcome(const std::string& outcome);

using TrialFn = std::function<TrialResult(const TrialSpec&)>;

/// A finished trial: what was asked and what came back.
struct TrialRecord {
  TrialSpec spec;
  TrialResult result;
};

struct TrialKey {
  std::size_t condition = 0;
  std::size_t xi_index = 0;
  std::size_t trial = 0;
  auto operator<=>(const TrialKey&) const = default;
};

inline TrialKey key_of(const TrialSpec& s) { return {s.condition, s.xi_index, s.trial}; }

}  // namespace wetsilo
