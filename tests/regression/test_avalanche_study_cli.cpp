// wetsilo study with avalanche trials end to end (docs/avalanches.md §7), on a
// 60-disk silo, 2 xi x 2 trials of 5 avalanches: the per-point statistics are
// those of the per-avalanche rows (the longest pause too, and the report's
// warning about it); 1 and 2 threads give the same files (the
// CPU and wall columns aside); a trial alone gives its rows; a study resumed
// after a partial run, and after a crash that lost a trial's avalanches,
// gives the same files as one run straight through.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "support/cli.hpp"

namespace {

namespace fs = std::filesystem;
using wetsilo::testing::fresh_dir;
using wetsilo::testing::read_text;
using wetsilo::testing::run_cli;
using wetsilo::testing::split;
using wetsilo::testing::write_text;

constexpr const char* kStudy = R"(seed = 11
[silo]
height = 0.1
width = 0.03
hopper_angle_deg = 60.0
[sample]
count = 60
radius_min = 0.001
[settle]
min_time = 0.05
max_time = 0.5
[jam]
quiet_time = 0.1
[avalanche]
count = 5
max_time = 2.0
kick_speed = 0.5
[study]
trials = 2
xi = [2.0, 2.5]
[[study.conditions]]
name = "dry"
set = { }
)";

/// A CSV without its columns named in `drop` (measurements of the run: CPU and wall seconds).
std::string without_columns(const std::string& csv, const std::vector<std::string>& drop) {
  const auto lines = split(csv, '\n');
  if (lines.empty()) return "";
  const auto header = split(lines[0], ',');
  std::string out;
  for (const auto& line : lines) {
    const auto f = split(line + ",", ',');  // keep a trailing empty field
    std::string row;
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (std::find(drop.begin(), drop.end(), header[i]) != drop.end()) continue;
      row += (row.empty() ? "" : ",") + (i < f.size() ? f[i] : std::string());
    }
    out += row + "\n";
  }
  return out;
}

/// The files of a study folder that must not depend on threads or resumes.
std::map<std::string, std::string> comparable_files(const fs::path& dir) {
  return {{"trials.csv", without_columns(read_text(dir / "trials.csv"), {"wall_s"})},
          {"trial_details.csv", read_text(dir / "trial_details.csv")},
          {"avalanches.csv", read_text(dir / "avalanches.csv")},
          {"avalanche_trials.csv", without_columns(read_text(dir / "avalanche_trials.csv"), {"cpu_s"})},
          {"avalanche_points.csv",
           without_columns(read_text(dir / "avalanche_points.csv"), {"cpu_s", "cpu_s_per_avalanche"})}};
}

fs::path write_study(const fs::path& dir) {
  write_text(dir / "aval-study.toml", kStudy);
  return dir / "aval-study.toml";
}

std::string study(const fs::path& cfg, const fs::path& out, const std::string& extra) {
  return "study " + cfg.string() + " --out " + out.string() + " --quiet " + extra;
}

TEST(AvalancheStudyCli, PointsAreThoseOfTheRowsWhateverTheThreads) {
  const auto dir = fresh_dir("aval_study_points");
  const fs::path cfg = write_study(dir);
  const auto one = run_cli(study(cfg, dir / "j1", "--jobs 1"));
  ASSERT_EQ(one.exit_code, 0) << one.output;
  for (const char* f : {"avalanches.png", "mean-avalanche.png", "report.md"})
    EXPECT_TRUE(fs::exists(dir / "j1" / f)) << f;

  // Recompute each point from avalanches.csv: every trial's first avalanche left out.
  using Point = std::pair<std::string, std::string>;  // condition, xi
  std::map<Point, std::vector<double>> sizes;
  std::map<Point, double> longest_pause;  // over every avalanche, each trial's first included
  std::map<std::tuple<std::string, std::string, std::string>, std::size_t> rows_per_trial;
  const auto rows = split(read_text(dir / "j1" / "avalanches.csv"), '\n');
  ASSERT_EQ(rows[0], "condition,xi,trial,index,size,size_kg,start_s,duration_s,time_to_clog_s,arch_size,arch_span_m,"
                     "unclog_attempts,longest_pause_s");
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto f = split(rows[i], ',');
    ASSERT_EQ(f.size(), 13U) << rows[i];
    ++rows_per_trial[{f[0], f[1], f[2]}];
    const double pause = std::stod(f[12]);
    EXPECT_GE(pause, 0.0) << rows[i];
    EXPECT_LE(pause, std::stod(f[7])) << rows[i];  // within the duration
    longest_pause[{f[0], f[1]}] = std::max(longest_pause[{f[0], f[1]}], pause);
    if (f[3] != "0") sizes[{f[0], f[1]}].push_back(std::stod(f[4]));
  }
  const auto trials = split(read_text(dir / "j1" / "avalanche_trials.csv"), '\n');
  ASSERT_EQ(trials.size(), 5U);  // header + 2 xi x 2 trials
  for (std::size_t i = 1; i < trials.size(); ++i) {
    const auto f = split(trials[i], ',');
    EXPECT_EQ(std::to_string(rows_per_trial[{f[0], f[1], f[2]}]), f[3]) << trials[i];
  }
  const auto points = split(read_text(dir / "j1" / "avalanche_points.csv"), '\n');
  ASSERT_EQ(points.size(), 3U);
  const auto columns = split(points[0], ',');
  ASSERT_GE(columns.size(), 2U);
  ASSERT_EQ(columns[columns.size() - 2], "longest_pause_s") << points[0];
  ASSERT_EQ(columns[columns.size() - 1], "quiet_time_s") << points[0];
  const std::string report = read_text(dir / "j1" / "report.md");
  EXPECT_NE(report.find("| longest pause (s) | quiet time (s) |"), std::string::npos) << report;
  bool near_quiet_time = false;
  std::size_t with_mean = 0;
  for (std::size_t i = 1; i < points.size(); ++i) {
    const auto f = split(points[i] + ",", ',');
    ASSERT_EQ(f.size(), columns.size()) << points[i];
    // The point's longest pause: the largest of its avalanches', each trial's first included.
    const Point point{f[0], f[1]};
    ASSERT_EQ(longest_pause.count(point), 1U) << points[i];
    ASSERT_FALSE(f[f.size() - 2].empty()) << points[i];
    EXPECT_EQ(std::stod(f[f.size() - 2]), longest_pause[point]) << points[i];
    EXPECT_EQ(f[f.size() - 1], "0.1") << points[i];  // jam.quiet_time
    near_quiet_time = near_quiet_time || longest_pause[point] > 0.5 * 0.1;
    const auto& s = sizes[{f[0], f[1]}];
    ASSERT_EQ(f[4], std::to_string(s.size())) << points[i];  // avalanches_used
    if (s.size() < 2) continue;
    ++with_mean;
    const double n = static_cast<double>(s.size());
    double mean = 0.0, ss = 0.0;
    for (double v : s) mean += v;
    mean /= n;
    for (double v : s) ss += (v - mean) * (v - mean);
    EXPECT_NEAR(std::stod(f[5]), mean, 1e-12 * mean) << points[i];
    EXPECT_NEAR(std::stod(f[6]), std::sqrt(ss / (n - 1.0) / n), 1e-12 * mean) << points[i];
    EXPECT_NEAR(std::stod(f[7]), 1.0 / mean, 1e-12 / mean) << points[i];
    EXPECT_NEAR(std::stod(f[8]), std::sqrt(ss / (n - 1.0) / n) / (mean * mean), 1e-12 / mean) << points[i];
    EXPECT_NEAR(std::stod(f[11]), 1.0 / mean, 1e-12 / mean) << points[i];  // the exponential's rate over s >= 0
  }
  EXPECT_GT(with_mean, 0U) << "no point has two avalanches: the test says nothing";
  EXPECT_EQ(report.find("the quiet time may split avalanches") != std::string::npos, near_quiet_time) << report;

  const auto two = run_cli(study(cfg, dir / "j2", "--jobs 2"));
  ASSERT_EQ(two.exit_code, 0) << two.output;
  EXPECT_EQ(comparable_files(dir / "j2"), comparable_files(dir / "j1"));

  // One trial alone: its avalanches.csv holds the study's rows of that trial.
  const auto alone = run_cli("run " + cfg.string() + " --trial dry/0/1 --out " + (dir / "alone").string() + " --quiet");
  ASSERT_EQ(alone.exit_code, 0) << alone.output;
  std::string expected =
      "index,size,size_kg,start_s,duration_s,time_to_clog_s,arch_size,arch_span_m,unclog_attempts,longest_pause_s\n";
  for (std::size_t i = 1; i < rows.size(); ++i)
    if (rows[i].rfind("dry,2,1,", 0) == 0) expected += rows[i].substr(8) + "\n";
  EXPECT_EQ(read_text(dir / "alone" / "avalanches.csv"), expected);
}

TEST(AvalancheStudyCli, ResumedStudyGivesTheFilesOfAWholeRun) {
  const auto dir = fresh_dir("aval_study_resume");
  const fs::path cfg = write_study(dir);
  const auto whole = run_cli(study(cfg, dir / "whole", "--jobs 2"));
  ASSERT_EQ(whole.exit_code, 0) << whole.output;

  // A partial run: the first trial of each xi.
  const fs::path out = dir / "resumed";
  const auto part = run_cli(study(cfg, out, "--jobs 2 --set study.trials=1"));
  ASSERT_EQ(part.exit_code, 0) << part.output;
  // Then a crash that lost the avalanches of trial dry/1/0 after its trials.csv
  // line: its trial row gone, its rows cut in the middle of one.
  std::string trials_text = read_text(out / "avalanche_trials.csv");
  const std::size_t at = trials_text.find("\ndry,2.5,0,");
  ASSERT_NE(at, std::string::npos) << trials_text;
  trials_text.resize(at + 1);
  write_text(out / "avalanche_trials.csv", trials_text);
  std::string rows = read_text(out / "avalanches.csv");
  const std::size_t r = rows.find("\ndry,2.5,0,1,");
  ASSERT_NE(r, std::string::npos) << rows;
  rows.resize(r + 12);
  write_text(out / "avalanches.csv", rows);

  const auto resumed = run_cli(study(cfg, out, "--jobs 2"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("(1 resumed, 3 run now"), std::string::npos) << resumed.output;
  EXPECT_EQ(comparable_files(out), comparable_files(dir / "whole"));
  // And a rerun of a finished study runs nothing and changes nothing.
  const auto again = run_cli(study(cfg, out, "--jobs 2"));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("(4 resumed, 0 run now"), std::string::npos) << again.output;
  EXPECT_EQ(comparable_files(out), comparable_files(dir / "whole"));
}

}  // namespace
