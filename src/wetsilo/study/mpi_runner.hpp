// Runs the trials of a study over MPI ranks, with the contract of run_trials
// (runner.hpp): same skipping of logged trials, same records in the same
// canonical order whatever the rank count.
//
// Rank 0 is the master: it alone opens and writes trials.csv, and hands out
// one trial index at a time to whichever worker asks (trials differ in
// length, so a fixed split would leave ranks idle). Workers run the trial and
// send the result back; the master appends it to the log. With one rank, the
// master runs the study itself with run_trials (opts.jobs threads). With
// several, the master only dispatches and opts.jobs is not used: start one
// rank per core. The trial callback must not call MPI itself.
//
// Built without MPI (no WETSILO_HAVE_MPI), mpi_available() is false and the
// functions below throw std::runtime_error saying so.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "wetsilo/study/runner.hpp"

namespace wetsilo {

/// True when wetsilo was built with MPI.
bool mpi_available();

/// Initialises MPI for its lifetime (MPI_Init_thread, MPI_THREAD_FUNNELED)
/// unless it is already initialised, and finalises only what it initialised.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  bool owns_ = false;
  int rank_ = 0;
  int size_ = 1;
};

/// Collective over MPI_COMM_WORLD: every rank calls it with the same specs
/// (checked by a fingerprint; a mismatch throws on every rank). Rank 0 opens
/// log_path as a TrialLog and returns the full StudyRun (its `ran` counts the
/// trials finished in this call, whichever rank ran them); other ranks return
/// a StudyRun with only `ran` (the trials that rank ran) filled. opts.stop and
/// opts.progress are used on rank 0. An error that rank 0 meets (log header,
/// bad specs, I/O) is thrown on every rank, after the workers are released.
StudyRun run_trials_mpi(const std::vector<TrialSpec>& specs, const TrialFn& fn, const std::filesystem::path& log_path,
                        const RunOptions& opts = {});

// The wire format of a result (exposed for tests), written with
// core/binary_io.hpp (fixed widths, host byte order: every rank runs the same
// build on the same kind of machine):
//   u64 spec_index, u64 particles_discharged, u64 arch_size,
//   f64 time_s, f64 wall_s (IEEE bits), u64 n + outcome, u64 n + message
//   (at most 64 KiB of it), u8 has_details (0 or 1), then if 1 the
//   TrialDetails in declaration order (f64 each, settled as u8 0 or 1),
//   then u64 n + payload.
std::string encode_trial_result(std::uint64_t spec_index, const TrialResult& result);
/// nullopt if the bytes are not a whole, well-formed message.
std::optional<std::pair<std::uint64_t, TrialResult>> decode_trial_result(std::string_view bytes);

/// Order-sensitive hash of every field of every spec (ranks compare it).
std::uint64_t fingerprint_specs(const std::vector<TrialSpec>& specs);

}  // namespace wetsilo
