// The silo trial of a jamming study (docs/physics.md §6): builds one trial's silo from
// the study config (the condition's spec with the outlet width from xi and the
// derived seed), runs fill -> settle -> discharge with run_silo, and reports the outcome.
//
// Besides the TrialResult columns of trials.csv, each trial measures a few
// things the paper's conclusions (a)-(b) and docs/physics.md §4 need: the realised mean
// radius, the settled state and the bottom probe's peak pressure before and
// after the gate opens (TrialDetails, trial.hpp). They travel back in
// TrialResult::details, and the study writes them to trial_details.csv.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "wetsilo/study/study_config.hpp"
#include "wetsilo/silo/experiment.hpp"
#include "wetsilo/study/runner.hpp"
#include "wetsilo/study/trial.hpp"
#include "wetsilo/study/trial_rows.hpp"

namespace wetsilo {

/// The seed of trial `trial` of (condition, xi): derive_trial_seed with its
/// top bit cleared, so that it fits the config's `seed` key (a TOML integer,
/// int64) and `wetsilo run --trial` passes the very same value.
std::uint64_t study_trial_seed(std::uint64_t base_seed, std::string_view condition, double xi, std::size_t trial);

/// Every trial of the study, canonical order (condition, xi_index, trial).
std::vector<TrialSpec> make_trial_specs(const StudyConfig& study);

/// One trial of the study named CONDITION/XI_INDEX/TRIAL, checked against
/// the study (ConfigError for an unknown condition or an index out of range).
struct ResolvedTrial {
  TrialSpec spec;
  toml::table table;  ///< the trial's complete silo config, for `wetsilo run --trial`
};
ResolvedTrial resolve_trial(const StudyConfig& study, const TrialRef& ref);

TrialDetails details_of(const SiloResult& res, const SiloSpec& spec);
/// outcome, particles discharged, time to the jam or to empty (discharge_time),
/// arch size, and details_of(res, spec).
TrialResult trial_result_of(const SiloResult& res, const SiloSpec& spec);

/// The TrialFn of a study (captures `study` by reference; thread-safe).
TrialFn make_silo_trial_fn(const StudyConfig& study);

/// The TrialGroupFn of a study with paired samples: the trials of one
/// sample (equal seeds) through run_silo_group, each trial's wall_s its share
/// of the sample plus its own discharge. A discharge that blows up makes the
/// group run again trial by trial, so that only that trial is an error.
TrialGroupFn make_silo_group_fn(const StudyConfig& study);

/// study.samples = "paired": opts groups the trials by their sample (the
/// seed) and runs each group with make_silo_group_fn; else opts is left as is.
void use_paired_samples(const StudyConfig& study, RunOptions& opts);

/// A paired trial whose discharge was another condition's trial, bit for
/// bit, from from_s seconds after the gate opened on (study.share_discharges,
/// run_silo_group; docs/studies.md §3b). It travels in TrialResult::payload.
struct SharedDischarge {
  std::string same_as;  ///< the other trial's condition (same xi and trial index)
  double from_s = 0.0;
};
std::string encode_shared_discharge(const SharedDischarge& s);
/// nullopt for a payload that is not one.
std::optional<SharedDischarge> decode_shared_discharge(std::string_view payload);

/// shared_discharges.csv: one row per paired trial that shared its
/// discharge, appended as trials finish, rewritten sorted at the end (as
/// TrialDetailsLog).
class SharedDischargeLog {
 public:
  static constexpr std::string_view header = "condition,xi,trial,same_as,from_s";
  explicit SharedDischargeLog(std::filesystem::path path);
  void append(const TrialSpec& spec, const SharedDischarge& s);
  void rewrite(const std::vector<TrialSpec>& specs) { rows_.rewrite(specs); }
  /// How many of `specs` have a row.
  [[nodiscard]] std::size_t count(const std::vector<TrialSpec>& specs) const;

 private:
  TrialRowLog rows_;
};

/// trial_details.csv: one row per trial that reported details, appended
/// durably (one write + fdatasync) as trials finish, read back on resume
/// (incomplete or malformed lines are skipped), rewritten sorted at the end.
class TrialDetailsLog {
 public:
  static constexpr std::string_view header =
      "condition,xi,trial,mean_radius_m,outlet_width_m,settled,fill_height_m,porosity,p1_peak_fill_pa,"
      "p1_peak_settle_pa,p1_peak_discharge_pa";

  explicit TrialDetailsLog(std::filesystem::path path);

  void append(const TrialSpec& spec, const TrialDetails& d);
  std::optional<TrialDetails> find(const TrialSpec& spec) const;
  /// Rewrites the file atomically with the rows of `specs` that have details, in that order.
  void rewrite(const std::vector<TrialSpec>& specs) { rows_.rewrite(specs); }

 private:
  TrialRowLog rows_;
};

}  // namespace wetsilo
