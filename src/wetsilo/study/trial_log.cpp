#include "wetsilo/study/trial_log.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "wetsilo/core/text.hpp"
#include "wetsilo/study/seeds.hpp"
#include "wetsilo/study/statistics.hpp"

namespace wetsilo {

bool is_valid_outcome(const std::string& outcome) {
  return outcome == trial_outcome::discharged || outcome == trial_outcome::jammed ||
         outcome == trial_outcome::timeout || outcome == trial_outcome::error;
}

void check_condition_name(std::string_view name) {
  if (name.empty() || name.find_first_of(",\"\r\n") != std::string_view::npos) {
    throw std::invalid_argument(
        fmt::format("condition name '{}' cannot be written to trials.csv: it "
                    "must be non-empty and contain no "
                    "comma, quote or line break",
                    name));
  }
}

std::string format_trial_line(const TrialSpec& spec, const TrialResult& result) {
  check_condition_name(spec.condition_name);
  (void)quantize_xi(spec.xi);  // throws for a xi that could not be read back as a key
  if (!is_valid_outcome(result.outcome)) {
    throw std::invalid_argument(
        fmt::format("trial outcome '{}' is not one of discharged, jammed, timeout, error", result.outcome));
  }
  return fmt::format("{},{},{},{},{},{},{},{},{}\n", spec.condition_name, spec.xi, spec.trial, spec.seed,
                     result.outcome, result.particles_discharged, result.time_s, result.arch_size, result.wall_s);
}

namespace {

bool fail(std::string* why, std::string text) {
  if (why != nullptr) *why = std::move(text);
  return false;
}

[[noreturn]] void throw_errno(const std::string& what, const std::filesystem::path& path) {
  throw std::runtime_error(fmt::format("trial log: cannot {} '{}': {}", what, path.string(), std::strerror(errno)));
}

void write_all(int fd, std::string_view text, const std::filesystem::path& path) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw_errno("write", path);
    }
    done += static_cast<std::size_t>(n);
  }
}

// Rows match specs on the same quantities the seed is derived from.
using RowKey = std::tuple<std::string, std::uint64_t, std::size_t>;
RowKey row_key(const std::string& name, double xi, std::size_t trial) { return {name, quantize_xi(xi), trial}; }

}  // namespace

std::optional<LoggedTrial> parse_trial_line(std::string_view line, std::string* why) {
  std::string_view f[9];
  std::size_t n = 0;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    if (n == 9) {
      fail(why, "more than 9 fields");
      return std::nullopt;
    }
    f[n++] = line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  if (n != 9) {
    fail(why, fmt::format("{} fields, expected 9", n));
    return std::nullopt;
  }
  LoggedTrial t;
  t.condition_name = std::string(f[0]);
  t.result.outcome = std::string(f[4]);
  const bool ok = (!t.condition_name.empty() || fail(why, "empty condition")) &&
                  (parse_number(f[1], t.xi) || fail(why, "bad xi")) &&
                  ((std::isfinite(t.xi) && std::fabs(t.xi) < 9e9) || fail(why, "xi out of range")) &&
                  (parse_number(f[2], t.trial) || fail(why, "bad trial")) &&
                  (parse_number(f[3], t.seed) || fail(why, "bad seed")) &&
                  (is_valid_outcome(t.result.outcome) || fail(why, "bad outcome")) &&
                  (parse_number(f[5], t.result.particles_discharged) || fail(why, "bad particles_discharged")) &&
                  (parse_number(f[6], t.result.time_s) || fail(why, "bad time_s")) &&
                  (parse_number(f[7], t.result.arch_size) || fail(why, "bad arch_size")) &&
                  (parse_number(f[8], t.result.wall_s) || fail(why, "bad wall_s"));
  if (!ok) return std::nullopt;
  return t;
}

TrialLog::TrialLog(std::filesystem::path path) : path_(std::move(path)) {
  const std::string header = std::string(trial_log_header) + "\n";
  std::string text;
  {
    std::ifstream in(path_, std::ios::binary);
    if (in) {
      std::ostringstream ss;
      ss << in.rdbuf();
      text = ss.str();
    }
  }
  // Absent, empty, or torn while its header was being written: start afresh.
  if (text.size() < header.size() && header.compare(0, text.size(), text) == 0) {
    write_file_atomically(path_, header);
    open_for_append();
    return;
  }
  const std::size_t first_nl = text.find('\n');
  const std::string_view found =
      std::string_view(text).substr(0, first_nl == std::string::npos ? text.size() : first_nl);
  if (found != trial_log_header) {
    throw std::runtime_error(
        fmt::format("trial log '{}' has header '{}' but this study writes '{}': the file "
                    "was written by a different study or "
                    "program; choose another output directory or remove the file",
                    path_.string(), found.substr(0, 200), trial_log_header));
  }

  std::string kept = header;                // header + good lines, for a rewrite
  std::size_t end_of_good = header.size();  // byte offset after the last good line
  bool bad_before_good = false;
  std::size_t pos = header.size();
  std::size_t line_no = 1;
  while (pos < text.size()) {
    ++line_no;
    const std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) {
      dropped_.push_back(fmt::format("line {}: no trailing newline (half-written)", line_no));
      break;
    }
    const std::string_view line = std::string_view(text).substr(pos, nl - pos);
    std::string why;
    if (auto row = parse_trial_line(line, &why)) {
      if (!dropped_.empty()) bad_before_good = true;
      recovered_.push_back(std::move(*row));
      kept.append(line);
      kept.push_back('\n');
      end_of_good = nl + 1;
    } else {
      dropped_.push_back(fmt::format("line {}: {}", line_no, why));
    }
    pos = nl + 1;
  }
  if (!dropped_.empty()) {
    if (bad_before_good) {
      write_file_atomically(path_, kept);
    } else {
      if (::truncate(path_.c_str(), static_cast<off_t>(end_of_good)) != 0) throw_errno("truncate", path_);
    }
  }
  open_for_append();
  if (!dropped_.empty() && ::fsync(fd_) != 0) throw_errno("fsync", path_);
}

TrialLog::~TrialLog() {
  if (fd_ >= 0) ::close(fd_);
}

void TrialLog::open_for_append() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) throw_errno("open", path_);
}

std::vector<std::optional<TrialResult>> TrialLog::resume(const std::vector<TrialSpec>& specs, bool retry_errors) const {
  std::map<RowKey, const LoggedTrial*> last;
  for (const auto& row : recovered_) last[row_key(row.condition_name, row.xi, row.trial)] = &row;
  std::vector<std::optional<TrialResult>> out(specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const TrialSpec& s = specs[i];
    const auto it = last.find(row_key(s.condition_name, s.xi, s.trial));
    if (it == last.end()) continue;
    const LoggedTrial& row = *it->second;
    if (row.seed != s.seed) {
      throw std::runtime_error(
          fmt::format("trial log '{}': condition '{}' xi {} trial {} was run with seed {} "
                      "but this study derives seed {}: the "
                      "log is from a study with another base seed or study.samples; choose another output "
                      "directory",
                      path_.string(), s.condition_name, s.xi, s.trial, row.seed, s.seed));
    }
    if (retry_errors && row.result.outcome == trial_outcome::error) continue;
    out[i] = row.result;
  }
  return out;
}

std::set<TrialKey> TrialLog::finished_keys(const std::vector<TrialSpec>& specs, bool retry_errors) const {
  const auto done = resume(specs, retry_errors);
  std::set<TrialKey> keys;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (done[i]) keys.insert(key_of(specs[i]));
  }
  return keys;
}

void TrialLog::append(const TrialSpec& spec, const TrialResult& result) {
  const std::string line = format_trial_line(spec, result);
  const std::lock_guard lock(mutex_);
  write_all(fd_, line, path_);
  if (::fdatasync(fd_) != 0) throw_errno("fdatasync", path_);
}

void TrialLog::rewrite(const std::vector<TrialRecord>& records) {
  std::string text = std::string(trial_log_header) + "\n";
  std::set<RowKey> written;
  for (const auto& r : records) {
    text += format_trial_line(r.spec, r.result);
    written.insert(row_key(r.spec.condition_name, r.spec.xi, r.spec.trial));
  }
  for (const auto& row : recovered_) {
    if (written.count(row_key(row.condition_name, row.xi, row.trial)) != 0) continue;
    TrialSpec s;
    s.condition_name = row.condition_name;
    s.xi = row.xi;
    s.trial = row.trial;
    s.seed = row.seed;
    text += format_trial_line(s, row.result);
  }
  const std::lock_guard lock(mutex_);
  write_file_atomically(path_, text);
  open_for_append();  // the old descriptor points at the replaced inode
}

}  // namespace wetsilo
