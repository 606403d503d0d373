// `wetsilo bridge`: the calculator prints the paper's F_cmax.
#include <gtest/gtest.h>

#include "support/cli.hpp"

namespace wetsilo {
namespace {

TEST(CliBridge, PrintsPaperFcmaxForRuptureDistance) {
  const auto r = testing::run_cli("bridge --radius 1e-3 --rupture-distance 2e-5");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("force F (= F_cmax)    0.000446606 N"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bridge volume V       8e-15 m^3"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("2 pi R T              0.000457416 N"), std::string::npos) << r.output;
}

TEST(CliBridge, RoundTripThroughVolumeAndAngle) {
  const auto a = testing::run_cli("bridge --radius 1e-3 --volume 8e-15");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  EXPECT_NE(a.output.find("0.000446606 N"), std::string::npos) << a.output;
  const auto b = testing::run_cli("bridge --radius 1e-3 --half-angle-deg 2.77313");
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_NE(b.output.find("force F (= F_cmax)    0.000446606 N"), std::string::npos) << b.output;
}

TEST(CliBridge, RejectsBadInput) {
  auto r = testing::run_cli("bridge --radius -1 --volume 1e-15");
  EXPECT_NE(r.exit_code, 0);
  r = testing::run_cli("bridge --radius 1e-3 --half-angle-deg 95");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("delta"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace wetsilo
