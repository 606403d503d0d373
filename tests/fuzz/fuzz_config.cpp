// libFuzzer target over the config loader and validator of `wetsilo run`
// (the path and the input layout: config_path.hpp).
//
// Clean outcomes: ConfigError, std::invalid_argument, or another
// std::runtime_error with a non-empty message. Anything else (a crash, a
// sanitizer report, a hang, any other exception, a validated spec that breaks
// an invariant) is a finding: __builtin_trap().
//
// WETSILO_FUZZ_STRICT=1 in the environment also traps on every clean
// exception that is not a ConfigError: `wetsilo run` maps only ConfigError to
// exit code 2 ("bad configuration"); others would leave it with exit code 1.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string_view>

#include "fuzz/config_path.hpp"

namespace {
bool g_strict = false;

[[noreturn]] void finding(const char* kind, const char* what) {
  std::fprintf(stderr, "fuzz_config: %s: %s\n", kind, what);
  __builtin_trap();
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* strict = std::getenv("WETSILO_FUZZ_STRICT");
  g_strict = strict != nullptr && std::string_view(strict) == "1";
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto in = wetsilo::fuzz::split_input(std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    const auto violations = wetsilo::fuzz::run_config_path(in);
    if (!violations.empty()) finding("a validated spec breaks an invariant", violations.text().c_str());
  } catch (const wetsilo::ConfigError& e) {
    if (std::string_view(e.what()).empty()) finding("a ConfigError without a message", "");
  } catch (const std::invalid_argument& e) {
    if (g_strict || std::string_view(e.what()).empty()) finding("std::invalid_argument, not a ConfigError", e.what());
  } catch (const std::runtime_error& e) {
    if (g_strict || std::string_view(e.what()).empty()) finding("std::runtime_error, not a ConfigError", e.what());
  } catch (const std::exception& e) {
    finding("unexpected exception", e.what());
  } catch (...) {
    finding("unexpected exception", "not derived from std::exception");
  }
  return 0;
}
