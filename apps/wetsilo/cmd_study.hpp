// wetsilo study CONFIG [--out DIR] [--jobs N] [--set key=value ...]: a
// jamming-probability study (docs/physics.md §6), and the --trial resolution that lets
// `wetsilo run` re-run one of its trials alone.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <toml++/toml.h>

namespace wetsilo::app {

struct StudyOptions {
  std::string config;
  std::string out;
  std::size_t jobs = 0;  ///< 0: hardware threads
  std::vector<std::string> set;
  bool quiet = false;
  std::string reuse_from;  ///< a study folder whose shared trials are copied in first (--reuse-from)
};

CLI::App* add_study_command(CLI::App& app, StudyOptions& opt);
int study_command(const StudyOptions& opt);

/// For `wetsilo run STUDY_CONFIG --trial CONDITION/XI_INDEX/TRIAL`: reads the
/// study in `cfg` (the file after --set) and returns that trial's complete
/// silo config (condition overrides, outlet width from xi, derived seed),
/// with a one-line description in *what. Throws ConfigError.
toml::table study_trial_config(toml::table cfg, const std::string& source, const std::string& trial,
                               std::string* what);

/// Where `wetsilo run --trial` stores its value (RunOptions, in commands.hpp,
/// has no field for it yet).
std::string& run_trial_option();

}  // namespace wetsilo::app
