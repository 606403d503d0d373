// An avalanche study (docs/avalanches.md §7): a study config with an
// [avalanche] table runs, for each (condition, xi), study.trials independent
// avalanche runs (run_avalanches, the seeds as any study derives them) on the
// study's runners, and pools their avalanches per point.
//
// What a trial returns beyond its trials.csv line travels in
// TrialResult::payload (encode_avalanche_trial), so that MPI ranks carry it
// back unread; rank 0 saves it in avalanches.csv (one row per avalanche) and
// avalanche_trials.csv (one row per trial, written after its avalanches: a
// trial whose row is missing is run again, RunOptions::is_saved).
//
// Per point, over the avalanches after each trial's first (which starts from
// the settled packing, not a broken arch): <s> with its standard error,
// p = 1/<s> with SE_p = SE<s>/<s>^2, the exponential fit with its KS test
// (size_statistics, silo/avalanche.hpp), and the CPU cost. Files:
// avalanche_points.csv, avalanches.png (the complementary distributions, one
// panel per condition, one curve per xi), mean-avalanche.png (<s> vs xi),
// and report.md (the two laws of <s>(xi), study/avalanche_laws.hpp, and
// J(N) = 1 - (1 - p)^N beside a jamming study's P_J).
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "wetsilo/silo/avalanche.hpp"
#include "wetsilo/study/statistics.hpp"
#include "wetsilo/study/study_config.hpp"
#include "wetsilo/study/study_report.hpp"
#include "wetsilo/study/trial.hpp"
#include "wetsilo/study/trial_rows.hpp"

namespace wetsilo {

/// What one avalanche trial measured.
struct AvalancheTrial {
  std::vector<AvalancheRecord> avalanches;
  std::string ended_by;  ///< "count" | "max_time"
  std::size_t failed_unclogs = 0;
  std::size_t reinserted = 0;
  std::size_t unfinished_size = 0;
  double cpu_s = 0.0;  ///< CPU time of the thread that ran it (a measurement: differs run to run)
};

std::string encode_avalanche_trial(const AvalancheTrial& t);
/// nullopt if the bytes are not a whole, well-formed AvalancheTrial.
std::optional<AvalancheTrial> decode_avalanche_trial(std::string_view bytes);

/// The TrialFn of an avalanche study (captures `study` by reference; thread-safe):
/// run_avalanches on the trial's spec, the result as for a jamming trial
/// (outcome "jammed" at the count's last clog, "timeout" at avalanche.max_time)
/// with the avalanches in the payload.
TrialFn make_avalanche_trial_fn(const StudyConfig& study);

/// avalanches.csv and avalanche_trials.csv of an avalanche study's folder.
class AvalancheTrialLog {
 public:
  static constexpr std::string_view rows_file = "avalanches.csv";
  static constexpr std::string_view trials_file = "avalanche_trials.csv";
  static constexpr std::string_view trials_header =
      "condition,xi,trial,avalanches,ended_by,failed_unclogs,reinserted,unfinished_size,cpu_s";

  explicit AvalancheTrialLog(const std::filesystem::path& dir);
  /// The avalanches' rows, then the trial's row (each durable before the next).
  void append(const TrialSpec& spec, const AvalancheTrial& t);
  /// A trial whose row and every avalanche row were saved; nullopt otherwise.
  std::optional<AvalancheTrial> find(const TrialSpec& spec) const;
  /// Both files rewritten atomically with the trials of `specs` that find() holds, in that order.
  void rewrite(const std::vector<TrialSpec>& specs);

 private:
  TrialRowLog rows_, trials_;
};

/// One (condition, xi) of the study, its trials pooled.
struct AvalanchePoint {
  std::size_t condition = 0;
  std::string condition_name;
  double xi = 0.0;
  std::size_t trials = 0;    ///< trials with avalanches saved
  std::size_t recorded = 0;  ///< avalanches recorded, each trial's first included
  std::vector<double> sizes; ///< the avalanches after each trial's first, trial by trial
  AvalancheStats stats;      ///< over `sizes`
  std::optional<double> clog_probability_stderr;  ///< SE<s> / <s>^2
  std::size_t failed_unclogs = 0;
  std::size_t trials_cut = 0;       ///< trials ended by avalanche.max_time, their last avalanche unfinished
  std::size_t unfinished_size = 0;  ///< the particles of those unfinished avalanches
  /// (sum of sizes + unfinished_size) / used: the exponential's mean by maximum likelihood
  /// when the unfinished avalanches count as right-censored sizes (docs/avalanches.md §7).
  std::optional<double> mean_size_censored;
  double cpu_s = 0.0;  ///< summed over the trials
  /// s, the longest pause between two exits inside one avalanche, over all
  /// its avalanches (each trial's first included); nullopt: none recorded.
  std::optional<double> longest_pause;
  double quiet_time = 0.0;  ///< s, the condition's jam.quiet_time (docs/avalanches.md section 1)
};

/// Every (condition, xi) of the study in its order, from the trials in `data`.
std::vector<AvalanchePoint> avalanche_points(const StudyConfig& study, const std::vector<TrialRecord>& records,
                                             const std::map<TrialKey, AvalancheTrial>& data);
/// avalanche_points.csv (header and one row per point; an empty field for a value that does not exist).
std::string avalanche_points_csv(const std::vector<AvalanchePoint>& points);
/// The points whose longest pause exceeds half their quiet time: there the
/// quiet time may split flowing avalanches in two (report.md warns).
std::vector<const AvalanchePoint*> points_near_their_quiet_time(const std::vector<AvalanchePoint>& points);

/// J(N) = 1 - (1 - p)^N with SE_J = N (1 - p)^(N-1) SE_p, beside the
/// fresh-sample P_J of the same condition name and xi; they agree when the
/// 95 % intervals J +- 1.96 SE_J (cut to [0, 1]) and Wilson's of P_J overlap.
struct JammingComparison {
  std::string condition_name;
  double xi = 0.0;
  std::size_t particles = 0;  ///< N: the condition's sample.count
  double j = 0.0, j_stderr = 0.0, j_lo = 0.0, j_hi = 1.0;
  JammingRow fresh;
  bool agree = false;
};
std::optional<JammingComparison> compare_with_jamming(const AvalanchePoint& point, std::size_t particles,
                                                      const std::vector<JammingRow>& fresh);

/// avalanche_points.csv, avalanches.png, mean-avalanche.png and report.md in dir; returns the files written.
std::vector<std::filesystem::path> write_avalanche_study_outputs(const std::filesystem::path& dir,
                                                                 const StudyReportInput& in,
                                                                 const std::map<TrialKey, AvalancheTrial>& data);

}  // namespace wetsilo
