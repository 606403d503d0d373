#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace wetsilo::app {

/// Exit codes shared by all commands.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitConfig = 2;
inline constexpr int kExitSimulation = 3;

struct RunOptions {
  std::string config;
  std::string out;
  std::vector<std::string> set;
  bool quiet = false;
  double checkpoint_every = 0.0;  ///< simulated seconds between checkpoints (0: none)
  std::string resume;             ///< output folder of a stopped run to continue
  double stop_at = 0.0;           ///< tests: stop as if SIGTERM came at this simulated time
};

CLI::App* add_run_command(CLI::App& app, RunOptions& opt);
int run_command(const RunOptions& opt);

}  // namespace wetsilo::app
