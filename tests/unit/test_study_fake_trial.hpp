// A stand-in for the silo: a deterministic trial that depends on its seed
// only, sleeps a few seed-dependent milliseconds so that trials finish out of
// order on several threads or ranks, and jams when hash(seed) % 3 == 0.
// Shared by the study unit tests and tests/mpi/mpi_check.cpp.
#pragma once

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "wetsilo/core/rng.hpp"
#include "wetsilo/study/seeds.hpp"
#include "wetsilo/study/trial.hpp"

namespace wetsilo::test {

inline TrialResult fake_trial(const TrialSpec& spec) {
  std::uint64_t state = spec.seed;
  const std::uint64_t h = splitmix64(state);
  std::this_thread::sleep_for(std::chrono::microseconds((h >> 20) % 4000));
  TrialResult r;
  const bool jam = h % 3 == 0;
  r.outcome = jam ? trial_outcome::jammed : trial_outcome::discharged;
  r.particles_discharged = static_cast<std::size_t>((h >> 8) % 1000);
  r.time_s = static_cast<double>((h >> 16) % 100'003) / 3.0e3;  // non-terminating decimals: tests round trip
  r.arch_size = jam ? static_cast<std::size_t>(3 + (h >> 40) % 5) : 0;
  return r;
}

/// 2 conditions x 3 xi x `trials` trials, seeds from base_seed.
inline std::vector<TrialSpec> fake_specs(std::uint64_t base_seed = 42, std::size_t trials = 8) {
  const char* names[] = {"mono_dry", "poly_wet_1N"};
  const double xis[] = {2.5, 3.0, 1.0 / 3.0 + 4.0};
  std::vector<TrialSpec> specs;
  for (std::size_t c = 0; c < 2; ++c) {
    for (std::size_t x = 0; x < 3; ++x) {
      for (std::size_t t = 0; t < trials; ++t) {
        specs.push_back({c, names[c], x, xis[x], t, derive_trial_seed(base_seed, names[c], xis[x], t)});
      }
    }
  }
  return specs;
}

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The lines of a trials.csv with the wall_s column (a measurement) blanked.
inline std::vector<std::string> lines_without_wall_s(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    out.push_back(line.substr(0, line.rfind(',')));
  }
  return out;
}

/// A fresh empty directory, removed on destruction.
struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& tag)
      : path(std::filesystem::temp_directory_path() / fmt::format("wetsilo_study_{}_{}", tag, ::getpid())) {
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

}  // namespace wetsilo::test
