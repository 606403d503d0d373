// Reusing the finished trials of another study's folder (`wetsilo study
// --reuse-from DIR`, docs/physics.md §6).
//
// A trial is a function of its resolved config and seed: the base config, the
// condition's overrides, the outlet (from xi) and the seed (from the base
// seed, the condition's name, xi and the trial index). Two studies whose base
// configs are equal and which share a condition (the same name, the same
// overrides) therefore run the same trials at the xi and trial indices they
// share; the paper's Figs. 7 and 8 share their polydisperse dry condition. The
// reuse copies those trials' rows of trials.csv and trial_details.csv from the
// other folder into this study's, where the normal resume then finds them
// done. The other folder is only read.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "wetsilo/study/trial.hpp"

namespace wetsilo {

struct ReusedTrials {
  std::vector<std::string> conditions;  ///< the shared conditions, in this study's order
  std::size_t copied = 0;               ///< rows copied now
  std::size_t already = 0;              ///< shared trials this folder already had
};

/// Copies into `out` the finished trials (outcome other than error) of the
/// study folder `from` that this study would run: `key` is this study's
/// study-key.toml text, `specs` its trials. Throws std::runtime_error with a
/// message naming `from` when it is not a study folder, when its base config
/// differs, when no condition is shared, or when a shared row carries another
/// seed than this study derives for it.
ReusedTrials reuse_trials(const std::filesystem::path& from, const std::filesystem::path& out, const std::string& key,
                          const std::vector<TrialSpec>& specs);

}  // namespace wetsilo
