#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <set>

#include "wetsilo/core/rng.hpp"
#include "wetsilo/study/seeds.hpp"

namespace wetsilo {
namespace {

TEST(StudySeeds, Fnv1aMatchesPublishedVectors) {
  // From the FNV reference test suite (Fowler/Noll/Vo,
  // isthe.com/chongo/tech/comp/fnv).
  EXPECT_EQ(fnv1a_64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a_64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(fnv1a_64("foobar"), 0x85944171f73967e8ULL);
}

// The stability contract: these seeds were computed once and must never
// change, or every recorded trial would stop being reproducible.
TEST(StudySeeds, CheckedInTableIsStable) {
  struct Row {
    std::uint64_t base;
    const char* name;
    double xi;
    std::size_t trial;
    std::uint64_t seed;
  };
  const Row table[] = {
      {0ULL, "mono_dry", 3, 0, 0x91377C90910E82E7ULL},
      {42ULL, "mono_dry", 3, 0, 0x1B91D0EB57860465ULL},
      {42ULL, "mono_dry", 3, 1, 0xCA0BB0C9C0D176F1ULL},
      {42ULL, "poly_dry", 3, 0, 0xEE2B24CDB472CA0EULL},
      {42ULL, "poly_wet_1N", 4.5, 99, 0xEE580A99A86B0E1BULL},
      {42ULL, "poly_wet_0.0005N", 2.25, 7, 0x28F5A88B75C25724ULL},
      {2024ULL, "mono_wet_1N", 5, 0, 0x878263DFD16F39E1ULL},
      {18446744073709551615ULL, "x", 0.1, 123456, 0x720A2FDBEBF294DFULL},
  };
  std::set<std::uint64_t> distinct;
  for (const auto& r : table) {
    EXPECT_EQ(derive_trial_seed(r.base, r.name, r.xi, r.trial), r.seed)
        << r.name << " xi " << r.xi << " trial " << r.trial;
    distinct.insert(r.seed);
  }
  EXPECT_EQ(distinct.size(), std::size(table));
}

TEST(StudySeeds, FollowsTheDocumentedChain) {
  const std::uint64_t q = 4'500'000'000ULL;  // 4.5 in units of 1e-9
  const std::uint64_t expected = mix_seed(mix_seed(mix_seed(42, fnv1a_64("poly_wet_1N")), q), 99);
  EXPECT_EQ(derive_trial_seed(42, "poly_wet_1N", 4.5, 99), expected);
  EXPECT_EQ(quantize_xi(4.5), q);
  EXPECT_EQ(quantize_xi(-1.0), static_cast<std::uint64_t>(-1'000'000'000LL));
}

TEST(StudySeeds, XiIsFixedTo1e9) {
  // Computed two ways, the same ξ must give the same seed ...
  EXPECT_EQ(derive_trial_seed(7, "c", 0.1 + 0.2, 3), derive_trial_seed(7, "c", 0.3, 3));
  EXPECT_NE(0.1 + 0.2, 0.3);
  EXPECT_EQ(derive_trial_seed(7, "c", -0.0, 3), derive_trial_seed(7, "c", 0.0, 3));
  // ... but ξ that differ by more than 1e-9 are different trials.
  EXPECT_NE(derive_trial_seed(7, "c", 3.0, 3), derive_trial_seed(7, "c", 3.000000002, 3));
  EXPECT_THROW(quantize_xi(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_THROW(quantize_xi(1e10), std::invalid_argument);
}

TEST(StudySeeds, EveryInputChangesTheSeed) {
  const std::uint64_t s = derive_trial_seed(1, "mono_dry", 3.0, 5);
  EXPECT_NE(s, derive_trial_seed(2, "mono_dry", 3.0, 5));
  EXPECT_NE(s, derive_trial_seed(1, "mono_wet", 3.0, 5));
  EXPECT_NE(s, derive_trial_seed(1, "mono_dry", 3.5, 5));
  EXPECT_NE(s, derive_trial_seed(1, "mono_dry", 3.0, 6));
  std::set<std::uint64_t> seen;
  for (std::size_t t = 0; t < 1000; ++t) seen.insert(derive_trial_seed(1, "mono_dry", 3.0, t));
  EXPECT_EQ(seen.size(), 1000U);
}

}  // namespace
}  // namespace wetsilo
