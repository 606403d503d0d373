#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "wetsilo/study/statistics.hpp"

namespace wetsilo {
namespace {

// References: the first three are the brief's, recomputed; the next four are
// Newcombe (1998), Stat. Med. 17:857-872, Table I, method 3 (Wilson score
// without continuity correction), printed to 4 decimals.
TEST(StudyWilson, MatchesPublishedValues) {
  struct Case {
    std::size_t k, n;
    double lo, hi;
  };
  const Case cases[] = {
      {0, 10, 0.0, 0.2775},      {5, 10, 0.2366, 0.7634}, {50, 100, 0.4038, 0.5962}, {81, 263, 0.2553, 0.3662},
      {15, 148, 0.0624, 0.1605}, {0, 20, 0.0, 0.1611},    {1, 29, 0.0061, 0.1718},   {29, 29, 0.8830, 1.0},
  };
  for (const auto& c : cases) {
    const Interval ci = wilson_interval(c.k, c.n);
    EXPECT_NEAR(ci.lo, c.lo, 5e-5) << c.k << "/" << c.n;
    EXPECT_NEAR(ci.hi, c.hi, 5e-5) << c.k << "/" << c.n;
  }
}

TEST(StudyWilson, EdgesAreExact) {
  EXPECT_EQ(wilson_interval(0, 10).lo, 0.0);
  EXPECT_EQ(wilson_interval(10, 10).hi, 1.0);
  const Interval none = wilson_interval(0, 0);
  EXPECT_EQ(none.lo, 0.0);
  EXPECT_EQ(none.hi, 1.0);
  EXPECT_THROW(wilson_interval(11, 10), std::invalid_argument);
  EXPECT_THROW(wilson_interval(1, 10, 0.0), std::invalid_argument);
}

TEST(StudyWilson, SymmetricAndContainsTheEstimate) {
  for (std::size_t n = 1; n <= 60; n += 7) {
    for (std::size_t k = 0; k <= n; ++k) {
      const Interval a = wilson_interval(k, n);
      const Interval b = wilson_interval(n - k, n);
      EXPECT_NEAR(a.lo, 1.0 - b.hi, 1e-12);
      const double p = static_cast<double>(k) / static_cast<double>(n);
      EXPECT_LE(a.lo, p);
      EXPECT_GE(a.hi, p);
    }
  }
  // A wider z gives a wider interval.
  EXPECT_LT(wilson_interval(3, 10, 2.5758).lo, wilson_interval(3, 10).lo);
}

TrialRecord rec(std::size_t c, const char* name, std::size_t xi_index, double xi, std::size_t trial,
                const char* outcome) {
  TrialRecord r;
  r.spec = {c, name, xi_index, xi, trial, 0};
  r.result.outcome = outcome;
  return r;
}

TEST(StudyJamming, TableCountsJamsAndLeavesErrorsOut) {
  std::vector<TrialRecord> records = {
      rec(1, "wet", 0, 3.0, 0, "jammed"), rec(0, "dry", 1, 4.0, 0, "discharged"),
      rec(0, "dry", 0, 3.0, 0, "jammed"), rec(0, "dry", 0, 3.0, 1, "discharged"),
      rec(0, "dry", 0, 3.0, 2, "jammed"), rec(0, "dry", 0, 3.0, 3, "timeout"),
      rec(0, "dry", 0, 3.0, 4, "error"),
  };
  const auto rows = jamming_table(records);
  ASSERT_EQ(rows.size(), 3U);
  EXPECT_EQ(rows[0].condition_name, "dry");
  EXPECT_EQ(rows[0].xi, 3.0);
  EXPECT_EQ(rows[0].n_trials, 4U);  // error left out
  EXPECT_EQ(rows[0].n_jammed, 2U);
  EXPECT_EQ(rows[0].n_timeout, 1U);
  EXPECT_EQ(rows[0].n_error, 1U);
  EXPECT_DOUBLE_EQ(rows[0].p_jam, 0.5);
  EXPECT_DOUBLE_EQ(rows[0].wilson_lo, wilson_interval(2, 4).lo);
  EXPECT_DOUBLE_EQ(rows[0].wilson_hi, wilson_interval(2, 4).hi);
  EXPECT_EQ(rows[1].xi, 4.0);
  EXPECT_EQ(rows[1].n_jammed, 0U);
  EXPECT_EQ(rows[1].wilson_lo, 0.0);
  EXPECT_EQ(rows[2].condition_name, "wet");
  EXPECT_EQ(rows[2].p_jam, 1.0);
}

TEST(StudyJamming, CsvIsWrittenAtomically) {
  const auto dir = std::filesystem::temp_directory_path() / ("wetsilo_study_jamcsv_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto path = dir / "jamming.csv";
  { std::ofstream(path) << "old contents\n"; }
  std::vector<TrialRecord> records = {rec(0, "dry", 0, 3.5, 0, "jammed"), rec(0, "dry", 0, 3.5, 1, "discharged"),
                                      rec(0, "dry", 0, 3.5, 2, "discharged")};
  write_jamming_csv(path, jamming_table(records));
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const Interval ci = wilson_interval(1, 3);
  EXPECT_EQ(ss.str(), fmt::format("condition,xi,n_trials,n_jammed,p_jam,wilson_"
                                  "lo,wilson_hi,n_timeout,n_error\n"
                                  "dry,3.5,3,1,{},{},{},0,0\n",
                                  1.0 / 3.0, ci.lo, ci.hi));
  // Nothing but the table is left in the directory (the temp file was renamed).
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1U);
  EXPECT_THROW(write_jamming_csv(dir / "no" / "such" / "dir.csv", {}), std::runtime_error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace wetsilo
