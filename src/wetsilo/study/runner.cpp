#include "wetsilo/study/runner.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include "wetsilo/study/seeds.hpp"

namespace wetsilo {

void check_trial_specs(const std::vector<TrialSpec>& specs) {
  std::set<TrialKey> keys;
  std::map<std::size_t, std::string> name_of;
  std::map<std::string, std::size_t> index_of;
  std::map<std::pair<std::size_t, std::size_t>, double> xi_of;
  std::map<std::pair<std::size_t, std::uint64_t>, std::size_t> xi_index_of;
  for (const auto& s : specs) {
    check_condition_name(s.condition_name);
    if (!keys.insert(key_of(s)).second) {
      throw std::invalid_argument(fmt::format("trial specs: condition {} xi_index {} trial {} appears twice",
                                              s.condition, s.xi_index, s.trial));
    }
    const auto [n, n_new] = name_of.try_emplace(s.condition, s.condition_name);
    const auto [c, c_new] = index_of.try_emplace(s.condition_name, s.condition);
    if (n->second != s.condition_name || c->second != s.condition) {
      throw std::invalid_argument(
          fmt::format("trial specs: condition {} is named '{}' and '{}' (or "
                      "the name is used by two conditions)",
                      s.condition, n->second, s.condition_name));
    }
    const auto [x, x_new] = xi_of.try_emplace({s.condition, s.xi_index}, s.xi);
    if (x->second != s.xi) {
      throw std::invalid_argument(fmt::format("trial specs: condition '{}' xi_index {} has xi {} and {}",
                                              s.condition_name, s.xi_index, x->second, s.xi));
    }
    const auto [q, q_new] = xi_index_of.try_emplace({s.condition, quantize_xi(s.xi)}, s.xi_index);
    if (q->second != s.xi_index) {
      throw std::invalid_argument(fmt::format("trial specs: condition '{}' lists xi {} twice (xi_index {} and {})",
                                              s.condition_name, s.xi, q->second, s.xi_index));
    }
  }
}

namespace {

/// A result whose outcome is not one of the four words becomes an error
/// saying so (run_one_trial, run_unit).
void refuse_unknown_outcome(TrialResult& r) {
  if (is_valid_outcome(r.outcome)) return;
  const std::string bad = r.outcome;
  r = TrialResult{};
  r.outcome = trial_outcome::error;
  r.message = fmt::format("trial returned unknown outcome '{}'", bad);
}

bool is_grouped(const RunOptions& opts) { return opts.group_of && opts.run_group; }

}  // namespace

TrialResult run_one_trial(const TrialFn& fn, const TrialSpec& spec) {
  const auto t0 = std::chrono::steady_clock::now();
  TrialResult r;
  try {
    r = fn(spec);
    refuse_unknown_outcome(r);
  } catch (const std::exception& e) {
    r = TrialResult{};
    r.outcome = trial_outcome::error;
    r.message = e.what();
  } catch (...) {
    r = TrialResult{};
    r.outcome = trial_outcome::error;
    r.message = "unknown exception";
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::vector<std::size_t> split_logged(const std::vector<TrialSpec>& specs, const TrialLog& log, const RunOptions& opts,
                                      StudyRun& run) {
  run.records.reserve(specs.size());
  const auto previous = log.resume(specs, opts.retry_errors);
  std::vector<std::size_t> pending;  // indices into specs, canonical order
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (previous[i] && (!opts.is_saved || opts.is_saved(specs[i], *previous[i]))) {
      run.records.push_back({specs[i], *previous[i]});
    } else {
      pending.push_back(i);
    }
  }
  std::sort(pending.begin(), pending.end(),
            [&](std::size_t a, std::size_t b) { return key_of(specs[a]) < key_of(specs[b]); });
  run.resumed = run.records.size();
  return pending;
}

std::vector<std::vector<std::size_t>> make_units(const std::vector<TrialSpec>& specs,
                                                 const std::vector<std::size_t>& pending, const RunOptions& opts) {
  std::vector<std::vector<std::size_t>> units;
  const bool grouped = is_grouped(opts);
  std::map<std::uint64_t, std::size_t> unit_of;
  for (const std::size_t i : pending) {
    if (grouped) {
      const auto [it, fresh] = unit_of.try_emplace(opts.group_of(specs[i]), units.size());
      if (!fresh) {
        units[it->second].push_back(i);
        continue;
      }
    }
    units.push_back({i});
  }
  return units;
}

std::vector<TrialRecord> run_unit(const TrialFn& fn, const RunOptions& opts, const std::vector<TrialSpec>& specs,
                                  const std::vector<std::size_t>& unit) {
  std::vector<TrialRecord> out;
  if (!is_grouped(opts)) {
    for (const std::size_t i : unit) out.push_back({specs[i], run_one_trial(fn, specs[i])});
    return out;
  }
  std::vector<TrialSpec> group;
  for (const std::size_t i : unit) group.push_back(specs[i]);
  std::vector<TrialResult> results;
  std::string error;
  try {
    results = opts.run_group(group);
    if (results.size() != group.size())
      error = fmt::format("trial group returned {} results for {} trials", results.size(), group.size());
  } catch (const std::exception& e) {
    error = e.what();
  } catch (...) {
    error = "unknown exception";
  }
  for (std::size_t k = 0; k < group.size(); ++k) {
    TrialResult r;
    if (error.empty()) {
      r = std::move(results[k]);
      refuse_unknown_outcome(r);
    } else {
      r.outcome = trial_outcome::error;
      r.message = error;
    }
    out.push_back({group[k], std::move(r)});
  }
  return out;
}

void sort_canonical(std::vector<TrialRecord>& records) {
  std::sort(records.begin(), records.end(),
            [](const TrialRecord& a, const TrialRecord& b) { return key_of(a.spec) < key_of(b.spec); });
}

ProgressMeter::ProgressMeter(std::size_t total, const std::vector<TrialRecord>& resumed)
    : start_(std::chrono::steady_clock::now()) {
  p_.total = total;
  p_.done = p_.resumed = resumed.size();
  for (const auto& r : resumed) {
    if (r.result.outcome == trial_outcome::jammed) ++p_.jammed;
    if (r.result.outcome == trial_outcome::error) ++p_.errors;
  }
}

StudyProgress ProgressMeter::finished(const TrialRecord& record) {
  ++p_.done;
  ++new_done_;
  if (record.result.outcome == trial_outcome::jammed) ++p_.jammed;
  if (record.result.outcome == trial_outcome::error) ++p_.errors;
  p_.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  p_.eta_s = p_.elapsed_s / static_cast<double>(new_done_) * static_cast<double>(p_.total - p_.done);
  StudyProgress out = p_;
  out.last = &record;
  return out;
}

void keep_finished(TrialRecord record, TrialLog& log, StudyRun& run, ProgressMeter& meter, const RunOptions& opts) {
  log.append(record.spec, record.result);
  run.records.push_back(std::move(record));
  ++run.ran;
  const StudyProgress p = meter.finished(run.records.back());
  if (opts.progress) opts.progress(p);
}

StudyRun run_trials(const std::vector<TrialSpec>& specs, const TrialFn& fn, TrialLog& log, const RunOptions& opts) {
  check_trial_specs(specs);
  StudyRun run;
  const std::vector<std::size_t> pending = split_logged(specs, log, opts, run);
  const std::vector<std::vector<std::size_t>> units = make_units(specs, pending, opts);
  ProgressMeter meter(specs.size(), run.records);

  std::atomic<std::size_t> next{0};
  std::atomic<bool> abort{false};
  std::mutex mutex;  // guards run, meter, fatal and the progress callback
  std::exception_ptr fatal;

  const auto work = [&] {
    for (;;) {
      if (abort.load() || (opts.stop != nullptr && opts.stop->load())) return;
      const std::size_t slot = next.fetch_add(1);
      if (slot >= units.size()) return;
      std::vector<TrialRecord> records = run_unit(fn, opts, specs, units[slot]);
      const std::lock_guard lock(mutex);
      try {
        for (TrialRecord& record : records) keep_finished(std::move(record), log, run, meter, opts);
      } catch (...) {
        if (!fatal) fatal = std::current_exception();
        abort.store(true);
        return;
      }
    }
  };

  std::size_t jobs = opts.jobs == 0 ? std::max(1U, std::thread::hardware_concurrency()) : opts.jobs;
  jobs = std::min(jobs, std::max<std::size_t>(units.size(), 1));
  if (jobs <= 1) {
    work();
  } else {
    std::vector<std::jthread> pool;
    pool.reserve(jobs);
    for (std::size_t t = 0; t < jobs; ++t) pool.emplace_back(work);
  }  // the jthreads join here
  if (fatal) std::rethrow_exception(fatal);

  run.not_run = pending.size() - run.ran;
  run.stopped = run.not_run > 0;
  sort_canonical(run.records);
  if (opts.rewrite_sorted) log.rewrite(run.records);
  return run;
}

}  // namespace wetsilo
