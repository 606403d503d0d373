// `wetsilo run` end to end through the binary: outputs, exit codes, messages.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/cli.hpp"
#include "support/silo_fixture.hpp"

namespace wetsilo {
namespace {

using testing::fresh_dir;
using testing::read_text;
using testing::run_cli;
using testing::write_text;

TEST(CliRun, WritesResolvedConfigTimeseriesAndSummary) {
  const auto dir = fresh_dir("cli_ok");
  write_text(dir / "c.toml", testing::small_silo_toml(8.0, 4));
  const auto r = run_cli("run " + (dir / "c.toml").string() + " --out " + (dir / "out").string() +
                         " --set sample.count=120 --set seed=9 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("outcome: discharged"), std::string::npos) << r.output;

  const std::string resolved = read_text(dir / "out" / "config.resolved.toml");
  EXPECT_NE(resolved.find("seed = 9"), std::string::npos);
  EXPECT_NE(resolved.find("count = 120"), std::string::npos);
  EXPECT_NE(resolved.find("friction = 0.5"), std::string::npos);  // a default, recorded

  const std::string ts = read_text(dir / "out" / "timeseries.csv");
  EXPECT_EQ(ts.rfind("time_s,phase,particles_in_silo,discharged_mass_kg,kinetic_energy_j,p1_pa,p2_pa,p3_pa,p4_pa,"
                     "p5_pa,p6_pa,p7_pa,p8_pa,p9_pa,p10_pa,",
                     0),
            0u);
  EXPECT_NE(ts.find(",filling,"), std::string::npos);
  EXPECT_NE(ts.find(",settling,"), std::string::npos);
  EXPECT_NE(ts.find(",discharge,"), std::string::npos);

  const auto j = nlohmann::json::parse(read_text(dir / "out" / "summary.json"));
  EXPECT_EQ(j["outcome"], "discharged");
  EXPECT_EQ(j["particles"], 120);
  EXPECT_EQ(j["seed"], 9);
  EXPECT_GT(j["discharge_time_s"].get<double>(), 0.0);
  EXPECT_GT(j["flow_rate_kg_per_s"].get<double>(), 0.0);
  EXPECT_GT(j["particle_steps_per_s"].get<double>(), 0.0);
  ASSERT_EQ(j["probes"].size(), 10u);
  for (const auto& p : j["probes"]) {
    EXPECT_TRUE(p.contains("peak_pa"));
    EXPECT_TRUE(p.contains("peak_time_s"));
    EXPECT_TRUE(p["peak_phase"] == "filling" || p["peak_phase"] == "settling" || p["peak_phase"] == "discharge");
  }
}

TEST(CliRun, ConfigErrorStopsBeforeRunningWithExitCode2) {
  const auto dir = fresh_dir("cli_bad");
  write_text(dir / "c.toml", "[silo]\noutlet_width = 0.001\n");
  const auto r = run_cli("run " + (dir / "c.toml").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.output,
            "wetsilo: config error: silo.outlet_width = 0.001: expected at least one particle diameter, "
            "2 x sample.radius_max = 0.002 m\n");
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "summary.json"));
}

TEST(CliRun, BadOverrideAndMissingFile) {
  const auto dir = fresh_dir("cli_bad2");
  write_text(dir / "c.toml", "seed = 1\n");
  auto r = run_cli("run " + (dir / "c.toml").string() + " --set silo.outlet_width=-1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.output, "wetsilo: config error: silo.outlet_width = -1: expected a value > 0 (m)\n");
  r = run_cli("run " + (dir / "missing.toml").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("missing.toml"), std::string::npos) << r.output;
}

TEST(CliRun, BlowUpStopsWithErrorAndNoValidLookingResult) {
  const auto dir = fresh_dir("cli_blowup");
  write_text(dir / "c.toml", testing::small_silo_toml(5.0, 1, "[safety]\nmax_overlap_fraction = 0.001\n"));
  const auto r = run_cli("run " + (dir / "c.toml").string() + " --out " + (dir / "out").string() + " --quiet");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("an overlap reached"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "timeseries.csv"));
  const auto j = nlohmann::json::parse(read_text(dir / "out" / "summary.json"));
  EXPECT_EQ(j["outcome"], "error");
}

TEST(CliRun, UnwritableOutputFolder) {
  const auto dir = fresh_dir("cli_unwritable");
  write_text(dir / "c.toml", "seed = 1\n");
  write_text(dir / "file", "not a folder");
  const auto r = run_cli("run " + (dir / "c.toml").string() + " --out " + (dir / "file" / "out").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("cannot create output folder"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace wetsilo
