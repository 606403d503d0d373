#include <gtest/gtest.h>

#include <bit>
#include <limits>

#include "test_study_fake_trial.hpp"
#include "wetsilo/study/mpi_runner.hpp"

namespace wetsilo {
namespace {

TEST(StudyMpi, ResultCodecRoundTripsExactly) {
  TrialResult r;
  r.outcome = "error";
  r.particles_discharged = 123456789;
  r.time_s = std::numeric_limits<double>::quiet_NaN();
  r.arch_size = 7;
  r.wall_s = 1.0 / 3.0;
  r.message = std::string("bad\0bytes, and a comma\n", 23);
  const std::string bytes = encode_trial_result(0xDEADBEEFCAFEULL, r);
  const auto back = decode_trial_result(bytes);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->first, 0xDEADBEEFCAFEULL);
  EXPECT_EQ(back->second.outcome, r.outcome);
  EXPECT_EQ(back->second.particles_discharged, r.particles_discharged);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(back->second.time_s), std::bit_cast<std::uint64_t>(r.time_s));
  EXPECT_EQ(back->second.arch_size, r.arch_size);
  EXPECT_EQ(back->second.wall_s, r.wall_s);
  EXPECT_EQ(back->second.message, r.message);

  EXPECT_FALSE(decode_trial_result(bytes.substr(0, bytes.size() - 1)).has_value());
  EXPECT_FALSE(decode_trial_result(bytes + "x").has_value());
  EXPECT_FALSE(decode_trial_result("").has_value());
  r.outcome = "stuck";
  EXPECT_FALSE(decode_trial_result(encode_trial_result(1, r)).has_value());
}

TEST(StudyMpi, FingerprintSeesAnyDifference) {
  const auto specs = test::fake_specs(42, 3);
  const std::uint64_t f = fingerprint_specs(specs);
  EXPECT_EQ(f, fingerprint_specs(test::fake_specs(42, 3)));
  auto other = specs;
  other[5].seed ^= 1;
  EXPECT_NE(f, fingerprint_specs(other));
  other = specs;
  std::swap(other[0], other[1]);
  EXPECT_NE(f, fingerprint_specs(other));
  EXPECT_NE(f, fingerprint_specs(test::fake_specs(43, 3)));
}

TEST(StudyMpi, AvailabilityMatchesTheBuild) {
#ifdef WETSILO_HAVE_MPI
  EXPECT_TRUE(mpi_available());
#else
  EXPECT_FALSE(mpi_available());
  try {
    (void)run_trials_mpi(test::fake_specs(1, 1), test::fake_trial, "unused.csv");
    FAIL() << "run_trials_mpi ran without MPI";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("without MPI"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists("unused.csv"));
#endif
}

}  // namespace
}  // namespace wetsilo
