// Faults and restarts of `wetsilo run` through the binary: SIGTERM/SIGINT
// mid-run, a full disk, checkpoint + resume equal to the uninterrupted run
// bit for bit, and the same config + seed giving identical outputs.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "support/cli.hpp"
#include "support/silo_fixture.hpp"

extern char** environ;

namespace wetsilo {
namespace {

namespace fs = std::filesystem;
using testing::fresh_dir;
using testing::read_text;
using testing::run_cli;
using testing::write_text;

/// A short run (about a second of CPU): 60 disks, wide outlet.
std::string short_run(const fs::path& dir, const std::string& extra = "") {
  write_text(dir / "c.toml", testing::small_silo_toml(8.0, 5, extra));
  return (dir / "c.toml").string() + " --set sample.count=60 --set settle.min_time=0.05 --quiet";
}

const std::string kBridge =
    "[contact]\nmodel = \"bridge_linear\"\nmax_bridge_force = 0.002\nrupture_distance = 2.0e-5\n"
    "wetting_start = \"generation\"\n";
const std::string kMigration =
    "[contact]\nmodel = \"willett\"\nbridge_volume = 1e-12\nliquid_per_particle = 4e-13\n"
    "wetting_start = \"generation\"\n";
// Appended to the [sample] table: grown in place, the run stopped mid-growth.
const std::string kExpansion = "generation = \"expansion\"\nexpansion_time = 0.2\n";
const std::string kBond =
    "[contact]\nmodel = \"bond\"\nmax_bridge_force = 0.05\nwetting_start = \"discharge\"\n";

/// summary.json without its wall-clock fields.
nlohmann::json summary_without_clock(const fs::path& out) {
  auto j = nlohmann::json::parse(read_text(out / "summary.json"));
  j.erase("wall_time_s");
  j.erase("cost_by_phase");  // CPU seconds; a resumed run counts its own process only
  j.erase("particle_steps_per_s");
  return j;
}

std::uint64_t fnv(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

/// Files in `dir` whose name marks a temporary (half-written) file.
std::vector<std::string> temp_files(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp") != std::string::npos) out.push_back(e.path().filename().string());
  return out;
}

struct Spawned {
  pid_t pid = -1;
  fs::path log;
};

/// Starts `wetsilo ARGS...` in the background, output to `log`.
Spawned spawn_cli(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> all{WETSILO_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  Spawned s;
  s.log = log;
  if (posix_spawn(&s.pid, WETSILO_BINARY, &fa, nullptr, argv.data(), environ) != 0) s.pid = -1;
  posix_spawn_file_actions_destroy(&fa);
  return s;
}

int wait_exit(pid_t pid) {
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1000 + WTERMSIG(status);
}

/// A run that would last minutes (it settles for 100 simulated seconds),
/// signalled once it is under way.
void signal_mid_run(int sig, bool checkpoint, const std::string& name) {
  const auto dir = fresh_dir(name);
  write_text(dir / "c.toml", testing::small_silo_toml(8.0, 5));
  const fs::path out = dir / "out";
  std::vector<std::string> args{"run", (dir / "c.toml").string(), "--out", out.string(), "--set",
                                "sample.count=60", "--set", "settle.min_time=100", "--set", "settle.max_time=200"};
  if (checkpoint) args.insert(args.end(), {"--checkpoint-every", "1000"});
  const Spawned s = spawn_cli(args, dir / "log.txt");
  ASSERT_GT(s.pid, 0);
  // Wait until it is running (the resolved config is written first), then a little.
  for (int k = 0; k < 600 && !fs::exists(out / "config.resolved.toml"); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_EQ(::kill(s.pid, sig), 0);
  const int code = wait_exit(s.pid);
  const std::string log = read_text(s.log);
  EXPECT_EQ(code, 128 + sig) << log;
  const std::string signame = sig == SIGINT ? "SIGINT" : "SIGTERM";
  EXPECT_NE(log.find("stopped at t = "), std::string::npos) << log;
  EXPECT_NE(log.find("by " + signame), std::string::npos) << log;
  // What is there is complete; nothing looks finished.
  EXPECT_NE(read_text(out / "config.resolved.toml").find("[sample]"), std::string::npos);
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  EXPECT_FALSE(fs::exists(out / "timeseries.csv"));
  EXPECT_TRUE(temp_files(out).empty());
  EXPECT_EQ(fs::exists(out / "checkpoint.bin"), checkpoint);
  if (checkpoint) {
    EXPECT_NE(log.find("continue with: wetsilo run --resume " + out.string()), std::string::npos) << log;
  } else {
    EXPECT_NE(log.find("no results written"), std::string::npos) << log;
  }
}

TEST(CliHardening, SigtermMidRunStopsCleanlyWithoutResults) { signal_mid_run(SIGTERM, false, "sigterm"); }

TEST(CliHardening, SigintMidRunLeavesACheckpoint) { signal_mid_run(SIGINT, true, "sigint"); }

TEST(CliHardening, FullDiskEndsWithAMessageAndNoHalfResults) {
  const auto dir = fresh_dir("disk_full");
  const std::string args = short_run(dir) + " --out " + (dir / "out").string();
  // A file-size limit of 16 x 512 bytes: the resolved config fits, the
  // timeseries does not (writes fail with EFBIG, as with ENOSPC).
  const std::string cmd = "sh -c 'ulimit -f 16; exec " + std::string(WETSILO_BINARY) + " run " + args + "' 2>&1";
  std::string output;
  FILE* p = ::popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) output.append(buf, n);
  const int status = ::pclose(p);
  ASSERT_TRUE(WIFEXITED(status)) << output;
  EXPECT_EQ(WEXITSTATUS(status), 1) << output;
  EXPECT_NE(output.find("cannot write"), std::string::npos) << output;
  EXPECT_NE(output.find("timeseries.csv"), std::string::npos) << output;
  EXPECT_NE(output.find("no results written"), std::string::npos) << output;
  EXPECT_TRUE(fs::exists(dir / "out" / "config.resolved.toml"));
  EXPECT_FALSE(fs::exists(dir / "out" / "timeseries.csv"));
  EXPECT_FALSE(fs::exists(dir / "out" / "summary.json"));
  EXPECT_TRUE(temp_files(dir / "out").empty());
}

TEST(CliHardening, OutputFolderThatCannotBeCreated) {
  const auto dir = fresh_dir("cli_proc");
  const auto r = run_cli("run " + short_run(dir) + " --out /proc/wetsilo_cannot_be_here");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cannot create output folder /proc/wetsilo_cannot_be_here"), std::string::npos) << r.output;
}

TEST(CliHardening, SameConfigAndSeedGiveIdenticalOutputs) {
  const auto dir = fresh_dir("determinism");
  const std::string args = short_run(dir, kBridge);
  std::vector<std::uint64_t> sums;
  for (const char* name : {"a", "b"}) {
    const auto r = run_cli("run " + args + " --out " + (dir / name).string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    sums.push_back(fnv(read_text(dir / name / "timeseries.csv")));
    sums.push_back(fnv(summary_without_clock(dir / name).dump()));
    sums.push_back(fnv(read_text(dir / name / "config.resolved.toml")));
  }
  EXPECT_EQ(sums[0], sums[3]) << "timeseries.csv differs";
  EXPECT_EQ(sums[1], sums[4]) << "summary.json differs";
  EXPECT_EQ(sums[2], sums[5]) << "config.resolved.toml differs";
  // ... and a different seed gives a different run (the checksum can fail).
  const auto r = run_cli("run " + args + " --set seed=6 --out " + (dir / "c").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(fnv(read_text(dir / "c" / "timeseries.csv")), sums[0]);
}

/// Runs uninterrupted and in three pieces (stopped in filling or settling,
/// then in discharge, then resumed to the end); the outputs must be equal.
void expect_resume_equals_uninterrupted(const std::string& name, const std::string& extra) {
  const auto dir = fresh_dir(name);
  const std::string args = short_run(dir, extra);
  const fs::path whole = dir / "whole", pieces = dir / "pieces";
  auto r = run_cli("run " + args + " --out " + whole.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto whole_summary = summary_without_clock(whole);
  // Stop once before the gate opens, once during the discharge.
  const double gate = whole_summary["gate_open_time_s"].get<double>();
  const double t1 = 0.5 * gate, t2 = gate + 0.4 * whole_summary["discharge_time_s"].get<double>();
  ASSERT_GT(t2, gate + 0.01);
  if (extra == kBridge) {
    EXPECT_GT(whole_summary["bridges"]["formed"].get<int>(), 0);
  }
  if (extra == kMigration) {
    EXPECT_GT(whole_summary["bridges"]["formed"].get<int>(), 0);
    EXPECT_GT(whole_summary["bridges"]["ruptured"].get<int>(), 0);  // liquid went back to the films
  }
  if (extra == kExpansion) {
    EXPECT_GT(whole_summary["fill_end_time_s"].get<double>(), t1);  // the first stop falls in the growth
  }
  if (extra == kBond) {
    EXPECT_GT(whole_summary["bonds"]["intact_at_end"].get<int>() + whole_summary["bonds"]["broken"].get<int>(), 0);
  }

  r = run_cli("run " + args + " --out " + pieces.string() + " --checkpoint-every 0.05 --stop-at " + std::to_string(t1));
  ASSERT_EQ(r.exit_code, 128 + SIGTERM) << r.output;
  EXPECT_NE(r.output.find("continue with: wetsilo run --resume"), std::string::npos) << r.output;
  ASSERT_TRUE(fs::exists(pieces / "checkpoint.bin"));
  EXPECT_FALSE(fs::exists(pieces / "summary.json"));
  r = run_cli("run --resume " + pieces.string() + " --quiet --stop-at " + std::to_string(t2));
  ASSERT_EQ(r.exit_code, 128 + SIGTERM) << r.output;
  r = run_cli("run --resume " + pieces.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(pieces / "checkpoint.bin"));  // a finished run needs none

  EXPECT_TRUE(read_text(whole / "timeseries.csv") == read_text(pieces / "timeseries.csv")) << "timeseries.csv differs";
  EXPECT_EQ(summary_without_clock(pieces), whole_summary);
  // The rate is the finishing process's: its particle-steps over its wall
  // time. The last piece ran only from t2 on, so it did fewer than all.
  const auto rate_times_wall = [](const fs::path& out) {
    const auto j = nlohmann::json::parse(read_text(out / "summary.json"));
    return j["particle_steps_per_s"].get<double>() * j["wall_time_s"].get<double>() /
           j["particle_steps"].get<double>();
  };
  EXPECT_NEAR(rate_times_wall(whole), 1.0, 1e-9);
  EXPECT_LT(rate_times_wall(pieces), 0.9);
  EXPECT_GT(rate_times_wall(pieces), 0.0);
}

TEST(CliHardening, ResumeEqualsUninterruptedDry) { expect_resume_equals_uninterrupted("resume_dry", ""); }

TEST(CliHardening, ResumeEqualsUninterruptedLinearBridge) {
  expect_resume_equals_uninterrupted("resume_bridge", kBridge);
}

TEST(CliHardening, ResumeEqualsUninterruptedLiquidMigration) {
  expect_resume_equals_uninterrupted("resume_migration", kMigration);
}

TEST(CliHardening, ResumeEqualsUninterruptedExpansion) {
  expect_resume_equals_uninterrupted("resume_expansion", kExpansion);
}

TEST(CliHardening, ResumeEqualsUninterruptedBond) { expect_resume_equals_uninterrupted("resume_bond", kBond); }

TEST(CliHardening, ResumeRejectsADamagedOrMissingCheckpoint) {
  const auto dir = fresh_dir("resume_bad");
  const fs::path out = dir / "out";
  auto r = run_cli("run " + short_run(dir) + " --out " + out.string() + " --checkpoint-every 0.05 --stop-at 0.1");
  ASSERT_EQ(r.exit_code, 128 + SIGTERM) << r.output;
  const std::string good = read_text(out / "checkpoint.bin");
  ASSERT_GT(good.size(), 1000u);
  std::string flipped = good;
  flipped[good.size() / 2] = static_cast<char>(flipped[good.size() / 2] ^ 0x10);
  write_text(out / "checkpoint.bin", flipped);
  r = run_cli("run --resume " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cannot be used: damaged or truncated"), std::string::npos) << r.output;
  write_text(out / "checkpoint.bin", good.substr(0, good.size() - 100));
  r = run_cli("run --resume " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cannot be used"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  r = run_cli("run --resume " + (dir / "nothing").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("no checkpoint"), std::string::npos) << r.output;
  r = run_cli("run " + (dir / "c.toml").string() + " --resume " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  // The config is kept in the checkpoint: editing the file afterwards changes nothing.
  write_text(out / "checkpoint.bin", good);
  write_text(dir / "c.toml", "this is no longer a config");
  r = run_cli("run --resume " + out.string() + " --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(out / "summary.json"));
}

}  // namespace
}  // namespace wetsilo
