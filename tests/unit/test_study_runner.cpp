#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <mutex>
#include <set>
#include <stdexcept>

#include "test_study_fake_trial.hpp"
#include "wetsilo/study/runner.hpp"
#include "wetsilo/study/statistics.hpp"

namespace wetsilo {
namespace {

using test::fake_specs;
using test::fake_trial;
using test::lines_without_wall_s;
using test::read_text;
using test::TempDir;

/// Everything but wall_s, which measures the machine, not the trial.
void expect_same_records(const std::vector<TrialRecord>& a, const std::vector<TrialRecord>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(key_of(a[i].spec), key_of(b[i].spec)) << i;
    EXPECT_EQ(a[i].spec.seed, b[i].spec.seed) << i;
    EXPECT_EQ(a[i].result.outcome, b[i].result.outcome) << i;
    EXPECT_EQ(a[i].result.particles_discharged, b[i].result.particles_discharged) << i;
    EXPECT_EQ(a[i].result.time_s, b[i].result.time_s) << i;
    EXPECT_EQ(a[i].result.arch_size, b[i].result.arch_size) << i;
    EXPECT_EQ(a[i].result.message, b[i].result.message) << i;
  }
}

bool is_canonical(const std::vector<TrialRecord>& r) {
  return std::is_sorted(r.begin(), r.end(),
                        [](const TrialRecord& a, const TrialRecord& b) { return key_of(a.spec) < key_of(b.spec); });
}

TEST(StudyRunner, SameResultsAndSameFileForAnyJobCount) {
  const auto specs = fake_specs(42, 8);  // 48 trials
  std::vector<TrialRecord> reference;
  std::vector<std::string> reference_file;
  std::size_t expected_jams = 0;
  for (const auto& s : specs) expected_jams += fake_trial(s).outcome == "jammed" ? 1 : 0;
  ASSERT_GT(expected_jams, 5U);

  for (const std::size_t jobs : {1U, 2U, 4U}) {
    TempDir dir(fmt::format("runner_jobs{}", jobs));
    const auto path = dir.path / "trials.csv";
    std::vector<std::string> unsorted;
    {
      // First without the final rewrite: the file is in completion order.
      TrialLog log(path);
      RunOptions opts;
      opts.jobs = jobs;
      opts.rewrite_sorted = false;
      const StudyRun run = run_trials(specs, fake_trial, log, opts);
      EXPECT_EQ(run.ran, specs.size());
      EXPECT_EQ(run.resumed, 0U);
      EXPECT_FALSE(run.stopped);
      EXPECT_TRUE(is_canonical(run.records));
      unsorted = lines_without_wall_s(read_text(path));
      // Then the same study again in a fresh log, with the sorted rewrite.
    }
    std::filesystem::remove(path);
    TrialLog log(path);
    RunOptions opts;
    opts.jobs = jobs;
    const StudyRun run = run_trials(specs, fake_trial, log, opts);
    const auto sorted = lines_without_wall_s(read_text(path));
    ASSERT_EQ(sorted.size(), specs.size() + 1);
    // Completion order may differ from canonical order, but it is the same set
    // of rows.
    auto unsorted_copy = unsorted;
    auto sorted_copy = sorted;
    std::sort(unsorted_copy.begin(), unsorted_copy.end());
    std::sort(sorted_copy.begin(), sorted_copy.end());
    EXPECT_EQ(unsorted_copy, sorted_copy);
    if (jobs > 1 && unsorted != sorted) {
      std::printf(
          "[ info ] jobs=%zu: trials.csv was in completion order "
          "before the rewrite\n",
          jobs);
    }
    std::size_t jams = 0;
    for (const auto& r : run.records) jams += r.result.outcome == "jammed" ? 1 : 0;
    EXPECT_EQ(jams, expected_jams);
    if (reference.empty()) {
      reference = run.records;
      reference_file = sorted;
    } else {
      expect_same_records(run.records, reference);
      EXPECT_EQ(sorted, reference_file) << "jobs=" << jobs;
    }
  }
}

TEST(StudyRunner, ThreadsReallyRunConcurrently) {
  std::vector<TrialSpec> specs = fake_specs(1, 2);  // 12 trials
  std::atomic<int> running{0};
  std::atomic<int> peak{0};
  const TrialFn fn = [&](const TrialSpec& s) {
    const int now = ++running;
    int p = peak.load();
    while (now > p && !peak.compare_exchange_weak(p, now)) {
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    --running;
    return fake_trial(s);
  };
  TempDir dir("runner_concurrent");
  TrialLog log(dir.path / "trials.csv");
  RunOptions opts;
  opts.jobs = 4;
  run_trials(specs, fn, log, opts);
  EXPECT_GE(peak.load(), 2);
  EXPECT_LE(peak.load(), 4);
}

TEST(StudyRunner, AThrowingTrialBecomesAnErrorAndIsRetriedOnResume) {
  const auto specs = fake_specs(7, 4);
  const TrialKey bad{1, 2, 3};
  const TrialFn flaky = [&](const TrialSpec& s) {
    if (key_of(s) == bad) throw std::runtime_error("solver blew up at step 17");
    return fake_trial(s);
  };
  TempDir dir("runner_error");
  const auto path = dir.path / "trials.csv";
  std::vector<std::string> reported;
  {
    TrialLog log(path);
    RunOptions opts;
    opts.jobs = 3;
    opts.progress = [&](const StudyProgress& p) {
      if (p.last->result.outcome == "error") reported.push_back(p.last->result.message);
    };
    const StudyRun run = run_trials(specs, flaky, log, opts);
    ASSERT_EQ(run.records.size(), specs.size());
    std::size_t errors = 0;
    for (const auto& r : run.records) {
      if (r.result.outcome != "error") continue;
      ++errors;
      EXPECT_EQ(key_of(r.spec), bad);
      EXPECT_EQ(r.result.message, "solver blew up at step 17");
    }
    EXPECT_EQ(errors, 1U);
    EXPECT_EQ(jamming_table(run.records).back().n_error, 1U);
  }
  EXPECT_EQ(reported, std::vector<std::string>{"solver blew up at step 17"});

  // Rerun with the bug fixed: only the failed trial runs again.
  std::atomic<int> calls{0};
  TrialLog log(path);
  const StudyRun rerun = run_trials(
      specs,
      [&](const TrialSpec& s) {
        ++calls;
        EXPECT_EQ(key_of(s), bad);
        return fake_trial(s);
      },
      log);
  EXPECT_EQ(calls.load(), 1);
  EXPECT_EQ(rerun.resumed, specs.size() - 1);
  for (const auto& r : rerun.records) EXPECT_NE(r.result.outcome, "error");
  // The final file holds one row per trial: the old error row was replaced.
  EXPECT_EQ(lines_without_wall_s(read_text(path)).size(), specs.size() + 1);
  EXPECT_EQ(read_text(path).find(",error,"), std::string::npos);
}

TEST(StudyRunner, UnknownOutcomeIsAnError) {
  std::vector<TrialSpec> specs = {fake_specs(3, 1)[0]};
  TempDir dir("runner_unknown");
  TrialLog log(dir.path / "trials.csv");
  const StudyRun run = run_trials(
      specs,
      [](const TrialSpec&) {
        TrialResult r;
        r.outcome = "stuck";
        return r;
      },
      log);
  ASSERT_EQ(run.records.size(), 1U);
  EXPECT_EQ(run.records[0].result.outcome, "error");
  EXPECT_NE(run.records[0].result.message.find("stuck"), std::string::npos);
}

TEST(StudyRunner, StopFlagSavesFinishedTrialsAndStartsNoMore) {
  const auto specs = fake_specs(11, 8);  // 48
  TempDir dir("runner_stop");
  const auto path = dir.path / "trials.csv";
  std::atomic<bool> stop{false};
  std::atomic<int> started{0};
  const TrialFn counted = [&](const TrialSpec& s) {
    ++started;
    return fake_trial(s);
  };
  StudyRun first;
  {
    TrialLog log(path);
    RunOptions opts;
    opts.jobs = 3;
    opts.stop = &stop;
    opts.progress = [&](const StudyProgress& p) {
      if (p.done == 5) stop = true;
    };
    first = run_trials(specs, counted, log, opts);
  }
  EXPECT_TRUE(first.stopped);
  EXPECT_GE(first.ran, 5U);
  EXPECT_LE(first.ran,
            5U + 3U);  // at most the trials already running when it was set
  EXPECT_EQ(first.ran, static_cast<std::size_t>(started.load()));
  EXPECT_EQ(first.not_run, specs.size() - first.ran);
  EXPECT_EQ(first.records.size(), first.ran);
  EXPECT_TRUE(is_canonical(first.records));
  EXPECT_EQ(lines_without_wall_s(read_text(path)).size(),
            first.ran + 1);  // every finished trial saved

  // Resume: only the rest runs, and the result equals an uninterrupted study.
  stop = false;
  started = 0;
  TrialLog log(path);
  RunOptions opts;
  opts.jobs = 2;
  const StudyRun rest = run_trials(specs, counted, log, opts);
  EXPECT_EQ(rest.resumed, first.ran);
  EXPECT_EQ(static_cast<std::size_t>(started.load()), specs.size() - first.ran);
  EXPECT_FALSE(rest.stopped);

  TempDir fresh_dir("runner_stop_fresh");
  TrialLog fresh_log(fresh_dir.path / "trials.csv");
  const StudyRun fresh = run_trials(specs, fake_trial, fresh_log);
  expect_same_records(rest.records, fresh.records);
  EXPECT_EQ(lines_without_wall_s(read_text(path)), lines_without_wall_s(read_text(fresh_dir.path / "trials.csv")));
}

TEST(StudyRunner, ResumeAfterACrashSkipsFinishedTrialsAndRedoesTheTornOne) {
  const auto specs = fake_specs(5, 4);  // 24
  TempDir full_dir("runner_full");
  TrialLog full_log(full_dir.path / "trials.csv");
  const StudyRun full = run_trials(specs, fake_trial, full_log);
  const std::string full_text = read_text(full_dir.path / "trials.csv");

  // A crash after 10 rows, in the middle of writing the 11th.
  std::size_t cut = 0;
  for (int nl = 0; nl < 11; ++nl) cut = full_text.find('\n', cut) + 1;
  const std::size_t torn = full_text.find(',', full_text.find(',', cut) + 1);
  TempDir dir("runner_crash");
  const auto path = dir.path / "trials.csv";
  { std::ofstream(path, std::ios::binary) << full_text.substr(0, torn); }

  std::set<TrialKey> ran;
  TrialLog log(path);
  EXPECT_EQ(log.dropped().size(), 1U);
  EXPECT_EQ(log.finished_keys(specs).size(), 10U);
  RunOptions opts;
  opts.jobs = 2;
  std::mutex m;
  const StudyRun run = run_trials(
      specs,
      [&](const TrialSpec& s) {
        const std::lock_guard lock(m);
        ran.insert(key_of(s));
        return fake_trial(s);
      },
      log, opts);
  EXPECT_EQ(run.resumed, 10U);
  EXPECT_EQ(run.ran, 14U);
  EXPECT_EQ(ran.size(), 14U);
  EXPECT_EQ(ran.count(key_of(specs[10])), 1U);  // the torn one was redone
  EXPECT_EQ(ran.count(key_of(specs[9])), 0U);   // the last whole one was not
  expect_same_records(run.records, full.records);
  // The resumed rows keep their recorded wall_s exactly.
  for (std::size_t i = 0; i < 10; ++i) EXPECT_EQ(run.records[i].result.wall_s, full.records[i].result.wall_s);
  EXPECT_EQ(lines_without_wall_s(read_text(path)), lines_without_wall_s(full_text));
}

TEST(StudyRunner, ProgressCountsJamsAndEstimatesTheRest) {
  const auto specs = fake_specs(9, 3);  // 18
  TempDir dir("runner_progress");
  TrialLog log(dir.path / "trials.csv");
  std::vector<StudyProgress> seen;
  RunOptions opts;
  opts.jobs = 2;
  opts.progress = [&](const StudyProgress& p) { seen.push_back(p); };
  const StudyRun run = run_trials(specs, fake_trial, log, opts);
  ASSERT_EQ(seen.size(), specs.size());
  std::size_t jams = 0;
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].done, i + 1);
    EXPECT_EQ(seen[i].total, specs.size());
    EXPECT_GE(seen[i].eta_s, 0.0);
    if (i > 0) {
      EXPECT_GE(seen[i].elapsed_s, seen[i - 1].elapsed_s);
    }
  }
  for (const auto& r : run.records) jams += r.result.outcome == "jammed" ? 1 : 0;
  EXPECT_EQ(seen.back().jammed, jams);
  EXPECT_EQ(seen.back().eta_s, 0.0);
}

TEST(StudyRunner, ALogFailureStopsTheStudyAndIsRethrown) {
  const auto specs = fake_specs(2, 4);
  TempDir dir("runner_fatal");
  TrialLog log(dir.path / "trials.csv");
  RunOptions opts;
  opts.jobs = 2;
  std::atomic<int> calls{0};
  opts.progress = [&](const StudyProgress&) {
    if (++calls == 3) throw std::runtime_error("disk full");
  };
  EXPECT_THROW(run_trials(specs, fake_trial, log, opts), std::runtime_error);
  EXPECT_LE(calls.load(), 3 + 1);  // no more trials handed out after the failure
}

TEST(StudyRunner, BadSpecsAreRefused) {
  auto specs = fake_specs(1, 2);
  auto dup = specs;
  dup.push_back(specs[0]);
  TempDir dir("runner_badspecs");
  TrialLog log(dir.path / "trials.csv");
  EXPECT_THROW(run_trials(dup, fake_trial, log), std::invalid_argument);
  auto renamed = specs;
  renamed[1].condition_name = "other";  // condition 0 with two names
  EXPECT_THROW(run_trials(renamed, fake_trial, log), std::invalid_argument);
  auto comma = specs;
  for (auto& s : comma) {
    if (s.condition == 0) s.condition_name = "a,b";
  }
  EXPECT_THROW(run_trials(comma, fake_trial, log), std::invalid_argument);
  auto same_xi = specs;
  for (auto& s : same_xi) {
    if (s.xi_index == 1) s.xi = 2.5 + 1e-12;  // equal to xi_index 0 at 1e-9
  }
  EXPECT_THROW(run_trials(same_xi, fake_trial, log), std::invalid_argument);
}


// Grouped trials (RunOptions::group_of, run_group: paired samples): each
// group runs in one call with all its pending trials, whatever the job
// count; a group that throws makes each of its trials an error; a resumed
// study calls a group with only its trials not yet logged.
TEST(StudyRunner, GroupsRunTogetherAndResumeWithTheirMissingTrials) {
  const auto specs = fake_specs(11, 3);  // 2 conditions x 3 xi x 3 trials
  // One group per (xi, trial): the two conditions' trials.
  const auto group_of = [](const TrialSpec& s) { return static_cast<std::uint64_t>(s.xi_index * 100 + s.trial); };
  std::mutex mutex;
  std::vector<std::vector<TrialKey>> calls;
  const TrialGroupFn group = [&](const std::vector<TrialSpec>& g) {
    {
      const std::lock_guard lock(mutex);
      std::vector<TrialKey> keys;
      for (const auto& s : g) keys.push_back(key_of(s));
      calls.push_back(keys);
    }
    std::vector<TrialResult> out;
    for (const auto& s : g) {
      if (s.xi_index == 1 && s.trial == 2) throw std::runtime_error("the sample blew up");
      out.push_back(fake_trial(s));
    }
    return out;
  };
  const TrialFn alone = [](const TrialSpec&) -> TrialResult { throw std::logic_error("a grouped trial ran alone"); };
  for (const std::size_t jobs : {1U, 3U}) {
    TempDir dir(fmt::format("runner_groups_{}", jobs));
    calls.clear();
    TrialLog log(dir.path / "trials.csv");
    RunOptions opts;
    opts.jobs = jobs;
    opts.group_of = group_of;
    opts.run_group = group;
    const StudyRun run = run_trials(specs, alone, log, opts);
    ASSERT_EQ(run.records.size(), specs.size());
    EXPECT_EQ(calls.size(), 9U) << "one call per (xi, trial)";
    for (const auto& keys : calls) {
      ASSERT_EQ(keys.size(), 2U);
      EXPECT_EQ(keys[0].condition, 0U);
      EXPECT_EQ(keys[1].condition, 1U);
      EXPECT_EQ(keys[0].xi_index, keys[1].xi_index);
      EXPECT_EQ(keys[0].trial, keys[1].trial);
    }
    for (const auto& r : run.records) {
      if (r.spec.xi_index == 1 && r.spec.trial == 2) {
        EXPECT_EQ(r.result.outcome, "error");
        EXPECT_EQ(r.result.message, "the sample blew up");
      } else {
        EXPECT_EQ(r.result.outcome, fake_trial(r.spec).outcome);
        EXPECT_EQ(r.result.time_s, fake_trial(r.spec).time_s);
      }
    }
  }
  // A log that holds one condition's trials of a group: the resume calls the
  // group with the other's alone.
  TempDir dir("runner_groups_resume");
  const auto path = dir.path / "trials.csv";
  {
    TrialLog log(path);
    std::vector<TrialSpec> first;
    for (const auto& s : specs)
      if (s.condition == 0) first.push_back(s);
    (void)run_trials(first, fake_trial, log);
  }
  calls.clear();
  TrialLog log(path);
  RunOptions opts;
  opts.group_of = group_of;
  opts.run_group = [&](const std::vector<TrialSpec>& g) {
    std::vector<TrialKey> keys;
    for (const auto& s : g) keys.push_back(key_of(s));
    calls.push_back(keys);
    std::vector<TrialResult> out;
    for (const auto& s : g) out.push_back(fake_trial(s));
    return out;
  };
  const StudyRun run = run_trials(specs, alone, log, opts);
  EXPECT_EQ(run.resumed, specs.size() / 2);
  EXPECT_EQ(run.ran, specs.size() / 2);
  ASSERT_EQ(calls.size(), 9U);
  for (const auto& keys : calls) {
    ASSERT_EQ(keys.size(), 1U);
    EXPECT_EQ(keys[0].condition, 1U);
  }
  // A group that returns too few results: each of its trials is an error.
  TempDir short_dir("runner_groups_short");
  TrialLog short_log(short_dir.path / "trials.csv");
  RunOptions short_opts;
  short_opts.group_of = group_of;
  short_opts.run_group = [](const std::vector<TrialSpec>&) { return std::vector<TrialResult>(1); };
  const StudyRun short_run = run_trials(specs, alone, short_log, short_opts);
  for (const auto& r : short_run.records) {
    EXPECT_EQ(r.result.outcome, "error");
    EXPECT_EQ(r.result.message, "trial group returned 1 results for 2 trials");
  }
}

}  // namespace
}  // namespace wetsilo
