// Every input the config fuzzer (tests/fuzz/fuzz_config.cpp) found while it
// was written, kept in tests/fuzz/regressions/ (raw fuzzer input: the TOML,
// then NUL-separated --set strings) and replayed through the same config path
// with the same verdict: each must end in a ConfigError with a message, or in
// a spec that meets every invariant of check_spec.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz/config_path.hpp"

namespace wetsilo {
namespace {

std::vector<std::filesystem::path> regression_inputs() {
  std::vector<std::filesystem::path> out;
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(WETSILO_SOURCE_DIR) / "tests/fuzz/regressions"))
    if (e.is_regular_file()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::string read_bytes(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

/// "" when the input is handled cleanly, else what went wrong.
std::string verdict(const std::string& bytes) {
  try {
    const auto v = fuzz::run_config_path(fuzz::split_input(bytes));
    return v.empty() ? "" : "validated spec breaks: " + v.text();
  } catch (const ConfigError& e) {
    return std::string(e.what()).empty() ? "ConfigError without a message" : "";
  } catch (const std::exception& e) {
    return std::string("not a ConfigError: ") + e.what();
  }
}

TEST(FuzzRegressions, EveryFoundInputNowEndsInAConfigErrorOrAValidSpec) {
  const auto inputs = regression_inputs();
  ASSERT_GE(inputs.size(), 6u);
  for (const auto& p : inputs) EXPECT_EQ(verdict(read_bytes(p)), "") << p.filename();
}

TEST(FuzzRegressions, MassUnderflowNamesTheKey) {
  // radius 1e-200 m: the disk mass underflows to 0 and the time step with it.
  try {
    (void)fuzz::run_config_path(fuzz::split_input(read_bytes(std::filesystem::path(WETSILO_SOURCE_DIR) /
                                                             "tests/fuzz/regressions/tiny-radius-zero-mass")));
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sample.radius_min = 1e-200"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("particle mass is > 0"), std::string::npos) << e.what();
  }
}

TEST(FuzzRegressions, DenormalTimeStepFractionIsRejected) {
  const std::string base = "[sample]\ncount = 50\n";
  EXPECT_EQ(verdict(base), "");
  try {
    (void)fuzz::run_config_path(fuzz::split_input(base + std::string(1, '\0') + "time.dt_fraction=5e-324"));
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("time.dt_fraction"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wetsilo
