// A study's CSV of rows keyed by trial (condition, xi, trial, then the
// fields of one kind of row): trial_details.csv, and an avalanche study's
// avalanches.csv and avalanche_trials.csv. Rows are appended durably (one
// write() of all the rows of a trial on an O_APPEND descriptor, then
// fdatasync) as trials finish, read back when the study resumes (a torn last
// line, a line with the wrong number of fields or one the row's check
// refuses are dropped), and rewritten sorted, atomically, at the end.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "wetsilo/core/text.hpp"
#include "wetsilo/study/trial.hpp"

namespace wetsilo {

class TrialRowLog {
 public:
  /// The fields of a row after condition, xi and trial; true if they are well formed.
  using Check = std::function<bool(const std::vector<std::string_view>& fields)>;
  /// `header` is the whole first line (it begins "condition,xi,trial,");
  /// `what` names the file in messages. With one_row_per_trial a later row of a
  /// trial replaces the earlier one on reading; otherwise the rows of a trial
  /// are kept in file order, every block appended (the study picks).
  /// Throws std::runtime_error when the file has another header or cannot be written.
  TrialRowLog(std::filesystem::path path, std::string header, Check check, bool one_row_per_trial);
  ~TrialRowLog();
  TrialRowLog(const TrialRowLog&) = delete;
  TrialRowLog& operator=(const TrialRowLog&) = delete;

  /// Appends the rows of one trial (each the fields after trial, no newline)
  /// in one write, then fdatasync; they replace what the log held for it. Thread-safe.
  void append(const TrialSpec& spec, const std::vector<std::string>& rows);
  /// The rows held for a trial (the fields after trial), in order; nullopt if none.
  std::optional<std::vector<std::string>> find(const TrialSpec& spec) const;
  /// Replaces (or with nullopt forgets) what the log holds for a trial, in memory only (the next rewrite writes it).
  void set(const TrialSpec& spec, std::optional<std::vector<std::string>> rows);
  /// Rewrites the file atomically with the rows of `specs`, in that order.
  void rewrite(const std::vector<TrialSpec>& specs);

 private:
  using Key = std::tuple<std::string, std::uint64_t, std::size_t>;  ///< name, quantize_xi, trial
  static Key key(const TrialSpec& s);
  void open_for_append();

  std::filesystem::path path_;
  std::string header_;
  int fd_ = -1;
  mutable std::mutex mutex_;
  std::map<Key, std::pair<double, std::vector<std::string>>> rows_;  ///< key -> (xi, rows)
};

}  // namespace wetsilo
