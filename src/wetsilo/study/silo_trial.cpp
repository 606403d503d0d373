#include "wetsilo/study/silo_trial.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/study/seeds.hpp"
#include "wetsilo/study/statistics.hpp"

namespace wetsilo {

std::uint64_t study_trial_seed(std::uint64_t base_seed, std::string_view condition, double xi, std::size_t trial) {
  return derive_trial_seed(base_seed, condition, xi, trial) &
         static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
}

std::vector<TrialSpec> make_trial_specs(const StudyConfig& study) {
  std::vector<TrialSpec> specs;
  for (std::size_t c = 0; c < study.conditions.size(); ++c) {
    const auto& cond = study.conditions[c];
    for (std::size_t x = 0; x < cond.xi.size(); ++x)
      for (std::size_t t = 0; t < study.trials; ++t)
        specs.push_back({c, cond.name, x, cond.xi[x], t, study_trial_seed(study.base_seed, cond.name, cond.xi[x], t)});
  }
  return specs;
}

ResolvedTrial resolve_trial(const StudyConfig& study, const TrialRef& ref) {
  std::string names;
  for (std::size_t c = 0; c < study.conditions.size(); ++c) {
    const auto& cond = study.conditions[c];
    names += (names.empty() ? "" : ", ") + cond.name;
    if (cond.name != ref.condition) continue;
    if (ref.xi_index >= cond.xi.size())
      throw ConfigError(fmt::format("--trial {}: xi index {} is out of range: condition \"{}\" has {} xi (0..{})",
                                    format_trial_ref(ref.condition, ref.xi_index, ref.trial), ref.xi_index, cond.name,
                                    cond.xi.size(), cond.xi.size() - 1));
    if (ref.trial >= study.trials)
      throw ConfigError(fmt::format("--trial {}: trial {} is out of range: study.trials = {} (0..{})",
                                    format_trial_ref(ref.condition, ref.xi_index, ref.trial), ref.trial, study.trials,
                                    study.trials - 1));
    const double xi = cond.xi[ref.xi_index];
    ResolvedTrial r;
    r.spec = {c, cond.name, ref.xi_index, xi, ref.trial, study_trial_seed(study.base_seed, cond.name, xi, ref.trial)};
    r.table = trial_table(study, c, xi, r.spec.seed);
    return r;
  }
  throw ConfigError(fmt::format("--trial {}: no condition \"{}\" in the study (conditions: {})",
                                format_trial_ref(ref.condition, ref.xi_index, ref.trial), ref.condition, names));
}

namespace {

template <typename T>
bool parse_field(std::string_view s, T& out) {
  if (s.empty()) return false;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc{} && p == s.data() + s.size();
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t i = s.find(sep, start);
    out.push_back(s.substr(start, i == std::string_view::npos ? std::string_view::npos : i - start));
    if (i == std::string_view::npos) return out;
    start = i + 1;
  }
}

/// The eight detail values, from the text fields of a trial_details.csv row.
constexpr std::size_t kDetailFields = 8;
bool parse_details(const std::vector<std::string_view>& f, std::size_t first, TrialDetails& d) {
  if (f.size() != first + kDetailFields) return false;
  int settled = 0;
  bool ok = parse_field(f[first], d.mean_radius) && parse_field(f[first + 1], d.outlet_width) &&
            parse_field(f[first + 2], settled) && parse_field(f[first + 3], d.fill_height) &&
            parse_field(f[first + 4], d.porosity) && parse_field(f[first + 5], d.p1_peak_fill) &&
            parse_field(f[first + 6], d.p1_peak_settle) && parse_field(f[first + 7], d.p1_peak_discharge);
  d.settled = settled != 0;
  return ok && (settled == 0 || settled == 1);
}

/// One row of trial_details.csv, with its newline (fmt "{}": the shortest
/// text that reads back to the same double).
std::string details_row(std::string_view condition, double xi, std::size_t trial, const TrialDetails& d) {
  return fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", condition, xi, trial, d.mean_radius, d.outlet_width,
                     d.settled ? 1 : 0, d.fill_height, d.porosity, d.p1_peak_fill, d.p1_peak_settle,
                     d.p1_peak_discharge);
}

[[noreturn]] void throw_errno(const std::string& what, const std::filesystem::path& path) {
  throw std::runtime_error(
      fmt::format("trial details: cannot {} '{}': {}", what, path.string(), std::strerror(errno)));
}

}  // namespace

TrialDetails details_of(const SiloResult& res, const SiloSpec& spec) {
  TrialDetails d;
  d.mean_radius = res.mean_radius;
  d.outlet_width = spec.geometry.outlet_width;
  d.settled = res.settled;
  d.fill_height = res.fill_height;
  d.porosity = res.settled_porosity;
  for (const auto& row : res.rows) {
    if (row.pressure.empty()) continue;
    double& peak = row.phase == Phase::discharge ? d.p1_peak_discharge : d.p1_peak_fill;
    peak = std::max(peak, row.pressure[0]);
    if (row.phase == Phase::settling) d.p1_peak_settle = std::max(d.p1_peak_settle, row.pressure[0]);
  }
  return d;
}

TrialResult trial_result_of(const SiloResult& res, const SiloSpec& spec) {
  TrialResult r;
  r.outcome = res.outcome;
  r.particles_discharged = res.discharged;
  r.time_s = res.discharge_time;
  r.arch_size = res.arch.particles.size();
  r.details = details_of(res, spec);
  return r;
}

TrialFn make_silo_trial_fn(const StudyConfig& study) {
  return [&study](const TrialSpec& t) {
    const SiloSpec spec = trial_silo_spec(study, t.condition, t.xi, t.seed);
    const SiloResult res = run_silo(spec);  // SimulationError -> outcome "error" (run_one_trial)
    return trial_result_of(res, spec);
  };
}

TrialDetailsLog::TrialDetailsLog(std::filesystem::path path) : path_(std::move(path)) {
  std::ifstream in(path_, std::ios::binary);
  if (in) {
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    std::size_t pos = 0;
    bool first = true;
    while (pos < text.size()) {
      const std::size_t nl = text.find('\n', pos);
      if (nl == std::string::npos) break;  // torn last line: dropped (the trial is redone or its details lost)
      const std::string_view line(text.data() + pos, nl - pos);
      pos = nl + 1;
      if (first) {
        first = false;
        if (line != header)
          throw std::runtime_error(fmt::format("trial details: '{}' has another header; it is not a wetsilo "
                                               "trial_details.csv (move it away)",
                                               path_.string()));
        continue;
      }
      const auto f = split(line, ',');
      TrialDetails d;
      double xi = 0.0;
      std::size_t trial = 0;
      if (f.size() != 3 + kDetailFields || !parse_field(f[1], xi) || !parse_field(f[2], trial) || !parse_details(f, 3, d)) continue;
      rows_[{std::string(f[0]), quantize_xi(xi), trial}] = {xi, d};
    }
  }
  // Rewrite what was kept (drops a torn or malformed line), then append.
  std::string out(header);
  out += '\n';
  for (const auto& [k, v] : rows_) out += details_row(std::get<0>(k), v.first, std::get<2>(k), v.second);
  write_file_atomically(path_, out);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) throw_errno("open", path_);
}

TrialDetailsLog::~TrialDetailsLog() {
  if (fd_ >= 0) ::close(fd_);
}

void TrialDetailsLog::append(const TrialSpec& s, const TrialDetails& d) {
  const std::string line = details_row(s.condition_name, s.xi, s.trial, d);
  const std::lock_guard lock(mutex_);
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw_errno("write", path_);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fdatasync(fd_) != 0) throw_errno("fdatasync", path_);
  rows_[{s.condition_name, quantize_xi(s.xi), s.trial}] = {s.xi, d};
}

std::optional<TrialDetails> TrialDetailsLog::find(const TrialSpec& s) const {
  const std::lock_guard lock(mutex_);
  const auto it = rows_.find({s.condition_name, quantize_xi(s.xi), s.trial});
  if (it == rows_.end()) return std::nullopt;
  return it->second.second;
}

void TrialDetailsLog::rewrite(const std::vector<TrialSpec>& specs) {
  const std::lock_guard lock(mutex_);
  std::string out(header);
  out += '\n';
  for (const auto& s : specs) {
    const auto it = rows_.find({s.condition_name, quantize_xi(s.xi), s.trial});
    if (it != rows_.end()) out += details_row(s.condition_name, s.xi, s.trial, it->second.second);
  }
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  write_file_atomically(path_, out);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) throw_errno("open", path_);
}

}  // namespace wetsilo
