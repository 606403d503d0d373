#include <gtest/gtest.h>

#include <bit>
#include <fstream>
#include <string>

#include "test_study_fake_trial.hpp"
#include "wetsilo/study/trial_log.hpp"

namespace wetsilo {
namespace {

using test::read_text;
using test::TempDir;

const std::string header = std::string(trial_log_header) + "\n";

TrialSpec spec(const char* name, double xi, std::size_t trial, std::uint64_t seed) {
  return {0, name, 0, xi, trial, seed};
}

TrialResult result(const char* outcome, std::size_t n, double t, std::size_t arch, double wall) {
  TrialResult r;
  r.outcome = outcome;
  r.particles_discharged = n;
  r.time_s = t;
  r.arch_size = arch;
  r.wall_s = wall;
  return r;
}

TEST(StudyTrialLog, NewFileGetsTheHeader) {
  TempDir dir("log_new");
  const auto path = dir.path / "trials.csv";
  {
    TrialLog log(path);
    EXPECT_TRUE(log.recovered().empty());
    EXPECT_TRUE(log.dropped().empty());
  }
  EXPECT_EQ(read_text(path), header);
}

TEST(StudyTrialLog, RoundTripIsBitExact) {
  TempDir dir("log_roundtrip");
  const auto path = dir.path / "trials.csv";
  const double awkward[] = {0.1, 1.0 / 3.0, 1e-300, 12345.678901234567, 5e-324, 2.0 / 7.0 * 1e17};
  const double xis[] = {0.1 + 0.2, 1.0 / 3.0 + 3.0, 4.000000001, 1e-9, 7.123456789012345, 8999999999.5};
  {
    TrialLog log(path);
    for (std::size_t i = 0; i < std::size(awkward); ++i) {
      log.append(spec("poly_wet_0.0005N", xis[i], i, 0xFFFFFFFFFFFFFFF0ULL + i),
                 result(i % 2 == 0 ? "jammed" : "timeout", 1000 + i, awkward[i], i, awkward[i] * 7.0));
    }
  }
  TrialLog log(path);
  ASSERT_EQ(log.recovered().size(), std::size(awkward));
  EXPECT_TRUE(log.dropped().empty());
  for (std::size_t i = 0; i < std::size(awkward); ++i) {
    const LoggedTrial& r = log.recovered()[i];
    EXPECT_EQ(r.condition_name, "poly_wet_0.0005N");
    EXPECT_EQ(std::bit_cast<std::uint64_t>(r.xi), std::bit_cast<std::uint64_t>(xis[i]));
    EXPECT_EQ(r.trial, i);
    EXPECT_EQ(r.seed, 0xFFFFFFFFFFFFFFF0ULL + i);
    EXPECT_EQ(r.result.outcome, i % 2 == 0 ? "jammed" : "timeout");
    EXPECT_EQ(r.result.particles_discharged, 1000 + i);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(r.result.time_s), std::bit_cast<std::uint64_t>(awkward[i]));
    EXPECT_EQ(r.result.arch_size, i);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(r.result.wall_s), std::bit_cast<std::uint64_t>(awkward[i] * 7.0));
  }
}

TEST(StudyTrialLog, HalfWrittenLastLineIsDroppedAndTheFileTruncated) {
  TempDir dir("log_torn");
  const auto path = dir.path / "trials.csv";
  const std::string good =
      "dry,3,0,11,jammed,120,1.5,4,0.25\ndry,3,1,12,"
      "discharged,2000,9.75,0,0.5\n";
  { std::ofstream(path, std::ios::binary) << header << good << "dry,3,2,13,disch"; }
  {
    TrialLog log(path);
    EXPECT_EQ(log.recovered().size(), 2U);
    ASSERT_EQ(log.dropped().size(), 1U);
    EXPECT_NE(log.dropped()[0].find("no trailing newline"), std::string::npos) << log.dropped()[0];
    EXPECT_EQ(read_text(path),
              header + good);  // truncated back to the last good line
    log.append(spec("dry", 3.0, 2, 13), result("discharged", 2000, 10.0, 0, 0.75));
  }
  EXPECT_EQ(read_text(path), header + good + "dry,3,2,13,discharged,2000,10,0,0.75\n");
}

TEST(StudyTrialLog, MalformedLinesAreDroppedAndGoodOnesAfterThemKept) {
  TempDir dir("log_malformed");
  const auto path = dir.path / "trials.csv";
  const std::string a = "dry,3,0,11,jammed,120,1.5,4,0.25\n";
  const std::string b = "dry,3,1,12,discharged,2000,9.75,0,0.5\n";
  {
    std::ofstream(path, std::ios::binary) << header << a << "dry,3,9,14,exploded,1,1,1,1\n"
                                          << "dry,3,x\n"
                                          << b << "dry,3,2,13,jammed,1,1,1,1,extra\n";
  }
  TrialLog log(path);
  EXPECT_EQ(log.recovered().size(), 2U);
  EXPECT_EQ(log.dropped().size(), 3U);
  EXPECT_EQ(read_text(path), header + a + b);
}

TEST(StudyTrialLog, ForeignHeaderIsRefusedAndTheFileLeftAlone) {
  TempDir dir("log_header");
  const auto path = dir.path / "trials.csv";
  const std::string foreign = "condition,xi,trial,outcome\ndry,3,0,jammed\n";
  { std::ofstream(path, std::ios::binary) << foreign; }
  try {
    TrialLog log(path);
    FAIL() << "a foreign header was accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("different study"), std::string::npos) << what;
    EXPECT_NE(what.find("condition,xi,trial,outcome"), std::string::npos) << what;
    EXPECT_NE(what.find(path.string()), std::string::npos) << what;
  }
  EXPECT_EQ(read_text(path), foreign);
}

TEST(StudyTrialLog, TornHeaderStartsAfresh) {
  TempDir dir("log_tornheader");
  const auto path = dir.path / "trials.csv";
  { std::ofstream(path, std::ios::binary) << "condition,xi,tri"; }
  TrialLog log(path);
  EXPECT_EQ(read_text(path), header);
}

TEST(StudyTrialLog, ResumeMatchesSpecsAndChecksSeeds) {
  TempDir dir("log_resume");
  const auto path = dir.path / "trials.csv";
  {
    TrialLog log(path);
    log.append(spec("dry", 0.1 + 0.2, 0, 11), result("jammed", 1, 1.0, 3, 0.1));
    log.append(spec("dry", 0.3, 1, 12), result("error", 0, 0.0, 0, 0.1));
    log.append(spec("dry", 0.3, 2, 13), result("error", 0, 0.0, 0, 0.1));
    log.append(spec("dry", 0.3, 2, 13), result("discharged", 9, 2.0, 0, 0.1));  // a retry: last row wins
  }
  TrialLog log(path);
  std::vector<TrialSpec> specs = {
      {0, "dry", 0, 0.3, 0, 11}, {0, "dry", 0, 0.3, 1, 12}, {0, "dry", 0, 0.3, 2, 13}, {0, "dry", 0, 0.3, 3, 14}};
  const auto done = log.resume(specs);
  ASSERT_TRUE(done[0].has_value());  // 0.1+0.2 and 0.3 are the same xi to 1e-9
  EXPECT_EQ(done[0]->outcome, "jammed");
  EXPECT_FALSE(done[1].has_value());  // error: rerun
  ASSERT_TRUE(done[2].has_value());
  EXPECT_EQ(done[2]->outcome, "discharged");
  EXPECT_FALSE(done[3].has_value());
  EXPECT_EQ(log.finished_keys(specs), (std::set<TrialKey>{{0, 0, 0}, {0, 0, 2}}));
  EXPECT_EQ(log.finished_keys(specs, /*retry_errors=*/false).size(), 3U);

  specs[0].seed = 99;  // as if the study had another base seed
  try {
    (void)log.resume(specs);
    FAIL() << "a seed mismatch was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("another base seed"), std::string::npos) << e.what();
  }
}

TEST(StudyTrialLog, RejectsWhatCannotBeARow) {
  TempDir dir("log_reject");
  TrialLog log(dir.path / "trials.csv");
  EXPECT_THROW(log.append(spec("a,b", 3.0, 0, 1), result("jammed", 0, 0, 0, 0)), std::invalid_argument);
  EXPECT_THROW(log.append(spec("ok", 3.0, 0, 1), result("exploded", 0, 0, 0, 0)), std::invalid_argument);
  EXPECT_THROW(log.append(spec("ok", 1e10, 0, 1), result("jammed", 0, 0, 0, 0)), std::invalid_argument);
  EXPECT_EQ(read_text(dir.path / "trials.csv"), header);
  std::string why;
  EXPECT_FALSE(parse_trial_line("dry,nan,0,1,jammed,0,0,0,0", &why).has_value());
  EXPECT_FALSE(parse_trial_line("dry,3,-1,1,jammed,0,0,0,0", &why).has_value());
  EXPECT_TRUE(parse_trial_line("dry,3,0,1,jammed,0,0,0,0", &why).has_value()) << why;
}

}  // namespace
}  // namespace wetsilo
