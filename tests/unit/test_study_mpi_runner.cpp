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

TEST(StudyMpi, ResultCodecCarriesTheDetailsFieldByField) {
  TrialResult r;
  r.outcome = "jammed";
  r.particles_discharged = 17;
  r.time_s = 0.1 + 0.2;
  r.arch_size = 5;
  r.wall_s = 2.0 / 7.0;
  TrialDetails d;
  d.mean_radius = 1.0192e-3;
  d.outlet_width = 4.0 * 2.0 * (0.5 * (0.0008 + 0.00125));
  d.settled = true;
  d.fill_height = 0.0145;
  d.porosity = 0.2473;
  d.p1_peak_fill = 872.3208568595843;
  d.p1_peak_settle = std::numeric_limits<double>::denorm_min();
  d.p1_peak_discharge = -0.0;
  r.details = d;
  const std::string bytes = encode_trial_result(3, r);
  const auto back = decode_trial_result(bytes);
  ASSERT_TRUE(back.has_value());
  ASSERT_TRUE(back->second.details.has_value());
  const TrialDetails& b = *back->second.details;
  const auto same = [](double x, double y) { return std::bit_cast<std::uint64_t>(x) == std::bit_cast<std::uint64_t>(y); };
  EXPECT_TRUE(same(b.mean_radius, d.mean_radius));
  EXPECT_TRUE(same(b.outlet_width, d.outlet_width));
  EXPECT_EQ(b.settled, d.settled);
  EXPECT_TRUE(same(b.fill_height, d.fill_height));
  EXPECT_TRUE(same(b.porosity, d.porosity));
  EXPECT_TRUE(same(b.p1_peak_fill, d.p1_peak_fill));
  EXPECT_TRUE(same(b.p1_peak_settle, d.p1_peak_settle));
  EXPECT_TRUE(same(b.p1_peak_discharge, d.p1_peak_discharge));
  EXPECT_EQ(back->second.outcome, r.outcome);
  EXPECT_TRUE(same(back->second.time_s, r.time_s));
  EXPECT_TRUE(back->second.message.empty());

  // settled = false survives too; a result without details comes back without.
  r.details->settled = false;
  EXPECT_FALSE(decode_trial_result(encode_trial_result(3, r))->second.details->settled);
  r.details.reset();
  EXPECT_FALSE(decode_trial_result(encode_trial_result(3, r))->second.details.has_value());

  // Every cut of the message, and a flag byte other than 0 or 1, is refused.
  for (std::size_t n = 0; n < bytes.size(); ++n) EXPECT_FALSE(decode_trial_result(bytes.substr(0, n))) << n;
  std::string bad_flag = bytes;
  // before the details, which the empty payload's length follows
  const std::size_t flag_at = bytes.size() - sizeof(std::uint64_t) - (7 * sizeof(double) + 1) - 1;
  ASSERT_EQ(bad_flag[flag_at], 1);
  bad_flag[flag_at] = 2;
  EXPECT_FALSE(decode_trial_result(bad_flag));
  std::string bad_settled = bytes;
  const std::size_t settled_at = flag_at + 1 + 2 * sizeof(double);
  ASSERT_EQ(bad_settled[settled_at], 1);
  bad_settled[settled_at] = 7;
  EXPECT_FALSE(decode_trial_result(bad_settled));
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
