// Checks run_trials_mpi against run_trials with one thread:
//   mpirun --allow-run-as-root --oversubscribe -np 3 wetsilo_mpi_check OUT_DIR
// 1. the fake study over MPI (rank 0 dispatches, the others run trials);
// 2. the same study with run_trials(jobs = 1) on rank 0: records and the
//    final trials.csv must match (wall_s aside);
// 3. a crash is simulated by cutting the MPI trials.csv mid-row, and the MPI
//    study is resumed: only the missing trials run, the file ends identical.
// Exits 0 on success on every rank; rank 0 exits 1 on a mismatch.
// C bindings only: Open MPI's mpi.h otherwise pulls in its deprecated C++
// bindings, which need libmpi_cxx (not linked by MPI::MPI_C).
#ifndef OMPI_SKIP_MPICXX
#define OMPI_SKIP_MPICXX 1
#endif
#ifndef MPICH_SKIP_MPICXX
#define MPICH_SKIP_MPICXX 1
#endif
#include <fmt/format.h>
#include <mpi.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "test_study_fake_trial.hpp"
#include "wetsilo/study/mpi_runner.hpp"
#include "wetsilo/study/statistics.hpp"

namespace {

using namespace wetsilo;

bool same(const std::vector<TrialRecord>& a, const std::vector<TrialRecord>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto& x = a[i];
    const auto& y = b[i];
    if (key_of(x.spec) != key_of(y.spec) || x.spec.seed != y.spec.seed || x.result.outcome != y.result.outcome ||
        x.result.particles_discharged != y.result.particles_discharged || x.result.time_s != y.result.time_s ||
        x.result.arch_size != y.result.arch_size) {
      return false;
    }
  }
  return true;
}

int check(bool ok, const char* what) {
  std::printf("[rank 0] %-58s %s\n", what, ok ? "ok" : "MISMATCH");
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  MpiSession mpi(argc, argv);
  if (argc < 2) {
    if (mpi.rank() == 0) std::fprintf(stderr, "usage: wetsilo_mpi_check OUT_DIR\n");
    return 2;
  }
  const std::filesystem::path out = argv[1];
  const auto mpi_log = out / "mpi" / "trials.csv";
  const auto ref_log = out / "ref" / "trials.csv";
  if (mpi.rank() == 0) {
    std::filesystem::remove_all(out);
    std::filesystem::create_directories(out / "mpi");
    std::filesystem::create_directories(out / "ref");
  }
  const auto specs = test::fake_specs(42, 8);  // 48 trials

  int failures = 0;
  const StudyRun run = run_trials_mpi(specs, test::fake_trial, mpi_log);
  unsigned long ran = run.ran;
  std::vector<unsigned long> per_rank(static_cast<std::size_t>(mpi.size()));
  MPI_Gather(&ran, 1, MPI_UNSIGNED_LONG, per_rank.data(), 1, MPI_UNSIGNED_LONG, 0, MPI_COMM_WORLD);

  std::size_t cut_rows = 0;
  if (mpi.rank() == 0) {
    std::string counts;
    for (std::size_t r = 1; r < per_rank.size(); ++r) counts += fmt::format(" {}", per_rank[r]);
    std::printf("[rank 0] %d ranks; %lu trials finished; run by worker ranks:%s\n", mpi.size(), per_rank[0],
                mpi.size() == 1 ? " (none: rank 0 ran them)" : counts.c_str());
    write_jamming_csv(out / "mpi" / "jamming.csv", jamming_table(run.records));

    TrialLog log(ref_log);
    const StudyRun ref = run_trials(specs, test::fake_trial, log, RunOptions{});
    write_jamming_csv(out / "ref" / "jamming.csv", jamming_table(ref.records));
    failures += check(same(run.records, ref.records), "records equal run_trials(jobs=1)");
    failures += check(
        test::lines_without_wall_s(test::read_text(mpi_log)) == test::lines_without_wall_s(test::read_text(ref_log)),
        "trials.csv equals jobs=1 (wall_s aside)");
    failures += check(test::read_text(out / "mpi" / "jamming.csv") == test::read_text(out / "ref" / "jamming.csv"),
                      "jamming.csv identical");

    // Crash after 20 rows, in the middle of the 21st.
    const std::string text = test::read_text(mpi_log);
    std::size_t pos = 0;
    for (int nl = 0; nl < 21; ++nl) pos = text.find('\n', pos) + 1;
    cut_rows = 20;
    std::ofstream(mpi_log, std::ios::binary | std::ios::trunc) << text.substr(0, pos + 9);
  }
  const StudyRun resumed = run_trials_mpi(specs, test::fake_trial, mpi_log);
  if (mpi.rank() == 0) {
    failures += check(resumed.resumed == cut_rows && resumed.ran == specs.size() - cut_rows,
                      "resume after a torn row runs only the missing trials");
    failures += check(same(resumed.records, run.records), "resumed records equal the first run");
    failures += check(
        test::lines_without_wall_s(test::read_text(mpi_log)) == test::lines_without_wall_s(test::read_text(ref_log)),
        "resumed trials.csv equals jobs=1 (wall_s aside)");
    std::printf("[rank 0] %s\n", failures == 0 ? "PASS" : "FAIL");
  }
  return failures == 0 ? 0 : 1;
}
