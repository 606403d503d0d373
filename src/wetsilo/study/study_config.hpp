// A jamming-probability study's config (docs/physics.md §6; paper 3.2, Figs. 7-8).
//
// A study config is a silo config (the base: every key `wetsilo run` takes)
// plus a [study] table naming the conditions and the xi grid:
//
//   [study]
//   trials = 100                 # N_trials per (condition, xi); default 100
//   xi = [3.0, 4.0, 5.0, 6.0]    # xi = D / (2 R_ave)
//   title = "..."                # optional: plot and report title
//   notes = "..."                # optional: copied into report.md
//   compare_jamming = "..."      # avalanche studies only: a jamming.csv to compare J(N) with
//   samples = "fresh"            # or "paired": conditions that differ only from the
//                                # gate on discharge one sample per (xi, trial)
//   share_discharges = true      # paired: two conditions whose runs reach the same
//                                # state share the discharge from there (run_silo_group)
//
//   [[study.conditions]]         # explicit conditions ...
//   name = "mono-dry"
//   set = { "contact.model" = "dry" }
//   xi = [...]                   # optional: this condition's own grid
//
//   [[study.axes]]               # ... and/or a grid: one condition per
//   name = "size"                # combination of one level of each axis,
//   [[study.axes.levels]]        # named "mono-dry", its `set`s merged in
//   name = "mono"                # axis order (two levels setting the same
//   set = { "sample.radius_max" = 0.001 }   # key is an error)
//
// `set` holds key overrides in the silo config's own keys (quoted dotted
// keys, or nested tables). A condition may not set `seed` (each trial's seed
// is derived from the base `seed`, the condition name, xi and the trial
// index) or `silo.outlet_width` (it is xi x 2 R_ave). R_ave is the mean of
// the condition's radius range, (radius_min + radius_max) / 2: for the
// paper's polydisperse sample, 1.025 mm, not its stated 1.00 mm (docs/physics.md §4).
//
// With an [avalanche] table in the base (or set by every condition) each
// trial is an avalanche run (docs/avalanches.md §7), not a fresh-sample
// discharge; a study is one or the other for all its conditions.
//
// A trial's config is: the file, then the command line's --set overrides,
// then the condition's `set`, then silo.outlet_width and seed. Every
// condition is checked at every xi through read_silo_spec before anything
// runs, so a bad condition stops the study with the key's own message. The
// study keeps each condition's SiloSpec as a value; a trial's spec is that
// value with the outlet width and the seed set (trial_silo_spec), with no
// TOML between them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "wetsilo/silo/avalanche.hpp"
#include "wetsilo/silo/spec.hpp"

namespace wetsilo {

struct StudyCondition {
  std::string name;
  toml::table set;          ///< flattened overrides: dotted key -> value
  std::vector<double> xi;   ///< this condition's grid
  double mean_radius = 0.0; ///< R_ave = (radius_min + radius_max) / 2 (m)
  SiloSpec spec;            ///< read at xi[0] (seed = base seed): the reports' and every trial's spec
  std::string size_key;     ///< the resolved [sample], as text: the report pairs dry and wet on it
  std::string model_key;    ///< the resolved [contact] less what the radii derive: pairs mono and poly
  std::optional<AvalancheSpec> avalanche;  ///< its [avalanche] table (read at xi[0]): an avalanche study
  /// study.samples = "paired" and a wet law that can wait for the gate
  /// (dry_until_gate_refusal): its trials make their sample with the dry law
  /// (contact.dry_until_gate = true in trial_table and the spec).
  bool dry_until_gate = false;
};

struct StudyConfig {
  std::string source;  ///< the config file, for messages and the re-run command
  toml::table base;    ///< the file after --set, without [study]
  std::vector<StudyCondition> conditions;
  std::size_t trials = 100;
  std::uint64_t base_seed = 1;
  std::string title;  ///< study.title, default the file's stem
  std::string notes;  ///< study.notes, copied into report.md (e.g. what a quick study relaxes)
  /// Every condition has an [avalanche] table: each trial is an avalanche run
  /// (docs/avalanches.md §7), not a fresh-sample discharge. All or none.
  bool avalanches = false;
  /// study.samples = "paired" (docs/physics.md §6): at each xi and trial
  /// index, the conditions whose samples are made alike (equal sample_key,
  /// silo/experiment.hpp) discharge one sample, made with the seed of the
  /// first of them in the study's order (sample_leader). Default "fresh":
  /// every trial its own sample.
  bool paired = false;
  /// study.share_discharges (paired samples only; default true): the
  /// conditions of a sample that differ only in their cohesion law share
  /// their discharge from the first row boundary where their runs' states
  /// are the same (run_silo_group): the same results, bit for bit.
  bool share_discharges = true;
  /// study.compare_jamming: a fresh-sample study's jamming.csv whose P_J the
  /// avalanche study's J(N) is set beside in report.md ("" for none).
  std::string compare_jamming;
};

/// Reads and validates a study from a parsed config (after --set). Throws
/// ConfigError naming the condition, the key and the value.
StudyConfig read_study_config(toml::table root, std::string source);

/// D = xi x 2 R_ave (m), the one place it is computed, so that a study's
/// trials, `wetsilo run --trial` and the report give the same bits.
double outlet_width(const StudyCondition& condition, double xi);

/// The complete silo config of one trial (no [study] table), for `wetsilo run
/// --trial`, which reads it with its picture keys.
toml::table trial_table(const StudyConfig& study, std::size_t condition, double xi, std::uint64_t seed);

/// The spec of one trial: the condition's spec with the outlet width for xi
/// and the seed (top bit cleared, as the config's int64 `seed` holds it).
/// Throws std::invalid_argument for an xi not in the condition's list (the
/// silo was checked at those only).
SiloSpec trial_silo_spec(const StudyConfig& study, std::size_t condition, double xi, std::uint64_t seed);

/// The condition whose sample condition `condition` discharges at xi: with
/// paired samples, the first condition in the study's order that lists xi
/// and makes its sample alike (equal sample_key at xi); else, and when there
/// is none before it, `condition` itself. Its name seeds the trial.
std::size_t sample_leader(const StudyConfig& study, std::size_t condition, double xi);

/// `CONDITION/XI_INDEX/TRIAL`, as `wetsilo run CONFIG --trial` takes it.
struct TrialRef {
  std::string condition;
  std::size_t xi_index = 0;
  std::size_t trial = 0;
};
std::string format_trial_ref(std::string_view condition, std::size_t xi_index, std::size_t trial);
/// Throws ConfigError for text that is not CONDITION/XI_INDEX/TRIAL.
TrialRef parse_trial_ref(std::string_view text);

}  // namespace wetsilo
