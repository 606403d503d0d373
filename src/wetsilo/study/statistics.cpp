#include "wetsilo/study/statistics.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <fstream>
#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>
#include <utility>

#include "wetsilo/core/text.hpp"

namespace wetsilo {

Interval wilson_interval(std::size_t k, std::size_t n, double z) {
  if (k > n) throw std::invalid_argument(fmt::format("wilson_interval: k = {} exceeds n = {}", k, n));
  if (!(z > 0.0)) throw std::invalid_argument(fmt::format("wilson_interval: z = {} must be > 0", z));
  if (n == 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n);
  const double p = static_cast<double>(k) / nn;
  const double z2 = z * z;
  const double denom = 1.0 + z2 / nn;
  const double centre = (p + z2 / (2.0 * nn)) / denom;
  const double half = z * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn)) / denom;
  // At k = 0 (k = n) the bound is exactly 0 (1); rounding would leave ~1e-17.
  const double lo = k == 0 ? 0.0 : std::max(0.0, centre - half);
  const double hi = k == n ? 1.0 : std::min(1.0, centre + half);
  return {lo, hi};
}

std::vector<JammingRow> jamming_table(const std::vector<TrialRecord>& records) {
  std::map<std::pair<std::size_t, std::size_t>, JammingRow> groups;
  for (const auto& r : records) {
    auto [it, fresh] = groups.try_emplace({r.spec.condition, r.spec.xi_index});
    JammingRow& row = it->second;
    if (fresh) {
      row.condition = r.spec.condition;
      row.condition_name = r.spec.condition_name;
      row.xi_index = r.spec.xi_index;
      row.xi = r.spec.xi;
    }
    const std::string& o = r.result.outcome;
    if (o == trial_outcome::error) {
      ++row.n_error;
      continue;
    }
    ++row.n_trials;
    if (o == trial_outcome::jammed) ++row.n_jammed;
    if (o == trial_outcome::timeout) ++row.n_timeout;
  }
  std::vector<JammingRow> rows;
  rows.reserve(groups.size());
  for (auto& [key, row] : groups) {
    row.p_jam = row.n_trials == 0 ? 0.0 : static_cast<double>(row.n_jammed) / static_cast<double>(row.n_trials);
    const Interval ci = wilson_interval(row.n_jammed, row.n_trials);
    row.wilson_lo = ci.lo;
    row.wilson_hi = ci.hi;
    rows.push_back(std::move(row));
  }
  return rows;
}

namespace {
constexpr std::string_view kJammingHeader = "condition,xi,n_trials,n_jammed,p_jam,wilson_lo,wilson_hi,n_timeout,n_error";

}  // namespace

std::vector<JammingRow> read_jamming_csv(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(fmt::format("cannot read '{}': {}", path.string(), std::strerror(errno)));
  std::string line;
  if (!std::getline(in, line) || line != kJammingHeader)
    throw std::runtime_error(fmt::format("'{}' does not begin with the header {}", path.string(), kJammingHeader));
  std::vector<JammingRow> rows;
  for (std::size_t no = 2; std::getline(in, line); ++no) {
    const auto f = split_fields(line);
    JammingRow r;
    if (f.size() != 9 || f[0].empty() || !parse_number(f[1], r.xi) || !parse_number(f[2], r.n_trials) ||
        !parse_number(f[3], r.n_jammed) || !parse_number(f[4], r.p_jam) || !parse_number(f[5], r.wilson_lo) ||
        !parse_number(f[6], r.wilson_hi) || !parse_number(f[7], r.n_timeout) || !parse_number(f[8], r.n_error) ||
        r.n_jammed > r.n_trials)
      throw std::runtime_error(fmt::format("'{}' line {}: not a row of 9 fields (condition, then numbers): {}",
                                           path.string(), no, line));
    r.condition_name = std::string(f[0]);
    rows.push_back(std::move(r));
  }
  return rows;
}

void write_jamming_csv(const std::filesystem::path& path, const std::vector<JammingRow>& rows) {
  std::string text = std::string(kJammingHeader) + "\n";
  for (const auto& r : rows) {
    text += fmt::format("{},{},{},{},{},{},{},{},{}\n", r.condition_name, r.xi, r.n_trials, r.n_jammed, r.p_jam,
                        r.wilson_lo, r.wilson_hi, r.n_timeout, r.n_error);
  }
  write_file_atomically(path, text);
}

namespace {

[[noreturn]] void throw_errno(const std::string& what, const std::filesystem::path& path) {
  throw std::runtime_error(fmt::format("{} '{}': {}", what, path.string(), std::strerror(errno)));
}

void fsync_directory(const std::filesystem::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;  // best effort: some file systems refuse directory fds
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

void write_file_atomically(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::path tmp = path;
  tmp += fmt::format(".tmp.{}", ::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw_errno("cannot create", tmp);
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int saved = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      errno = saved;
      throw_errno("cannot write", tmp);
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int saved = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    errno = saved;
    throw_errno("cannot fsync", tmp);
  }
  ::close(fd);
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int saved = errno;
    ::unlink(tmp.c_str());
    errno = saved;
    throw_errno("cannot rename temporary file onto", path);
  }
  fsync_directory(path.parent_path());
}

}  // namespace wetsilo
