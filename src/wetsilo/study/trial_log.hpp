// trials.csv: the durable record of a study, one line per finished trial.
//
// Each trial is appended as one complete line by a single write() on an
// O_APPEND descriptor and then fdatasync'd, so after a crash (or SIGKILL, or
// power loss) the file holds every trial that was reported finished plus at
// most one torn last line. Opening an existing file recovers it: a last line
// without its newline, or any line that does not parse, is dropped (the file
// is truncated back to the last good line, or rewritten atomically if a bad
// line sits between good ones), and the rows kept let a rerun skip the trials
// already done. A file whose header is not ours was written by some other
// program or study layout and is refused, never overwritten.
//
// Values: floating point as fmt "{}" (shortest text that round-trips), read
// back with std::from_chars, so a resumed study sees bit-identical numbers.
// The error message of a failed trial is not a column (the header is fixed);
// it is kept in the returned TrialResult and reported by the runner.
#pragma once

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "wetsilo/study/trial.hpp"

namespace wetsilo {

inline constexpr std::string_view trial_log_header =
    "condition,xi,trial,seed,outcome,particles_discharged,time_s,arch_size,"
    "wall_s";

/// One row of trials.csv (the file knows names and xi values, not indices).
struct LoggedTrial {
  std::string condition_name;
  double xi = 0.0;
  std::size_t trial = 0;
  std::uint64_t seed = 0;
  TrialResult result;
};

/// The row text for one trial, with its trailing newline.
std::string format_trial_line(const TrialSpec& spec, const TrialResult& result);
/// Parses one row (without newline); nullopt (and a reason) if malformed.
std::optional<LoggedTrial> parse_trial_line(std::string_view line, std::string* why = nullptr);
/// Throws std::invalid_argument unless the name can be a bare CSV field
/// (non-empty, no comma, quote, CR or LF).
void check_condition_name(std::string_view name);

class TrialLog {
 public:
  /// Opens path, creating it (with its header) if absent or empty, otherwise
  /// recovering it as described above. Throws std::runtime_error on a header
  /// mismatch or an I/O error.
  explicit TrialLog(std::filesystem::path path);
  ~TrialLog();
  TrialLog(const TrialLog&) = delete;
  TrialLog& operator=(const TrialLog&) = delete;

  const std::filesystem::path& path() const { return path_; }
  /// Rows found on open, in file order (a retried key can appear twice).
  const std::vector<LoggedTrial>& recovered() const { return recovered_; }
  /// One description per line dropped on open ("line 7: no trailing newline").
  const std::vector<std::string>& dropped() const { return dropped_; }

  /// For each spec, the last recovered result for its key, if any; a row
  /// with outcome "error" counts only if retry_errors is false. Rows match on
  /// (condition_name, xi to 1e-9, trial). Throws std::runtime_error if a
  /// matching row carries another seed (the log is from another base seed, or study.samples).
  std::vector<std::optional<TrialResult>> resume(const std::vector<TrialSpec>& specs, bool retry_errors = true) const;
  /// The keys resume() finds finished: a rerun skips them.
  std::set<TrialKey> finished_keys(const std::vector<TrialSpec>& specs, bool retry_errors = true) const;

  /// Appends one row: one write(), then fdatasync. Thread-safe.
  void append(const TrialSpec& spec, const TrialResult& result);

  /// Atomically replaces the file with the header, records in the order
  /// given, then any recovered row whose key is not among records (a trial of
  /// a larger earlier study, say), in file order. Appends continue after it.
  void rewrite(const std::vector<TrialRecord>& records);

 private:
  void open_for_append();

  std::filesystem::path path_;
  int fd_ = -1;
  std::mutex mutex_;
  std::vector<LoggedTrial> recovered_;
  std::vector<std::string> dropped_;
};

}  // namespace wetsilo
