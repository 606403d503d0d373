// A jamming study's results (docs/physics.md §6; paper 3.2, Figs. 7-8): jamming.csv,
// the P_J vs xi plots with Wilson bars, and report.md, which states each of
// the paper's conclusions (a)-(d) with the measured numbers and whether the
// data support it at 95 %.
//
// Statistics used in report.md:
//  - P_J differences (c, d): Cochran-Mantel-Haenszel test stratified by xi
//    (the two conditions share the xi grid; each xi a 2x2 table jammed/not),
//    z = sum(a_k - E a_k) / sqrt(sum Var a_k), one-sided p = 1 - Phi(z);
//    plus how many xi have non-overlapping 95 % Wilson intervals.
//  - The phase of the bottom-probe peak (a): the fraction of trials whose
//    discharge peak exceeds their filling-and-settling peak (and, second
//    reading, their settling-only peak), with its Wilson interval; supported
//    if the interval's lower bound is above 1/2.
//  - Dry vs wet peak pressure (b): Welch's z on the per-trial discharge peaks
//    pooled over xi, one-sided.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "wetsilo/study/study_config.hpp"
#include "wetsilo/study/silo_trial.hpp"
#include "wetsilo/study/statistics.hpp"

namespace wetsilo {

struct StudyReportInput {
  const StudyConfig* study = nullptr;
  std::vector<TrialRecord> records;  ///< canonical order
  std::map<TrialKey, TrialDetails> details;
  std::size_t total_trials = 0;      ///< of the study (records may be fewer if interrupted)
  std::string command;               ///< the command line that resumes / reproduces the study
  std::string rerun_prefix;          ///< "wetsilo run CONFIG [--set ...]" for single trials
  double wall_s = 0.0;               ///< this invocation's wall time
  std::size_t ran = 0;               ///< trials run by this invocation
  std::size_t workers = 1;           ///< threads or MPI ranks that ran trials
  /// Every invocation of the study on this folder (runs.csv), this one last.
  struct Invocation {
    std::size_t ran = 0;
    double wall_s = 0.0;
    std::size_t workers = 1;
    std::string how;  ///< "threads" or "MPI worker ranks"
  };
  std::vector<Invocation> history;
  /// With study.share_discharges: the trials of shared_discharges.csv
  /// (docs/studies.md §3b); nullopt when the study does not share.
  std::optional<std::size_t> shared_discharges;
};

/// One-sided Fisher exact p of "b jams more than a" at one xi: P(X >= j_b)
/// for X hypergeometric (j_a + j_b jams among n_a + n_b trials, n_b drawn).
double fisher_greater(std::size_t j_b, std::size_t n_b, std::size_t j_a, std::size_t n_a);

/// The two conditions at one shared xi.
struct XiComparison {
  double xi = 0.0;
  std::size_t j_a = 0, n_a = 0, j_b = 0, n_b = 0;
  double p_greater = 1.0;  ///< one-sided Fisher p of b > a
  double p_less = 1.0;     ///< one-sided Fisher p of b < a
};

/// One-sided CMH z for "P_J(b) > P_J(a)" stratified by xi; rows of both conditions.
struct ProportionComparison {
  double pooled_a = 0.0, pooled_b = 0.0;  ///< sum N_J / sum N over the shared xi
  std::size_t n_a = 0, n_b = 0, j_a = 0, j_b = 0;
  std::size_t strata = 0;       ///< shared xi with trials in both
  std::size_t separated_up = 0; ///< xi where b's Wilson interval lies above a's
  std::size_t separated_down = 0;
  double z = 0.0;               ///< > 0: b jams more
  double p_greater = 1.0;       ///< one-sided p of "b > a"
  double p_two_sided = 1.0;
  std::vector<XiComparison> per_xi;  ///< each shared xi (the CMH pools them; a per-xi test shows opposite signs)
};
ProportionComparison compare_jamming(const std::vector<JammingRow>& a, const std::vector<JammingRow>& b);

/// Standard normal CDF.
double normal_cdf(double z);

/// report.md's opening, as both kinds of study write it: the title, the
/// command, the counts, the cost, the seed, the notes, and the conditions.
std::string report_preamble(const StudyReportInput& in);

/// Writes jamming.csv, jamming.png (every condition), jamming-MODEL.png for
/// each wet model (its conditions and the matching dry ones: jamming-bond.png
/// is the paper's Fig. 7, jamming-bridge_linear.png its Fig. 8), and
/// report.md into dir. Returns the files written.
std::vector<std::filesystem::path> write_study_outputs(const std::filesystem::path& dir, const StudyReportInput& in);

}  // namespace wetsilo
