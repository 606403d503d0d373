#include "wetsilo/study/mpi_runner.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <exception>
#include <limits>
#include <stdexcept>
#include <thread>
#include <type_traits>
#include <utility>

#include "wetsilo/core/binary_io.hpp"
#include "wetsilo/core/rng.hpp"
#include "wetsilo/study/seeds.hpp"

#ifdef WETSILO_HAVE_MPI
// C bindings only: Open MPI's mpi.h otherwise pulls in its deprecated C++
// bindings, which need libmpi_cxx (not linked by MPI::MPI_C).
#ifndef OMPI_SKIP_MPICXX
#define OMPI_SKIP_MPICXX 1
#endif
#ifndef MPICH_SKIP_MPICXX
#define MPICH_SKIP_MPICXX 1
#endif
#include <mpi.h>
#endif

namespace wetsilo {

namespace {

/// Longest error text sent back: a trial's message is a report, not a log.
constexpr std::size_t kMaxMessage = 65536;

/// The fields of TrialDetails in wire order, one list for writing and reading.
template <class Details, class Field>
void each_detail(Details& d, Field&& field) {
  field(d.mean_radius);
  field(d.outlet_width);
  field(d.settled);
  field(d.fill_height);
  field(d.porosity);
  field(d.p1_peak_fill);
  field(d.p1_peak_settle);
  field(d.p1_peak_discharge);
}

/// A flag is one byte, 0 or 1 (a bool's bytes are the compiler's business).
void put_flag(BinaryWriter& w, bool b) { w.put<std::uint8_t>(b ? 1 : 0); }

/// Anything but 0 or 1 is a foreign message.
bool get_flag(BinaryReader& r) {
  const auto b = r.get<std::uint8_t>();
  if (b > 1) throw std::runtime_error("not a flag");
  return b == 1;
}

void put_details(BinaryWriter& w, const TrialDetails& d) {
  each_detail(d, [&](const auto& v) {
    if constexpr (std::is_same_v<std::decay_t<decltype(v)>, bool>)
      put_flag(w, v);
    else
      w.put(v);
  });
}

TrialDetails get_details(BinaryReader& r) {
  TrialDetails d;
  each_detail(d, [&](auto& v) {
    if constexpr (std::is_same_v<std::decay_t<decltype(v)>, bool>)
      v = get_flag(r);
    else
      r.get(v);
  });
  return d;
}

}  // namespace

std::string encode_trial_result(std::uint64_t spec_index, const TrialResult& r) {
  BinaryWriter w;
  w.put(spec_index);
  w.put<std::uint64_t>(r.particles_discharged);
  w.put<std::uint64_t>(r.arch_size);
  w.put(r.time_s);
  w.put(r.wall_s);
  w.put_string(r.outcome);
  w.put_string(r.message.size() > kMaxMessage ? std::string_view(r.message).substr(0, kMaxMessage)
                                              : std::string_view(r.message));
  put_flag(w, r.details.has_value());
  if (r.details) put_details(w, *r.details);
  w.put_string(r.payload);
  return w.take();
}

std::optional<std::pair<std::uint64_t, TrialResult>> decode_trial_result(std::string_view bytes) {
  BinaryReader rd(bytes);
  std::uint64_t index = 0;
  TrialResult r;
  try {
    rd.get(index);
    r.particles_discharged = static_cast<std::size_t>(rd.get<std::uint64_t>());
    r.arch_size = static_cast<std::size_t>(rd.get<std::uint64_t>());
    rd.get(r.time_s);
    rd.get(r.wall_s);
    r.outcome = rd.get_string();
    r.message = rd.get_string();
    if (get_flag(rd)) r.details = get_details(rd);
    r.payload = rd.get_string();
  } catch (const std::runtime_error&) {
    return std::nullopt;  // truncated, or a bad flag
  }
  if (!rd.at_end() || !is_valid_outcome(r.outcome)) return std::nullopt;
  return std::pair{index, std::move(r)};
}

std::uint64_t fingerprint_specs(const std::vector<TrialSpec>& specs) {
  std::uint64_t h = fnv1a_64("wetsilo-specs");
  h = mix_seed(h, specs.size());
  for (const auto& s : specs) {
    h = mix_seed(h, s.condition);
    h = mix_seed(h, fnv1a_64(s.condition_name));
    h = mix_seed(h, s.xi_index);
    h = mix_seed(h, std::bit_cast<std::uint64_t>(s.xi));
    h = mix_seed(h, s.trial);
    h = mix_seed(h, s.seed);
  }
  return h;
}

#ifndef WETSILO_HAVE_MPI

namespace {
[[noreturn]] void no_mpi() {
  throw std::runtime_error(
      "wetsilo was built without MPI (no MPI C library "
      "was found when it was configured): install an MPI "
      "(e.g. libopenmpi-dev) and rebuild, or run the "
      "study with threads (--jobs)");
}
}  // namespace

bool mpi_available() { return false; }
MpiSession::MpiSession(int& /*argc*/, char**& /*argv*/) { no_mpi(); }
MpiSession::~MpiSession() = default;
StudyRun run_trials_mpi(const std::vector<TrialSpec>& /*specs*/, const TrialFn& /*fn*/,
                        const std::filesystem::path& /*log_path*/, const RunOptions& /*opts*/) {
  no_mpi();
}

#else

namespace {

constexpr int tag_ready = 1;   // worker -> master, no payload: give me work
constexpr int tag_result = 2;  // worker -> master, encoded result
constexpr int tag_work = 3;    // master -> worker, one u64 spec index
constexpr int tag_stop = 4;    // master -> worker, no payload: no more work
constexpr int tag_status = 5;  // master -> all, after setup: 0 ok, else error text

void check_mpi(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(fmt::format("MPI call {} failed (code {})", what, rc));
}

int to_int(std::size_t n) {
  if (n > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw std::runtime_error("MPI message too large");
  }
  return static_cast<int>(n);
}

void send_bytes(const std::string& bytes, int dest, int tag) {
  check_mpi(MPI_Send(bytes.data(), to_int(bytes.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD), "MPI_Send");
}

/// Receives a whole message matched by (source, tag) after a probe.
std::string recv_bytes(const MPI_Status& st) {
  int count = 0;
  check_mpi(MPI_Get_count(&st, MPI_BYTE, &count), "MPI_Get_count");
  std::string buf(static_cast<std::size_t>(count), '\0');
  check_mpi(MPI_Recv(buf.data(), count, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
            "MPI_Recv");
  return buf;
}

/// Blocking probe that sleeps between polls: Open MPI's MPI_Probe spins a
/// core at 100 %, which an oversubscribed master would steal from a worker.
MPI_Status probe_politely(int source) {
  MPI_Status st;
  int flag = 0;
  auto nap = std::chrono::microseconds(50);
  for (;;) {
    check_mpi(MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st), "MPI_Iprobe");
    if (flag != 0) return st;
    std::this_thread::sleep_for(nap);
    nap = std::min(nap * 2, std::chrono::microseconds(5000));
  }
}

/// Rank 0's setup result, broadcast so that an error throws on every rank
/// instead of leaving the workers waiting.
void share_status(int rank, int size, const std::string& error) {
  if (rank == 0) {
    for (int r = 1; r < size; ++r) send_bytes(error, r, tag_status);
    if (!error.empty()) throw std::runtime_error(error);
  } else {
    const std::string got = recv_bytes(probe_politely(0));
    if (!got.empty()) throw std::runtime_error(fmt::format("rank 0: {}", got));
  }
}

StudyRun run_worker(const std::vector<TrialSpec>& specs, const TrialFn& fn, const RunOptions& opts) {
  StudyRun run;
  check_mpi(MPI_Send(nullptr, 0, MPI_BYTE, 0, tag_ready, MPI_COMM_WORLD), "MPI_Send");
  for (;;) {
    const MPI_Status st = probe_politely(0);
    const std::string msg = recv_bytes(st);
    if (st.MPI_TAG == tag_stop) return run;
    // A unit: u64 count, then that many u64 spec indices.
    std::vector<std::size_t> unit;
    bool ok = st.MPI_TAG == tag_work && msg.size() >= sizeof(std::uint64_t);
    if (ok) {
      BinaryReader r(msg);
      const auto n = r.get<std::uint64_t>();
      ok = n > 0 && msg.size() == (n + 1) * sizeof(std::uint64_t);
      for (std::uint64_t k = 0; ok && k < n; ++k) {
        const auto index = r.get<std::uint64_t>();
        ok = index < specs.size();
        unit.push_back(static_cast<std::size_t>(index));
      }
    }
    if (!ok) throw std::runtime_error(fmt::format("MPI worker: unexpected message (tag {})", st.MPI_TAG));
    std::vector<TrialRecord> records = run_unit(fn, opts, specs, unit);
    for (std::size_t k = 0; k < unit.size(); ++k) {
      ++run.ran;
      send_bytes(encode_trial_result(unit[k], records[k].result), 0, tag_result);
    }
  }
}

StudyRun run_master(const std::vector<TrialSpec>& specs, TrialLog& log, const RunOptions& opts, int size) {
  StudyRun run;
  const std::vector<std::size_t> pending = split_logged(specs, log, opts, run);
  const std::vector<std::vector<std::size_t>> units = make_units(specs, pending, opts);
  ProgressMeter meter(specs.size(), run.records);

  std::size_t next = 0;
  // Per rank, the trials of its unit whose results have not come back yet.
  std::vector<std::vector<std::size_t>> assigned(static_cast<std::size_t>(size));
  std::exception_ptr fatal;
  int active = size - 1;
  while (active > 0) {
    const MPI_Status st = probe_politely(MPI_ANY_SOURCE);
    const std::string msg = recv_bytes(st);
    const int src = st.MPI_SOURCE;
    const auto slot = static_cast<std::size_t>(src);
    if (st.MPI_TAG == tag_result) {
      auto decoded = decode_trial_result(msg);
      std::vector<std::size_t>& mine = assigned[slot];
      const auto at = decoded ? std::find(mine.begin(), mine.end(), decoded->first) : mine.end();
      if (at == mine.end()) {
        if (!fatal) {
          fatal = std::make_exception_ptr(
              std::runtime_error(fmt::format("MPI master: malformed or unexpected result from rank {}", src)));
        }
      } else if (!fatal) {
        try {
          keep_finished(TrialRecord{specs[decoded->first], std::move(decoded->second)}, log, run, meter, opts);
        } catch (...) {
          fatal = std::current_exception();
        }
      }
      if (at != mine.end()) mine.erase(at);
      else mine.clear();  // malformed: fatal is set; the rank is stopped below
      if (!mine.empty()) continue;  // the rest of its unit is still coming
    } else if (st.MPI_TAG != tag_ready) {
      if (!fatal) {
        fatal = std::make_exception_ptr(
            std::runtime_error(fmt::format("MPI master: unexpected tag {} from rank {}", st.MPI_TAG, src)));
      }
    }
    const bool stopping = fatal || (opts.stop != nullptr && opts.stop->load());
    if (!stopping && next < units.size()) {
      const std::vector<std::size_t>& unit = units[next++];
      assigned[slot] = unit;
      BinaryWriter work;
      work.put<std::uint64_t>(unit.size());
      for (const std::size_t index : unit) work.put<std::uint64_t>(index);
      send_bytes(work.bytes(), src, tag_work);
    } else {
      check_mpi(MPI_Send(nullptr, 0, MPI_BYTE, src, tag_stop, MPI_COMM_WORLD), "MPI_Send");
      --active;
    }
  }
  if (fatal) std::rethrow_exception(fatal);
  run.not_run = pending.size() - run.ran;
  run.stopped = run.not_run > 0;
  sort_canonical(run.records);
  if (opts.rewrite_sorted) log.rewrite(run.records);
  return run;
}

}  // namespace

bool mpi_available() { return true; }

MpiSession::MpiSession(int& argc, char**& argv) {
  int initialised = 0;
  check_mpi(MPI_Initialized(&initialised), "MPI_Initialized");
  if (initialised == 0) {
    int provided = 0;
    check_mpi(MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
    owns_ = true;
  }
  check_mpi(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
  check_mpi(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
}

MpiSession::~MpiSession() {
  if (!owns_) return;
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (finalised == 0) MPI_Finalize();
}

StudyRun run_trials_mpi(const std::vector<TrialSpec>& specs, const TrialFn& fn, const std::filesystem::path& log_path,
                        const RunOptions& opts) {
  int initialised = 0;
  check_mpi(MPI_Initialized(&initialised), "MPI_Initialized");
  if (initialised == 0) throw std::runtime_error("run_trials_mpi: MPI is not initialised (create an MpiSession)");
  int rank = 0;
  int size = 1;
  check_mpi(MPI_Comm_rank(MPI_COMM_WORLD, &rank), "MPI_Comm_rank");
  check_mpi(MPI_Comm_size(MPI_COMM_WORLD, &size), "MPI_Comm_size");

  // Every rank must hold the same study, or indices would mean different
  // trials.
  const std::uint64_t mine = fingerprint_specs(specs);
  std::uint64_t lo = 0;
  std::uint64_t hi = 0;
  check_mpi(MPI_Allreduce(&mine, &lo, 1, MPI_UINT64_T, MPI_MIN, MPI_COMM_WORLD), "MPI_Allreduce");
  check_mpi(MPI_Allreduce(&mine, &hi, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce");
  if (lo != hi) throw std::runtime_error("run_trials_mpi: the ranks were given different trial lists");

  if (size == 1) {
    TrialLog log(log_path);
    return run_trials(specs, fn, log, opts);
  }

  std::optional<TrialLog> log;
  std::string error;
  if (rank == 0) {
    try {
      check_trial_specs(specs);
      log.emplace(log_path);
      (void)log->resume(specs,
                        opts.retry_errors);  // seed mismatch is a setup error
    } catch (const std::exception& e) {
      error = e.what();
      if (error.empty()) error = "setup failed";
    }
  }
  share_status(rank, size, error);
  return rank == 0 ? run_master(specs, *log, opts, size) : run_worker(specs, fn, opts);
}

#endif

}  // namespace wetsilo
