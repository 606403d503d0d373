// Runs the trials of a study on a pool of threads (docs/physics.md §6).
//
// Trials differ in length (a jam ends one early), so threads take the next
// unstarted trial when they come free rather than a fixed share. Each result
// is appended to trials.csv as it arrives; the returned records, and the
// final rewrite of trials.csv, are in the canonical order (condition,
// xi_index, trial), so the outcome of a study does not depend on the job
// count (only wall_s, a measurement, differs from run to run).
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <vector>

#include "wetsilo/study/trial.hpp"
#include "wetsilo/study/trial_log.hpp"

namespace wetsilo {

struct StudyProgress {
  std::size_t done = 0;               ///< finished trials, resumed ones included
  std::size_t total = 0;              ///< trials in the study
  std::size_t resumed = 0;            ///< of done, taken from an earlier trials.csv
  std::size_t jammed = 0;             ///< of done, outcome "jammed"
  std::size_t errors = 0;             ///< of done, outcome "error"
  double elapsed_s = 0.0;             ///< wall time since this run started
  double eta_s = -1.0;                ///< remaining/throughput of this run; -1 until known
  const TrialRecord* last = nullptr;  ///< the trial that just finished
};

/// Called once per finished trial, serialised (never two at once), from the
/// thread that ran the trial (rank 0 under MPI). Keep it short. An error
/// trial arrives here with last->result.message set: that is the report.
using ProgressFn = std::function<void(const StudyProgress&)>;

/// Trials run by one call (paired samples: the trials that discharge one
/// sample, study/silo_trial.hpp): one result per spec, in their order, each
/// with its own wall_s (the runner does not time a group).
using TrialGroupFn = std::function<std::vector<TrialResult>(const std::vector<TrialSpec>&)>;

struct RunOptions {
  std::size_t jobs = 1;               ///< threads; 0 = std::thread::hardware_concurrency()
  std::atomic<bool>* stop = nullptr;  ///< checked before each trial starts (SIGINT sets it)
  ProgressFn progress;                ///< may be empty
  bool retry_errors = true;           ///< rerun trials the log records as "error"
  bool rewrite_sorted = true;         ///< at the end, rewrite trials.csv in canonical order
  /// For a trial that trials.csv lists as finished: whether what it returned
  /// beyond its line (TrialResult::payload, saved by the progress callback,
  /// after the line) was saved too; false runs it again. Empty: every listed
  /// trial counts. (A crash between the line and the save loses nothing.)
  std::function<bool(const TrialSpec&, const TrialResult&)> is_saved;
  /// With both set, the trials to run of equal group_of(spec) run together
  /// in one call of run_group (a unit, handed to one thread or rank, in the
  /// canonical order of its first trial); else each alone through the
  /// TrialFn. A group that throws, or returns another number of results,
  /// makes each of its trials outcome "error" with the message.
  std::function<std::uint64_t(const TrialSpec&)> group_of;
  TrialGroupFn run_group;
};

struct StudyRun {
  std::vector<TrialRecord> records;  ///< resumed + new, canonical order
  std::size_t resumed = 0;           ///< taken from the log
  std::size_t ran = 0;               ///< run now
  std::size_t not_run = 0;           ///< left unstarted because stop was set
  bool stopped = false;              ///< the stop flag cut the study short
};

/// Runs every spec the log does not already hold, on opts.jobs threads.
/// A trial that throws (or returns an unknown outcome) becomes outcome
/// "error" with the message kept; the study goes on. An I/O error of the log,
/// or an exception from the progress callback, stops handing out trials,
/// waits for the running ones, and is rethrown.
/// Throws std::invalid_argument for bad specs (see check_trial_specs).
StudyRun run_trials(const std::vector<TrialSpec>& specs, const TrialFn& fn, TrialLog& log, const RunOptions& opts = {});

// Pieces shared with the MPI runner.

/// Keys unique; each condition index has one name and each name one index
/// (names are valid CSV fields); each (condition, xi_index) one xi, and no
/// two xi of a condition equal to 1e-9 (they would share seeds and log rows).
void check_trial_specs(const std::vector<TrialSpec>& specs);

/// Calls fn, timing it into wall_s; an exception or an unknown outcome
/// becomes outcome "error" with the message in result.message.
TrialResult run_one_trial(const TrialFn& fn, const TrialSpec& spec);

void sort_canonical(std::vector<TrialRecord>& records);

/// The pending trials (indices into specs, canonical order) as units of
/// work: each alone, or by opts.group_of when opts.run_group is set.
std::vector<std::vector<std::size_t>> make_units(const std::vector<TrialSpec>& specs,
                                                 const std::vector<std::size_t>& pending, const RunOptions& opts);

/// Runs one unit: its trial through run_one_trial, or the group through
/// opts.run_group (errors as RunOptions says). One record per index.
std::vector<TrialRecord> run_unit(const TrialFn& fn, const RunOptions& opts, const std::vector<TrialSpec>& specs,
                                  const std::vector<std::size_t>& unit);

/// The trials the log holds (and opts.is_saved accepts) go into run.records
/// (run.resumed counts them); returns the indices of the others, to run, in
/// canonical order.
std::vector<std::size_t> split_logged(const std::vector<TrialSpec>& specs, const TrialLog& log, const RunOptions& opts,
                                      StudyRun& run);

/// Counts progress and estimates the remaining time from this run's rate.
class ProgressMeter {
 public:
  ProgressMeter(std::size_t total, const std::vector<TrialRecord>& resumed);
  StudyProgress finished(const TrialRecord& record);

 private:
  std::chrono::steady_clock::time_point start_;
  StudyProgress p_;
  std::size_t new_done_ = 0;
};

/// A trial just run, kept: appended to the log (which may throw), added to
/// run.records and counted, then reported through opts.progress. Both
/// runners (threads and MPI) keep their trials so.
void keep_finished(TrialRecord record, TrialLog& log, StudyRun& run, ProgressMeter& meter, const RunOptions& opts);

}  // namespace wetsilo
