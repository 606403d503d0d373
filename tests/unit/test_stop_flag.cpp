// The SIGINT/SIGTERM stop flag (core/stop_flag): a signal sets it and is
// remembered by name; the process keeps running.
#include <gtest/gtest.h>

#include <signal.h>

#include <csignal>

#include "wetsilo/core/stop_flag.hpp"

namespace wetsilo {
namespace {

void restore_default_handlers() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

TEST(StopFlag, SignalSetsTheFlagAndIsNamed) {
  reset_stop_flag();
  install_stop_handlers();
  EXPECT_FALSE(stop_requested());
  ASSERT_EQ(std::raise(SIGTERM), 0);  // handled: the test goes on
  EXPECT_TRUE(stop_requested());
  EXPECT_EQ(stop_signal(), SIGTERM);
  EXPECT_STREQ(stop_signal_name(), "SIGTERM");
  reset_stop_flag();
  ASSERT_EQ(std::raise(SIGINT), 0);
  EXPECT_TRUE(stop_requested());
  EXPECT_STREQ(stop_signal_name(), "SIGINT");
  reset_stop_flag();
  restore_default_handlers();
}

TEST(StopFlag, RequestByHand) {
  reset_stop_flag();
  request_stop();
  EXPECT_TRUE(stop_requested());
  EXPECT_EQ(stop_signal(), 0);
  EXPECT_STREQ(stop_signal_name(), "a stop request");
  reset_stop_flag();
  EXPECT_FALSE(stop_requested());
}

}  // namespace
}  // namespace wetsilo
