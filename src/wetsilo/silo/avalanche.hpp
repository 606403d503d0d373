// The avalanche experiment (docs/avalanches.md): one long discharge of a silo
// kept filled, in which each clog is detected as the normal run detects a
// jam, its arch is broken, and the number of particles that passed between
// two clogs (the avalanche size s) is recorded; then the statistics of s.
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "wetsilo/silo/experiment.hpp"
#include "wetsilo/silo/spec.hpp"

namespace wetsilo {

/// The [avalanche] keys (config/avalanche_config.cpp reads and checks them).
struct AvalancheSpec {
  std::size_t count = 30;        ///< avalanches to record
  double max_time = 120.0;       ///< s after the gate opens
  std::string unclog = "kick";   ///< "kick" | "remove_lowest"
  double kick_speed = 0.3;       ///< m/s, the speed given to the kicked particles
  double kick_radius = 0.004;    ///< m, neighbours of the arch within this distance are kicked too
  std::size_t fit_min_size = 0;  ///< the exponential is fitted to the sizes s >= this
};

/// One avalanche: from the gate opening or the break that started it to its clog.
struct AvalancheRecord {
  std::size_t index = 0;
  std::size_t size = 0;       ///< particles that exited
  double mass = 0.0;          ///< kg
  double start = 0.0;         ///< s after the gate opening: the gate opening, or the break that let it out
  double duration = 0.0;      ///< s, from its start to its last exit
  double time_to_clog = 0.0;  ///< s, from its start to the clog's detection
  std::size_t arch_size = 0;  ///< particles in the arch (0: find_arch found none)
  double arch_span = 0.0;     ///< m, horizontal extent of the arch's disks
  std::size_t unclog_attempts = 0;  ///< breaks of the clog before it that let nothing out, plus one (0 for the first)
  /// s, the longest interval between two consecutive exit events (removal
  /// steps that removed something) from its first exit to its last; 0 with
  /// one exit event. The wait from its start to its first exit is not counted.
  /// Near jam.quiet_time, the quiet time may be splitting flowing avalanches.
  double longest_pause = 0.0;
};

/// Maximum-likelihood exponential p(x) = rate exp(-rate (x - min)) over x >= min,
/// with the Kolmogorov-Smirnov distance of the sample from it and its p-value.
struct ExponentialFit {
  std::size_t n = 0;
  double min = 0.0;
  double rate = 0.0;
  double ks_statistic = 0.0;
  double ks_p_value = 1.0;
};

/// The fit of the values >= min of `sample` (nullopt: fewer than 2 of them, or all equal to min).
std::optional<ExponentialFit> fit_exponential(std::vector<double> sample, double min);
/// P(D_n > d) for the Kolmogorov-Smirnov statistic of n values from the
/// hypothesised distribution (asymptotic series with Stephens' finite-n factor).
double kolmogorov_smirnov_p_value(double d, std::size_t n);

struct AvalancheStats {
  std::size_t count = 0;  ///< avalanches recorded
  std::size_t used = 0;   ///< in the statistics: all but the first
  std::optional<double> mean_size, mean_size_stderr, clog_probability;
  std::optional<ExponentialFit> fit;
};

/// The statistics of the recorded avalanches, the first (which starts from
/// the settled packing, not from a broken arch) left out.
AvalancheStats avalanche_statistics(const std::vector<AvalancheRecord>& a, std::size_t fit_min_size);
/// The largest longest_pause of the avalanches (each first included; 0 for none).
double longest_pause(const std::vector<AvalancheRecord>& a);
/// The same statistics of sizes already chosen (none left out: count = used =
/// sizes.size()), e.g. those of several runs pooled (study/avalanche_study.cpp).
AvalancheStats size_statistics(const std::vector<double>& sizes, std::size_t fit_min_size);

struct AvalancheResult {
  std::vector<AvalancheRecord> avalanches;
  std::size_t unfinished_size = 0;  ///< exits after the last clog (an avalanche cut by max_time)
  double unfinished_mass = 0.0;
  std::size_t failed_unclogs = 0;   ///< breaks after which the clog held
  std::size_t reinserted = 0;       ///< particles put back at the top
  std::size_t particles_min = 0, particles_max = 0;  ///< particles simulated, over the rows after the gate opened
  std::string ended_by;             ///< "count" | "max_time"
  double quiet_time = 0.0;          ///< s, the jam.quiet_time in force (a clog: no exit for this long)
  AvalancheStats stats;
};

/// Runs the avalanche experiment: the normal run's filling and settling, then
/// the discharge with the refill, clogs broken until a.count avalanches or
/// a.max_time. `cb` as for run_silo (checkpoints are not taken; its on_jam
/// is replaced, its on_exits called after the refill of each exit event);
/// on_avalanche is called as each avalanche ends.
SiloResult run_avalanches(const SiloSpec& spec, const AvalancheSpec& a, const SiloCallbacks& cb,
                          AvalancheResult& out, const std::function<void(const AvalancheRecord&)>& on_avalanche = {});

}  // namespace wetsilo
