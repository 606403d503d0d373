#include "wetsilo/study/trial_rows.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "wetsilo/study/seeds.hpp"
#include "wetsilo/study/statistics.hpp"

namespace wetsilo {

namespace {


/// One line (fmt "{}": the shortest text that reads back to the same double).
std::string row_line(std::string_view condition, double xi, std::size_t trial, const std::string& rest) {
  return fmt::format("{},{},{},{}\n", condition, xi, trial, rest);
}

std::size_t field_count(std::string_view header) { return split_fields(header).size(); }

}  // namespace

TrialRowLog::Key TrialRowLog::key(const TrialSpec& s) { return {s.condition_name, quantize_xi(s.xi), s.trial}; }

TrialRowLog::TrialRowLog(std::filesystem::path path, std::string header, Check check, bool one_row_per_trial)
    : path_(std::move(path)), header_(std::move(header)) {
  const std::size_t fields = field_count(header_);
  std::ifstream in(path_, std::ios::binary);
  if (in) {
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    std::size_t pos = 0;
    bool first = true;
    while (pos < text.size()) {
      const std::size_t nl = text.find('\n', pos);
      if (nl == std::string::npos) break;  // torn last line: dropped (the study redoes or loses it)
      const std::string_view line(text.data() + pos, nl - pos);
      pos = nl + 1;
      if (first) {
        first = false;
        if (line != header_)
          throw std::runtime_error(fmt::format("'{}' has another header than a wetsilo {} (move it away)",
                                               path_.string(), path_.filename().string()));
        continue;
      }
      const auto f = split_fields(line);
      double xi = 0.0;
      std::size_t trial = 0;
      if (f.size() != fields || !parse_number(f[1], xi) || !parse_number(f[2], trial)) continue;
      if (check && !check(std::vector<std::string_view>(f.begin() + 3, f.end()))) continue;
      const std::size_t rest_at = static_cast<std::size_t>(f[3].data() - line.data());
      auto& [x, rows] = rows_[{std::string(f[0]), quantize_xi(xi), trial}];
      x = xi;
      if (one_row_per_trial) rows.clear();
      rows.emplace_back(line.substr(rest_at));
    }
  }
  // Rewrite what was kept (drops a torn or malformed line), then append.
  std::string out = header_ + "\n";
  for (const auto& [k, v] : rows_)
    for (const auto& r : v.second) out += row_line(std::get<0>(k), v.first, std::get<2>(k), r);
  write_file_atomically(path_, out);
  open_for_append();
}

TrialRowLog::~TrialRowLog() {
  if (fd_ >= 0) ::close(fd_);
}

void TrialRowLog::open_for_append() {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) throw std::runtime_error(fmt::format("cannot open '{}': {}", path_.string(), std::strerror(errno)));
}

void TrialRowLog::append(const TrialSpec& s, const std::vector<std::string>& rows) {
  std::string text;
  for (const auto& r : rows) text += row_line(s.condition_name, s.xi, s.trial, r);
  const std::lock_guard lock(mutex_);
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd_, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(fmt::format("cannot write '{}': {}", path_.string(), std::strerror(errno)));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fdatasync(fd_) != 0)
    throw std::runtime_error(fmt::format("cannot fdatasync '{}': {}", path_.string(), std::strerror(errno)));
  rows_[key(s)] = {s.xi, rows};
}

std::optional<std::vector<std::string>> TrialRowLog::find(const TrialSpec& s) const {
  const std::lock_guard lock(mutex_);
  const auto it = rows_.find(key(s));
  if (it == rows_.end()) return std::nullopt;
  return it->second.second;
}

void TrialRowLog::set(const TrialSpec& s, std::optional<std::vector<std::string>> rows) {
  const std::lock_guard lock(mutex_);
  if (rows)
    rows_[key(s)] = {s.xi, std::move(*rows)};
  else
    rows_.erase(key(s));
}

void TrialRowLog::rewrite(const std::vector<TrialSpec>& specs) {
  const std::lock_guard lock(mutex_);
  std::string out = header_ + "\n";
  for (const auto& s : specs) {
    const auto it = rows_.find(key(s));
    if (it == rows_.end()) continue;
    for (const auto& r : it->second.second) out += row_line(s.condition_name, s.xi, s.trial, r);
  }
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  write_file_atomically(path_, out);
  open_for_append();
}

}  // namespace wetsilo
