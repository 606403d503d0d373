// Jamming statistics (docs/physics.md §6): P_J = N_J / N with a 95 % Wilson score
// interval (Wilson 1927; Newcombe 1998, Stat. Med. 17:857, method 3):
//   p = k/n,  c = (p + z^2/2n) / (1 + z^2/n),
//   h = z sqrt(p(1-p)/n + z^2/4n^2) / (1 + z^2/n),   interval = [c-h, c+h].
// Chosen over the normal (Wald) interval because it stays inside [0, 1] and
// keeps its coverage at P_J near 0 or 1, where jamming curves spend most ξ.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "wetsilo/study/trial.hpp"

namespace wetsilo {

/// Two-sided 95 % normal quantile, Phi^-1(0.975).
inline constexpr double wilson_z95 = 1.959963984540054;

struct Interval {
  double lo = 0.0;
  double hi = 1.0;
};

/// Wilson score interval for k successes in n trials. n == 0 gives [0, 1]
/// (nothing is known). Throws std::invalid_argument if k > n or z <= 0.
Interval wilson_interval(std::size_t k, std::size_t n, double z = wilson_z95);

/// One (condition, xi) row of a jamming study.
/// n_trials counts the trials that ran to a physical end (discharged, jammed
/// or timeout); failed trials (outcome "error") are left out of N and counted
/// in n_error, so a crash never reads as "did not jam".
struct JammingRow {
  std::size_t condition = 0;
  std::string condition_name;
  std::size_t xi_index = 0;
  double xi = 0.0;
  std::size_t n_trials = 0;  ///< N
  std::size_t n_jammed = 0;  ///< N_J
  double p_jam = 0.0;        ///< N_J / N (0 when N == 0)
  double wilson_lo = 0.0;
  double wilson_hi = 1.0;
  std::size_t n_timeout = 0;  ///< included in N, not in N_J
  std::size_t n_error = 0;    ///< not in N
};

/// Groups records by (condition, xi_index), rows in that order.
std::vector<JammingRow> jamming_table(const std::vector<TrialRecord>& records);

/// Header:
/// condition,xi,n_trials,n_jammed,p_jam,wilson_lo,wilson_hi,n_timeout,n_error
/// Written to a temporary file in the same directory, fsync'd, then renamed
/// over path, so a reader never sees half a table. Throws std::runtime_error.
void write_jamming_csv(const std::filesystem::path& path, const std::vector<JammingRow>& rows);
/// The rows of a jamming.csv (condition names and xi as written; `condition`
/// and `xi_index` are 0). Throws std::runtime_error naming the file and the
/// line for a file that cannot be read, another header or a bad row.
std::vector<JammingRow> read_jamming_csv(const std::filesystem::path& path);

/// Writes text to path atomically (temp file + fsync + rename + directory
/// fsync). Shared by the trial log's sorted rewrite.
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

}  // namespace wetsilo
