// wetsilo study end to end (docs/physics.md §6): the same trials.csv whatever the job
// count or the number of MPI ranks, a killed study resumed with every trial
// exactly once and as an uninterrupted run has it, a trial re-run alone with
// `wetsilo run --trial` giving its row, the report's outputs, and the
// command's refusals. Tiny silos (40 disks, 2 trials per point) keep it to
// seconds.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/cli.hpp"

namespace {

namespace fs = std::filesystem;
using wetsilo::testing::fresh_dir;
using wetsilo::testing::read_text;
using wetsilo::testing::run_cli;
using wetsilo::testing::split;
using wetsilo::testing::write_text;

// 3 conditions x 2 xi x 2 trials = 12 trials: narrow outlets jam, wide ones
// empty, and 1 N bridges jam even the wide one, so both outcomes appear and
// the report has a mono/poly and a dry/wet pair.
constexpr const char* kStudy = R"(seed = 7
[sample]
count = 40
radius_min = 0.001
[settle]
min_time = 0.05
max_time = 0.5
[discharge]
max_time = 3.0
[jam]
quiet_time = 0.2
[study]
trials = 2
xi = [2.0, 4.0]
[[study.conditions]]
name = "mono-dry"
set = { "contact.model" = "dry" }
[[study.conditions]]
name = "poly-dry"
set = { sample = { radius_min = 0.0008, radius_max = 0.00125 } }
[[study.conditions]]
name = "poly-wet-1N"
set = { sample = { radius_min = 0.0008, radius_max = 0.00125 }, contact = { model = "bridge_linear", max_bridge_force = 1.0, rupture_distance = 2.0e-5 } }
)";
constexpr std::size_t kTrials = 12;

/// trials.csv without its last column (wall_s, a measurement of this run).
std::string without_wall_time(const std::string& csv) {
  std::string out;
  for (const auto& line : split(csv, '\n')) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

using Key = std::tuple<std::string, std::string, std::string>;  // condition, xi, trial

/// Data rows of trials.csv by key, wall_s dropped; counts each key's rows.
std::map<Key, std::string> rows_by_key(const std::string& csv, std::map<Key, int>* count = nullptr) {
  std::map<Key, std::string> rows;
  const auto lines = split(csv, '\n');
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = split(lines[i], ',');
    if (f.size() < 3) continue;
    const Key k{f[0], f[1], f[2]};
    rows[k] = lines[i].substr(0, lines[i].rfind(','));
    if (count) ++(*count)[k];
  }
  return rows;
}

std::size_t data_lines(const fs::path& csv) {
  const std::string text = read_text(csv);
  std::size_t n = 0;
  for (char c : text) n += c == '\n';
  return n > 0 ? n - 1 : 0;
}

fs::path write_study(const fs::path& dir) {
  const fs::path cfg = dir / "tiny-study.toml";
  write_text(cfg, kStudy);
  return cfg;
}

std::string study(const fs::path& cfg, const fs::path& out, const std::string& extra) {
  return "study " + cfg.string() + " --out " + out.string() + " --quiet " + extra;
}

#ifdef WETSILO_MPIEXEC
// The study under mpirun with `ranks` ranks (rank 0 dispatches and writes,
// the others run trials). Open MPI's own plugins leak at exit: under ASan,
// leak checking is off for the ranks (ASan and UBSan still check everything
// else), as for the study_mpi_matches_threads ctest.
std::string mpi_study(const fs::path& cfg, const fs::path& out, const std::string& extra, int ranks) {
  return "ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 " + std::string(WETSILO_MPIEXEC) +
         " --allow-run-as-root --oversubscribe -np " + std::to_string(ranks) + " " + WETSILO_BINARY + " " +
         study(cfg, out, extra) + " 2>&1";
}
#endif

TEST(StudyCli, SameTrialsWithOneOrTwoThreadsAndOverMpi) {
  const auto dir = fresh_dir("study_jobs");
  const fs::path cfg = write_study(dir);
  const auto serial = run_cli(study(cfg, dir / "j1", "--jobs 1"));
  ASSERT_EQ(serial.exit_code, 0) << serial.output;
  const std::string reference = read_text(dir / "j1" / "trials.csv");
  std::map<Key, int> count;
  const auto rows = rows_by_key(reference, &count);
  ASSERT_EQ(rows.size(), kTrials) << reference;
  std::size_t jammed = 0, discharged = 0;
  for (const auto& [k, row] : rows) {
    EXPECT_EQ(count[k], 1) << row;
    jammed += row.find(",jammed,") != std::string::npos;
    discharged += row.find(",discharged,") != std::string::npos;
  }
  EXPECT_GT(jammed, 0U) << reference;  // both outcomes, or the comparison below tells little
  EXPECT_GT(discharged, 0U) << reference;

  const auto threads = run_cli(study(cfg, dir / "j2", "--jobs 2"));
  ASSERT_EQ(threads.exit_code, 0) << threads.output;
  EXPECT_EQ(without_wall_time(read_text(dir / "j2" / "trials.csv")), without_wall_time(reference));
  EXPECT_EQ(read_text(dir / "j2" / "jamming.csv"), read_text(dir / "j1" / "jamming.csv"));
  EXPECT_EQ(read_text(dir / "j2" / "trial_details.csv"), read_text(dir / "j1" / "trial_details.csv"));

#ifdef WETSILO_MPIEXEC
  // 2 ranks: rank 0 dispatches and writes trials.csv, rank 1 runs the trials.
  const std::string mpi_cmd = mpi_study(cfg, dir / "mpi", "", 2);
  const int status = std::system(mpi_cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << mpi_cmd;
  EXPECT_EQ(without_wall_time(read_text(dir / "mpi" / "trials.csv")), without_wall_time(reference));
  EXPECT_EQ(read_text(dir / "mpi" / "jamming.csv"), read_text(dir / "j1" / "jamming.csv"));
  EXPECT_EQ(read_text(dir / "mpi" / "trial_details.csv"), read_text(dir / "j1" / "trial_details.csv"));
#else
  GTEST_SKIP() << "built without MPI: the mpirun comparison did not run";
#endif
}

TEST(StudyCli, TrialRunAloneReproducesItsRow) {
  const auto dir = fresh_dir("study_rerun");
  const fs::path cfg = write_study(dir);
  const auto r = run_cli(study(cfg, dir / "s", "--jobs 2"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto rows = rows_by_key(read_text(dir / "s" / "trials.csv"));
  // The first jam and the first full discharge of the study.
  std::vector<Key> picked;
  for (const char* outcome : {",jammed,", ",discharged,"})
    for (const auto& [k, row] : rows)
      if (row.find(outcome) != std::string::npos) {
        picked.push_back(k);
        break;
      }
  ASSERT_EQ(picked.size(), 2U) << "the study needs a jam and a discharge";
  for (const auto& key : picked) {
    const auto& [cond, xi, trial] = key;
    const std::string ref = cond + "/" + (xi == "2" ? "0" : "1") + "/" + trial;  // CONDITION/XI_INDEX/TRIAL
    const fs::path out = dir / ("alone-" + cond + "-" + xi + "-" + trial);
    const auto alone = run_cli("run " + cfg.string() + " --trial " + ref + " --out " + out.string() + " --quiet");
    ASSERT_EQ(alone.exit_code, 0) << alone.output;
    const auto j = nlohmann::json::parse(read_text(out / "summary.json"));
    const auto f = split(rows.at(key), ',');  // condition,xi,trial,seed,outcome,discharged,time_s,arch_size
    ASSERT_EQ(f.size(), 8U) << rows.at(key);
    EXPECT_EQ(std::to_string(j.at("seed").get<std::uint64_t>()), f[3]) << ref;
    EXPECT_EQ(j.at("outcome").get<std::string>(), f[4]) << ref;
    EXPECT_EQ(std::to_string(j.at("particles_discharged").get<std::size_t>()), f[5]) << ref;
    EXPECT_EQ(j.at("discharge_time_s").get<double>(), std::stod(f[6])) << ref;  // bit-identical run
    EXPECT_EQ(std::to_string(j.at("arch_size").get<std::size_t>()), f[7]) << ref;
  }
}

// study.samples = "paired": poly-wet-1N discharges poly-dry's sample at each
// xi and trial (its seed, its settled pile), mono-dry its own; the dry
// conditions' trials are their fresh ones; the same trials.csv with one or
// two threads and over MPI (a unit of two trials to a rank); a wet trial
// re-run alone with `wetsilo run --trial` gives its row.
TEST(StudyCli, PairedSamplesShareTheSampleAndRerunAlone) {
  const auto dir = fresh_dir("study_paired");
  const fs::path cfg = write_study(dir);
  const std::string paired = "--set study.samples=paired ";
  const auto fresh = run_cli(study(cfg, dir / "fresh", "--jobs 1"));
  ASSERT_EQ(fresh.exit_code, 0) << fresh.output;
  const auto one = run_cli(study(cfg, dir / "p1", paired + "--jobs 1"));
  ASSERT_EQ(one.exit_code, 0) << one.output;
  const std::string reference = read_text(dir / "p1" / "trials.csv");
  const auto rows = rows_by_key(reference);
  ASSERT_EQ(rows.size(), kTrials) << reference;
  const auto fresh_rows = rows_by_key(read_text(dir / "fresh" / "trials.csv"));
  const auto details = rows_by_key(read_text(dir / "p1" / "trial_details.csv"));
  std::size_t wet_differs = 0;
  for (const auto& [k, row] : rows) {
    const auto& [cond, xi, trial] = k;
    if (cond != "poly-wet-1N") {
      EXPECT_EQ(row, fresh_rows.at(k)) << "a dry condition's trial is its fresh one";
      continue;
    }
    const Key dry{"poly-dry", xi, trial};
    const auto f = split(row, ','), d = split(rows.at(dry), ',');
    EXPECT_EQ(f[3], d[3]) << "the wet trial has the dry one's seed: " << row;
    EXPECT_NE(f[3], split(fresh_rows.at(k), ',')[3]) << row;
    // The same settled sample: mean radius, outlet, settled, fill height,
    // porosity and the bottom probe's peaks before the gate opens.
    const auto wd = split(details.at(k), ','), dd = split(details.at(dry), ',');
    ASSERT_EQ(wd.size(), 10U);  // rows_by_key drops the last column (p1_peak_discharge_pa)
    for (std::size_t c = 3; c < 10; ++c) EXPECT_EQ(wd[c], dd[c]) << "column " << c << " of " << details.at(k);
    wet_differs += f[4] != d[4] || f[6] != d[6];
  }
  EXPECT_GT(wet_differs, 0U) << "the 1 N bridges change some discharge";

  const auto two = run_cli(study(cfg, dir / "p2", paired + "--jobs 2"));
  ASSERT_EQ(two.exit_code, 0) << two.output;
  EXPECT_EQ(without_wall_time(read_text(dir / "p2" / "trials.csv")), without_wall_time(reference));
  EXPECT_EQ(read_text(dir / "p2" / "trial_details.csv"), read_text(dir / "p1" / "trial_details.csv"));
#ifdef WETSILO_MPIEXEC
  const std::string mpi_cmd = mpi_study(cfg, dir / "mpi", paired, 3);
  const int status = std::system(mpi_cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << mpi_cmd;
  EXPECT_EQ(without_wall_time(read_text(dir / "mpi" / "trials.csv")), without_wall_time(reference));
  EXPECT_EQ(read_text(dir / "mpi" / "trial_details.csv"), read_text(dir / "p1" / "trial_details.csv"));
#endif

  for (const char* ref : {"poly-wet-1N/1/0", "poly-wet-1N/0/1"}) {
    const fs::path out = dir / "alone";
    const auto alone = run_cli("run " + cfg.string() + " " + paired + "--trial " + ref + " --out " + out.string() +
                               " --quiet --set output.plots=false --set output.frames=false");
    ASSERT_EQ(alone.exit_code, 0) << alone.output;
    const auto j = nlohmann::json::parse(read_text(out / "summary.json"));
    const std::string r(ref);
    const Key k{"poly-wet-1N", r[12] == '1' ? "4" : "2", std::string(1, r.back())};
    const auto f = split(rows.at(k), ',');
    EXPECT_EQ(std::to_string(j.at("seed").get<std::uint64_t>()), f[3]) << ref;
    EXPECT_EQ(j.at("outcome").get<std::string>(), f[4]) << ref;
    EXPECT_EQ(std::to_string(j.at("particles_discharged").get<std::size_t>()), f[5]) << ref;
    EXPECT_EQ(j.at("discharge_time_s").get<double>(), std::stod(f[6])) << ref;
  }
}

// Shared discharges (study.share_discharges, docs/studies.md §3b): with
// bonds so weak that they break in the first steps, a paired bond trial
// reaches the dry trial's state and takes its discharge from there; the
// study's files are those of the study that runs every trial to its end,
// bit for bit, and shared_discharges.csv names the trials that shared (the
// same over MPI, whose ranks carry it back).
TEST(StudyCli, ABondTrialSharesTheDryDischargeWithTheSameResults) {
  const auto dir = fresh_dir("study_shared");
  const fs::path cfg = dir / "bond-study.toml";
  std::string text = kStudy;
  text = text.substr(0, text.find("[[study.conditions]]")) +
         "samples = \"paired\"\n[[study.conditions]]\nname = \"mono-dry\"\nset = { }\n"
         "[[study.conditions]]\nname = \"mono-bond\"\n"
         "set = { contact = { model = \"bond\", max_bridge_force = 1.0e-7 } }\n";
  write_text(cfg, text);
  const auto shared = run_cli(study(cfg, dir / "shared", "--jobs 1"));
  ASSERT_EQ(shared.exit_code, 0) << shared.output;
  const auto apart = run_cli(study(cfg, dir / "apart", "--jobs 1 --set study.share_discharges=false"));
  ASSERT_EQ(apart.exit_code, 0) << apart.output;
  EXPECT_EQ(without_wall_time(read_text(dir / "shared" / "trials.csv")),
            without_wall_time(read_text(dir / "apart" / "trials.csv")));
  EXPECT_EQ(read_text(dir / "shared" / "trial_details.csv"), read_text(dir / "apart" / "trial_details.csv"));
  EXPECT_EQ(read_text(dir / "shared" / "jamming.csv"), read_text(dir / "apart" / "jamming.csv"));
  EXPECT_FALSE(fs::exists(dir / "apart" / "shared_discharges.csv"));
  const std::string log = read_text(dir / "shared" / "shared_discharges.csv");
  const auto lines = split(log, '\n');
  ASSERT_GE(lines.size(), 2U) << log;
  EXPECT_EQ(lines[0], "condition,xi,trial,same_as,from_s");
  std::size_t rows = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    const auto f = split(lines[i], ',');
    ASSERT_EQ(f.size(), 5U) << lines[i];
    EXPECT_EQ(f[0], "mono-bond") << lines[i];
    EXPECT_EQ(f[3], "mono-dry") << lines[i];
    EXPECT_GT(std::stod(f[4]), 0.0) << lines[i];
    EXPECT_LT(std::stod(f[4]), 0.05) << lines[i];  // within the first rows (2 ms each)
    ++rows;
  }
  EXPECT_GE(rows, 2U) << log;  // of the 4 bond trials
  EXPECT_NE(read_text(dir / "shared" / "report.md")
                .find(fmt::format("- paired samples with shared discharges: {} of the 8 trials took the discharge", rows)),
            std::string::npos);
  EXPECT_EQ(read_text(dir / "apart" / "report.md").find("shared discharges"), std::string::npos);
#ifdef WETSILO_MPIEXEC
  const std::string mpi_cmd = mpi_study(cfg, dir / "mpi", "", 3);
  const int status = std::system(mpi_cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << mpi_cmd;
  EXPECT_EQ(without_wall_time(read_text(dir / "mpi" / "trials.csv")),
            without_wall_time(read_text(dir / "shared" / "trials.csv")));
  EXPECT_EQ(read_text(dir / "mpi" / "shared_discharges.csv"), log);
#endif
}

// `wetsilo run --trial` takes the picture keys of [output] (a study draws
// none): a rerun of one trial with its plots and frames off draws neither
// and gives the same run; a bad picture value stops it.
TEST(StudyCli, ATrialRunAloneDrawsThePicturesItIsAskedFor) {
  const auto dir = fresh_dir("study_trial_pictures");
  const fs::path cfg = write_study(dir);
  const std::string trial = "run " + cfg.string() + " --trial mono-dry/1/0 --quiet --out ";
  const auto drawn = run_cli(trial + (dir / "drawn").string());
  ASSERT_EQ(drawn.exit_code, 0) << drawn.output;
  EXPECT_TRUE(fs::is_directory(dir / "drawn" / "plots"));
  EXPECT_TRUE(fs::is_directory(dir / "drawn" / "frames"));
  const auto bare = run_cli(trial + (dir / "bare").string() + " --set output.plots=false --set output.frames=false");
  ASSERT_EQ(bare.exit_code, 0) << bare.output;
  EXPECT_FALSE(fs::exists(dir / "bare" / "plots"));
  EXPECT_FALSE(fs::exists(dir / "bare" / "frames"));
  EXPECT_EQ(read_text(dir / "bare" / "timeseries.csv"), read_text(dir / "drawn" / "timeseries.csv"));
  const auto bad = run_cli(trial + (dir / "bad").string() + " --set output.snapshot_format=\"gif\"");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("output.snapshot_format"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "bad" / "summary.json"));
}

TEST(StudyCli, KilledStudyResumesWithEveryTrialOnce) {
  const auto dir = fresh_dir("study_kill");
  const fs::path cfg = write_study(dir);
  const auto whole = run_cli(study(cfg, dir / "whole", "--jobs 2"));
  ASSERT_EQ(whole.exit_code, 0) << whole.output;
  const auto reference = rows_by_key(read_text(dir / "whole" / "trials.csv"));
  ASSERT_EQ(reference.size(), kTrials);

  // Start the study, SIGKILL it once 3 trials are in trials.csv.
  const fs::path out = dir / "killed";
  const fs::path log = out / "trials.csv";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    const std::string c = cfg.string(), o = out.string();
    ::execl(WETSILO_BINARY, WETSILO_BINARY, "study", c.c_str(), "--out", o.c_str(), "--jobs", "1", "--quiet",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!(fs::exists(log) && data_lines(log) >= 3) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the study ended before it was killed";
  const std::size_t before = data_lines(log);
  ASSERT_GE(before, 3U);
  ASSERT_LT(before, kTrials) << "killed too late to test a resume";

  // And a half-written last line, as a crash in the middle of a write leaves.
  std::string text = read_text(log);
  text.resize(text.rfind('\n') + 1);  // (a torn line the kill left, if any)
  const std::size_t last = text.rfind('\n', text.size() - 2);
  text.resize(last + 1 + (text.size() - last - 1) / 2);
  write_text(log, text);

  const auto resumed = run_cli(study(cfg, out, "--jobs 2"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("dropped"), std::string::npos) << resumed.output;
  const std::string resumed_count = fmt::format("({} resumed", before - 1);
  EXPECT_NE(resumed.output.find(resumed_count), std::string::npos) << resumed.output;
  std::map<Key, int> count;
  const auto rows = rows_by_key(read_text(log), &count);
  EXPECT_EQ(rows, reference);
  for (const auto& [k, n] : count) EXPECT_EQ(n, 1) << std::get<0>(k) << "/" << std::get<1>(k) << "/" << std::get<2>(k);
}

TEST(StudyCli, ReportStatesEachClaimAndDrawsBothPlots) {
  const auto dir = fresh_dir("study_report");
  const fs::path cfg = write_study(dir);
  const auto r = run_cli(study(cfg, dir / "s", "--jobs 2"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"trials.csv", "trial_details.csv", "jamming.csv", "jamming.png", "jamming-bridge_linear.png",
                        "report.md"})
    EXPECT_TRUE(fs::exists(dir / "s" / f)) << f;
  const std::string jamming = read_text(dir / "s" / "jamming.csv");
  EXPECT_EQ(jamming.substr(0, jamming.find('\n')),
            "condition,xi,n_trials,n_jammed,p_jam,wilson_lo,wilson_hi,n_timeout,n_error");
  const std::string md = read_text(dir / "s" / "report.md");
  // Each claim is stated with a verdict; the pairs are found from the resolved
  // configs (mono-dry sets contact.model = "dry", poly-dry leaves the default).
  for (const char* claim : {"### (a)", "### (b)", "### (c)", "### (d)"}) {
    const auto at = md.find(claim);
    ASSERT_NE(at, std::string::npos) << claim << "\n" << md;
    const auto next = md.find("\n### ", at + 4);
    const std::string section = md.substr(at, next == std::string::npos ? std::string::npos : next - at);
    EXPECT_TRUE(section.find("**supported**") != std::string::npos || section.find("**not shown**") != std::string::npos ||
                section.find("**contradicted**") != std::string::npos ||
                section.find("**not supported**") != std::string::npos)
        << section;
  }
  EXPECT_NE(md.find("- poly-dry vs mono-dry:"), std::string::npos) << md;
  EXPECT_NE(md.find("- poly-wet-1N (bridge_linear, F_cmax = 1 N) jams more than poly-dry"), std::string::npos) << md;
  EXPECT_NE(md.find("| poly-wet-1N | 4 | "), std::string::npos) << md;  // a row of the jamming table
  EXPECT_NE(md.find("wetsilo run " + cfg.string() + " --trial"), std::string::npos) << md;
  // (a) is read in the light of how the samples were made (here: the default fall).
  EXPECT_NE(md.find("(filling and settling: the claim as worded; our samples are dropped from a loose random "
                    "placement, so filling includes the impacts of a falling sample"),
            std::string::npos)
      << md;
}

TEST(StudyCli, RefusesBadStudiesAndAForeignOutputFolder) {
  const auto dir = fresh_dir("study_errors");
  const fs::path cfg = write_study(dir);
  // A bad key in a condition names the condition and the key; nothing runs.
  const auto bad = run_cli(study(cfg, dir / "bad", "--set study.conditions=1"));
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("study.conditions"), std::string::npos) << bad.output;
  write_text(dir / "typo.toml", std::string(kStudy) + "[[study.conditions]]\nname = \"x\"\nset = { \"sample.cuont\" = 3 }\n");
  const auto typo = run_cli(study(dir / "typo.toml", dir / "typo", ""));
  EXPECT_EQ(typo.exit_code, 2) << typo.output;
  EXPECT_NE(typo.output.find("cuont"), std::string::npos) << typo.output;
  EXPECT_NE(typo.output.find("\"x\""), std::string::npos) << typo.output;
  EXPECT_FALSE(fs::exists(dir / "typo" / "trials.csv"));
  const auto xi_outlet = run_cli(study(cfg, dir / "w", "--set study.trials=0"));
  EXPECT_EQ(xi_outlet.exit_code, 2) << xi_outlet.output;
  EXPECT_NE(xi_outlet.output.find("study.trials"), std::string::npos) << xi_outlet.output;

  // --trial outside the study.
  const auto no_cond = run_cli("run " + cfg.string() + " --trial wet/0/0 --quiet");
  EXPECT_EQ(no_cond.exit_code, 2) << no_cond.output;
  EXPECT_NE(no_cond.output.find("mono-dry, poly-dry, poly-wet-1N"), std::string::npos) << no_cond.output;
  const auto no_trial = run_cli("run " + cfg.string() + " --trial mono-dry/0/2 --quiet");
  EXPECT_EQ(no_trial.exit_code, 2) << no_trial.output;
  EXPECT_NE(no_trial.output.find("study.trials = 2"), std::string::npos) << no_trial.output;

  // A folder holding the trials of another study is not mixed into.
  fs::create_directories(dir / "other");
  write_text(dir / "other" / "study-key.toml", "# another study\n");
  write_text(dir / "other" / "trials.csv", "condition,xi,trial,seed,outcome,particles_discharged,time_s,arch_size,wall_s\n");
  const auto foreign = run_cli(study(cfg, dir / "other", ""));
  EXPECT_EQ(foreign.exit_code, 1) << foreign.output;
  EXPECT_NE(foreign.output.find("another base config or other conditions"), std::string::npos) << foreign.output;
  EXPECT_EQ(read_text(dir / "other" / "study-key.toml"), "# another study\n");
}

// --reuse-from: a study sharing a condition (same name, same overrides) and the
// base config with another folder takes that condition's trials from it; they
// are the trials it would have run itself.
TEST(StudyCli, ReusesTheSharedConditionsTrialsOfAnotherFolder) {
  const auto dir = fresh_dir("study_reuse");
  const std::string base(kStudy, std::string_view(kStudy).find("[[study.conditions]]"));
  const std::string poly = "[[study.conditions]]\nname = \"poly-dry\"\n"
                           "set = { sample = { radius_min = 0.0008, radius_max = 0.00125 } }\n";
  // mono-dry by name, but with other overrides: not the same trials.
  const std::string other_mono = "[[study.conditions]]\nname = \"mono-dry\"\n"
                                 "set = { \"contact.model\" = \"dry\", \"contact.friction\" = 0.4 }\n";
  write_text(dir / "b.toml", base + other_mono + poly);
  const fs::path a_cfg = write_study(dir);
  const auto a = run_cli(study(a_cfg, dir / "a", "--jobs 2"));
  ASSERT_EQ(a.exit_code, 0) << a.output;

  const auto reused = run_cli("study " + (dir / "b.toml").string() + " --out " + (dir / "b").string() +
                              " --jobs 2 --reuse-from " + (dir / "a").string());
  ASSERT_EQ(reused.exit_code, 0) << reused.output;
  EXPECT_NE(reused.output.find("reused 4 trials of poly-dry from " + (dir / "a").string() +
                               " (0 of them were here already)"),
            std::string::npos)
      << reused.output;
  const auto a_rows = rows_by_key(read_text(dir / "a" / "trials.csv"));
  const auto b_rows = rows_by_key(read_text(dir / "b" / "trials.csv"));
  std::size_t poly_rows = 0;
  for (const auto& [k, row] : b_rows) {
    if (std::get<0>(k) != "poly-dry") continue;
    ++poly_rows;
    ASSERT_EQ(a_rows.count(k), 1U) << row;
    EXPECT_EQ(row, a_rows.at(k));
  }
  EXPECT_EQ(poly_rows, 4U);
  // The copied rows are what this study computes for them.
  const auto fresh = run_cli(study(dir / "b.toml", dir / "b-fresh", "--jobs 2"));
  ASSERT_EQ(fresh.exit_code, 0) << fresh.output;
  EXPECT_EQ(without_wall_time(read_text(dir / "b-fresh" / "trials.csv")),
            without_wall_time(read_text(dir / "b" / "trials.csv")));
  EXPECT_EQ(read_text(dir / "b-fresh" / "trial_details.csv"), read_text(dir / "b" / "trial_details.csv"));
  // Again: nothing new to copy.
  const auto again = run_cli("study " + (dir / "b.toml").string() + " --out " + (dir / "b").string() +
                             " --jobs 2 --reuse-from " + (dir / "a").string());
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("reused 4 trials of poly-dry from " + (dir / "a").string() +
                              " (4 of them were here already)"),
            std::string::npos)
      << again.output;

  // Another base config (the seed) is refused, and so is a folder without a study.
  write_text(dir / "c.toml", "seed = 8\n" + base.substr(base.find('\n') + 1) + poly);
  const auto other_base = run_cli(study(dir / "c.toml", dir / "c", "--reuse-from " + (dir / "a").string()));
  EXPECT_EQ(other_base.exit_code, 1) << other_base.output;
  EXPECT_NE(other_base.output.find("wetsilo study: --reuse-from " + (dir / "a").string() +
                                   ": its base config differs from this study's (compare " +
                                   (dir / "a" / "study-key.toml").string() +
                                   " with this study's): only the trials of a study with the same base config and "
                                   "seed can be reused"),
            std::string::npos)
      << other_base.output;
  const auto no_study = run_cli(study(dir / "b.toml", dir / "d", "--reuse-from " + dir.string()));
  EXPECT_EQ(no_study.exit_code, 1) << no_study.output;
  EXPECT_NE(no_study.output.find("wetsilo study: --reuse-from " + dir.string() +
                                 ": no study-key.toml there (not the output folder of a wetsilo study)"),
            std::string::npos)
      << no_study.output;
}

}  // namespace
