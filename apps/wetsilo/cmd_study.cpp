// wetsilo study CONFIG [--out DIR] [--jobs N] [--set key=value ...]
//
// Runs every (condition, xi, trial) of a jamming study on threads, or over
// MPI ranks when started by mpirun; appends each finished trial to
// trials.csv; skips the trials a previous run of the same command finished;
// writes jamming.csv, the P_J plots and report.md (docs/physics.md §6).
#include "cmd_study.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "commands.hpp"
#include "wetsilo/files/atomic_file.hpp"
#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/study/avalanche_study.hpp"
#include "wetsilo/study/study_config.hpp"
#include "wetsilo/study/study_report.hpp"
#include "wetsilo/study/mpi_runner.hpp"
#include "wetsilo/study/reuse.hpp"
#include "wetsilo/study/runner.hpp"
#include "wetsilo/study/silo_trial.hpp"
#include "wetsilo/study/trial_log.hpp"

namespace wetsilo::app {

namespace {

constexpr int kExitInterrupted = 130;

// Signal state: a handler may only touch lock-free atomics and write().
std::atomic<bool> g_stop{false};
std::atomic<int> g_signals{0};

extern "C" void on_stop_signal(int /*sig*/) {
  if (g_signals.fetch_add(1) == 0) {
    g_stop.store(true);
    static const char msg[] =
        "\nwetsilo study: stopping: no new trials; waiting for the running ones to finish (signal again to "
        "abandon them)\n";
    (void)!::write(STDERR_FILENO, msg, sizeof msg - 1);
  } else {
    static const char msg[] =
        "\nwetsilo study: abandoning the running trials; trials.csv holds every finished one: rerun the same "
        "command to resume\n";
    (void)!::write(STDERR_FILENO, msg, sizeof msg - 1);
    ::_exit(kExitInterrupted);
  }
}

class SignalGuard {
 public:
  SignalGuard() {
    g_stop.store(false);
    g_signals.store(0);
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    ::sigaction(SIGINT, &sa, &old_int_);
    ::sigaction(SIGTERM, &sa, &old_term_);
  }
  ~SignalGuard() {
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
  }
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

/// Started by mpirun/mpiexec (Open MPI, MPICH/PMI, PMIx)?
bool under_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=./,:@%") ==
                        std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string set_args(const std::vector<std::string>& set) {
  std::string out;
  for (const auto& s : set) out += " --set " + shell_quote(s);
  return out;
}

std::string hms(double s) {
  if (s < 0) return "--";
  const auto t = static_cast<long long>(s + 0.5);
  if (t >= 3600) return fmt::format("{}h{:02}m", t / 3600, (t / 60) % 60);
  if (t >= 60) return fmt::format("{}m{:02}s", t / 60, t % 60);
  return fmt::format("{}s", t);
}

/// What the trials of an output folder depend on besides their seeds: the
/// base config and each condition's overrides, and whether its samples are
/// paired (not the trial count or the xi grid, which a rerun may extend).
std::string study_key(const StudyConfig& st) {
  std::ostringstream os;
  os << "# wetsilo study key: the base config and the conditions' overrides of the trials in this folder\n";
  os << st.base << "\n";
  for (const auto& c : st.conditions) {
    os << "\n[condition." << c.name << "]\n" << c.set << "\n";
    // A paired wet condition's trials are made dry until the gate, from
    // another condition's seeds: not the fresh study's.
    if (c.dry_until_gate) os << "\"study.samples\" = \"paired\"\n";
  }
  return os.str();
}

void print_bar(const StudyProgress& p, bool tty) {
  const double frac = p.total ? static_cast<double>(p.done) / static_cast<double>(p.total) : 1.0;
  if (tty) {
    constexpr int width = 30;
    const int fill = static_cast<int>(frac * width + 0.5);
    fmt::print(stderr, "\r[{}{}] {}/{} trials  {} jammed  {} errors  {} elapsed  ETA {}   ", std::string(fill, '#'),
               std::string(width - fill, '-'), p.done, p.total, p.jammed, p.errors, hms(p.elapsed_s), hms(p.eta_s));
  } else {
    fmt::print(stderr, "study: {}/{} trials done ({:.0f} %), {} jammed, {} errors, {} elapsed, ETA {}\n", p.done,
               p.total, 100.0 * frac, p.jammed, p.errors, hms(p.elapsed_s), hms(p.eta_s));
  }
}

/// An MpiSession when mpirun started this process. False (after saying why)
/// when it did but wetsilo was built without MPI.
bool start_mpi(std::optional<MpiSession>& mpi) {
  if (!under_mpi()) return true;
  if (!mpi_available()) {
    fmt::print(stderr, "wetsilo study: started by mpirun, but wetsilo was built without MPI; run it with --jobs\n");
    return false;
  }
  int argc = 0;
  char** argv = nullptr;
  mpi.emplace(argc, argv);
  return true;
}

/// The study of opt.config after its --set overrides; nullopt for a config
/// error, which rank 0 alone prints (every rank reads the same file).
std::optional<StudyConfig> read_study(const StudyOptions& opt, bool root) {
  try {
    toml::table cfg = parse_config_file(opt.config);
    for (const auto& s : opt.set) apply_override(cfg, s);
    return read_study_config(std::move(cfg), opt.config);
  } catch (const ConfigError& e) {
    if (root) fmt::print(stderr, "wetsilo study: {}\n", e.what());
    return std::nullopt;
  }
}

/// Rank 0's check of the output folder: a folder that holds trials of another
/// study is refused; otherwise study-key.toml and config.toml are written.
/// Returns the refusal ("" to go on).
std::string prepare_output_folder(const std::filesystem::path& out, const StudyConfig& st, const std::string& command) {
  try {
    ensure_writable_dir(out);
    const std::string key = study_key(st);
    const auto key_path = out / "study-key.toml";
    if (std::filesystem::exists(out / "trials.csv") && std::filesystem::exists(key_path)) {
      std::ifstream f(key_path);
      std::stringstream ss;
      ss << f.rdbuf();
      if (ss.str() != key)
        return fmt::format(
            "{} holds trials of a study with another base config or other conditions ({} differs); give another "
            "--out, or delete the folder to start again",
            out.string(), key_path.string());
    }
    write_file_atomic(key_path, key);
    std::ostringstream os;
    os << "# wetsilo study: the config as read, after --set; command: " << command << "\n"
       << st.base << "\n\n# [study]: trials = " << st.trials << ", base seed " << st.base_seed << "\n";
    write_file_atomic(out / "config.toml", os.str());
    return "";
  } catch (const std::exception& e) {
    return e.what();
  }
}

/// The progress callback (rank 0): each finished trial's details go to
/// trial_details.csv (a shared discharge to shared_discharges.csv), a failed
/// trial is reported with the command that re-runs it, and the bar is printed
/// (every trial on a terminal, else every tenth of the study or 30 s).
ProgressFn progress_printer(const StudyOptions& opt, bool tty, TrialDetailsLog* details, AvalancheTrialLog* avalanches,
                            SharedDischargeLog* shared, const std::string& rerun_prefix) {
  return [&opt, tty, details, avalanches, shared, rerun_prefix, last_line = std::chrono::steady_clock::now(),
          last_done = std::size_t{0}](const StudyProgress& p) mutable {
    if (p.last) {
      if (p.last->result.details) details->append(p.last->spec, *p.last->result.details);
      if (shared && !p.last->result.payload.empty())
        if (const auto s = decode_shared_discharge(p.last->result.payload)) shared->append(p.last->spec, *s);
      if (avalanches && p.last->result.outcome != trial_outcome::error) {
        const auto t = decode_avalanche_trial(p.last->result.payload);
        if (!t)
          throw std::runtime_error(fmt::format(
              "trial {} returned no avalanches",
              format_trial_ref(p.last->spec.condition_name, p.last->spec.xi_index, p.last->spec.trial)));
        avalanches->append(p.last->spec, *t);
      }
      if (p.last->result.outcome == trial_outcome::error)
        fmt::print(stderr, "{}wetsilo study: trial {} failed: {}\n  re-run it alone: {} --trial {}\n", tty ? "\n" : "",
                   format_trial_ref(p.last->spec.condition_name, p.last->spec.xi_index, p.last->spec.trial),
                   p.last->result.message, rerun_prefix,
                   format_trial_ref(p.last->spec.condition_name, p.last->spec.xi_index, p.last->spec.trial));
    }
    if (opt.quiet) return;
    const auto now = std::chrono::steady_clock::now();
    const bool due = tty || p.done == p.total || now - last_line >= std::chrono::seconds(30) ||
                     (p.done - last_done) * 10 >= p.total;
    if (!due) return;
    last_line = now;
    last_done = p.done;
    print_bar(p, tty);
  };
}

/// Where a study writes, and the commands that resume it or re-run one trial.
struct StudyPaths {
  std::filesystem::path out;
  std::string command;       ///< the command line that resumes / reproduces the study
  std::string rerun_prefix;  ///< "wetsilo run CONFIG [--set ...]" for single trials
};

StudyPaths study_paths(const StudyOptions& opt) {
  StudyPaths p;
  p.out = opt.out.empty() ? std::filesystem::path("out") / std::filesystem::path(opt.config).stem()
                          : std::filesystem::path(opt.out);
  p.command =
      fmt::format("wetsilo study {}{} --out {}", shell_quote(opt.config), set_args(opt.set), shell_quote(p.out.string()));
  p.rerun_prefix = fmt::format("wetsilo run {}{}", shell_quote(opt.config), set_args(opt.set));
  return p;
}

/// Runs the trials over MPI ranks or on threads, SIGINT/SIGTERM stopping it
/// between trials; nullopt after an error, which it prints (with the rank).
std::optional<StudyRun> run_study_trials(const std::vector<TrialSpec>& specs, const TrialFn& fn,
                                         const std::filesystem::path& out, const wetsilo::RunOptions& ro, bool mpi,
                                         int rank, bool end_bar_line) {
  const SignalGuard signals;
  try {
    if (mpi) return run_trials_mpi(specs, fn, out / "trials.csv", ro);
    TrialLog log(out / "trials.csv");
    for (const auto& d : log.dropped()) fmt::print(stderr, "wetsilo study: trials.csv: dropped {} (redone)\n", d);
    return run_trials(specs, fn, log, ro);
  } catch (const std::exception& e) {
    if (end_bar_line) fmt::print(stderr, "\n");
    fmt::print(stderr, "wetsilo study: {}error: {}\n", rank == 0 ? "" : fmt::format("rank {}: ", rank), e.what());
    return std::nullopt;
  }
}

/// Every run of the study on this folder, this one appended: runs.csv holds
/// one line per invocation (trials run, wall time, workers), so that a
/// resumed study's report still gives the cost of the whole study. An I/O
/// error is a warning: the results matter more than their cost.
std::vector<StudyReportInput::Invocation> record_invocation(const std::filesystem::path& out, std::size_t ran,
                                                            double wall, std::size_t workers, const std::string& how) {
  std::vector<StudyReportInput::Invocation> history;
  try {
    const auto runs = out / "runs.csv";
    std::string text;
    if (std::ifstream f(runs); f) {
      std::stringstream ss;
      ss << f.rdbuf();
      text = ss.str();
    }
    if (text.rfind("trials_run,wall_s,workers,how\n", 0) != 0) text = "trials_run,wall_s,workers,how\n";
    text += fmt::format("{},{},{},{}\n", ran, wall, workers, how);
    write_file_atomic(runs, text);
    std::istringstream lines(text);
    std::string line;
    std::getline(lines, line);  // header
    while (std::getline(lines, line)) {
      std::istringstream f(line);
      std::string ran_s, wall_s, workers_s, how_s;
      if (!std::getline(f, ran_s, ',') || !std::getline(f, wall_s, ',') || !std::getline(f, workers_s, ',') ||
          !std::getline(f, how_s))
        continue;
      try {
        history.push_back({static_cast<std::size_t>(std::stoull(ran_s)), std::stod(wall_s),
                           static_cast<std::size_t>(std::stoull(workers_s)), how_s});
      } catch (const std::exception&) {
        // a hand-edited line: left out of the report
      }
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "wetsilo study: warning: runs.csv: {}\n", e.what());
  }
  return history;
}

/// This invocation's cost, for the report.
struct InvocationCost {
  double wall_s = 0.0;
  std::size_t workers = 1;
  std::vector<StudyReportInput::Invocation> history;  ///< runs.csv, this one last
};

/// Rank 0's files after the trials: trial_details.csv sorted, then
/// jamming.csv, the plots and report.md (an avalanche study: avalanches.csv
/// and avalanche_trials.csv sorted, avalanche_points.csv, its plots and
/// report.md). The table for stdout, or nullopt after an error (printed).
std::optional<std::string> write_results(const StudyConfig& st, const StudyRun& run,
                                         const std::vector<TrialSpec>& specs, TrialDetailsLog& details,
                                         AvalancheTrialLog* avalanches, SharedDischargeLog* shared,
                                         const StudyPaths& paths, InvocationCost cost) {
  StudyReportInput in;
  if (shared) in.shared_discharges = shared->count(specs);
  in.study = &st;
  in.records = run.records;
  for (const auto& r : run.records)
    if (auto d = details.find(r.spec)) in.details[key_of(r.spec)] = *d;
  in.total_trials = specs.size();
  in.command = paths.command;
  in.rerun_prefix = paths.rerun_prefix;
  in.wall_s = cost.wall_s;
  in.ran = run.ran;
  in.workers = cost.workers;
  in.history = std::move(cost.history);
  std::string table;
  try {
    details.rewrite(specs);
    if (shared) shared->rewrite(specs);
    if (avalanches) {
      std::map<TrialKey, AvalancheTrial> data;
      for (const auto& r : run.records)
        if (auto t = avalanches->find(r.spec)) data[key_of(r.spec)] = std::move(*t);
      avalanches->rewrite(specs);
      write_avalanche_study_outputs(paths.out, in, data);
      for (const auto& p : avalanche_points(st, run.records, data))
        table += fmt::format("  {:<20} xi = {:<6} trials = {:<4} avalanches = {:<6} <s> = {}{}  p = {}\n",
                             p.condition_name, p.xi, p.trials, p.stats.used,
                             p.stats.mean_size ? fmt::format("{:.4g}", *p.stats.mean_size) : "-",
                             p.stats.mean_size_stderr ? fmt::format(" ± {:.2g}", *p.stats.mean_size_stderr) : "",
                             p.stats.clog_probability ? fmt::format("{:.3g}", *p.stats.clog_probability) : "-");
    } else {
      write_study_outputs(paths.out, in);
      for (const auto& row : jamming_table(run.records))
        table += fmt::format("  {:<20} xi = {:<6} N = {:<4} N_J = {:<4} P_J = {:.3f} [{:.3f}, {:.3f}]\n",
                             row.condition_name, row.xi, row.n_trials, row.n_jammed, row.p_jam, row.wilson_lo,
                             row.wilson_hi);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "wetsilo study: error writing the results: {}\n", e.what());
    return std::nullopt;
  }
  return table;
}

/// The closing lines on stdout (counts, the table of the points, how to
/// re-run a trial) and the exit code: interrupted, some trials failed, or ok.
int print_summary(const StudyRun& run, std::size_t total, const StudyPaths& paths, double wall,
                  const std::string& table) {
  const std::filesystem::path& out = paths.out;
  std::size_t errors = 0;
  for (const auto& r : run.records)
    if (r.result.outcome == trial_outcome::error) ++errors;
  fmt::print("{} trials ({} resumed, {} run now in {:.0f} s{}), {} errors; results in {}\n", run.records.size(),
             run.resumed, run.ran, wall, run.ran ? fmt::format(", {:.0f} trials/hour", 3600.0 * static_cast<double>(run.ran) / wall) : "",
             errors, out.string());
  fmt::print("{}", table);
  fmt::print("re-run one trial alone: {} --trial CONDITION/XI_INDEX/TRIAL\n", paths.rerun_prefix);
  if (run.stopped) {
    fmt::print(stderr,
               "wetsilo study: interrupted: {} of {} trials done and saved in {}; resume with:\n  {}\n",
               run.records.size(), total, (out / "trials.csv").string(), paths.command);
    return kExitInterrupted;
  }
  if (errors > 0) {
    fmt::print(stderr, "wetsilo study: {} trials failed (outcome error, left out of N); see the messages above\n",
               errors);
    return kExitSimulation;
  }
  return kExitOk;
}

/// --reuse-from: the other folder's shared trials copied in (rank 0, before
/// the run). Returns the refusal ("" to go on).
std::string reuse_into(const StudyOptions& opt, const StudyConfig& st, const std::vector<TrialSpec>& specs,
                       const StudyPaths& paths) {
  if (st.avalanches) return "--reuse-from is for jamming studies (an avalanche study's trials carry more files)";
  try {
    const ReusedTrials r = reuse_trials(opt.reuse_from, paths.out, study_key(st), specs);
    if (!opt.quiet)
      fmt::print(stderr, "wetsilo study: reused {} trials of {} from {} ({} of them were here already)\n",
                 r.copied + r.already, fmt::join(r.conditions, ", "), opt.reuse_from, r.already);
    return "";
  } catch (const std::exception& e) {
    return e.what();
  }
}

}  // namespace

CLI::App* add_study_command(CLI::App& app, StudyOptions& opt) {
  CLI::App* c = app.add_subcommand(
      "study", "jamming-probability study: N trials per (condition, xi), P_J with Wilson intervals, plots, report");
  c->add_option("config", opt.config, "study config: a silo config plus [study] (e.g. examples/paper/study-quick.toml)")
      ->required();
  c->add_option("--out,-o", opt.out, "output folder (default: out/<config name>); rerun to resume");
  c->add_option("--jobs,-j", opt.jobs, "trials run at once (default: hardware threads; under mpirun: one per rank)");
  c->add_option("--set", opt.set, "override a config key, study.* included: --set study.trials=20 (repeatable)");
  c->add_flag("--quiet,-q", opt.quiet, "no progress output");
  c->add_option("--reuse-from", opt.reuse_from,
                "copy in first the finished trials of another study's folder that this study would run: the same "
                "base config and seed, a condition of the same name and overrides (e.g. Fig. 8's poly-dry from "
                "results/paper/fig7)");
  return c;
}

std::string& run_trial_option() {
  static std::string trial;
  return trial;
}

toml::table study_trial_config(toml::table cfg, const std::string& source, const std::string& trial,
                               std::string* what) {
  const StudyConfig st = read_study_config(std::move(cfg), source);
  ResolvedTrial r = resolve_trial(st, parse_trial_ref(trial));
  if (what)
    *what = fmt::format("trial {} of study '{}': condition {}, xi = {}, D = {} m, seed {}", trial, st.title,
                        r.spec.condition_name, r.spec.xi, outlet_width(st.conditions[r.spec.condition], r.spec.xi),
                        r.spec.seed);
  return std::move(r.table);
}

int study_command(const StudyOptions& opt) {
  // MPI first: every rank reads the same config and builds the same trials.
  std::optional<MpiSession> mpi;
  if (!start_mpi(mpi)) return kExitFailure;
  const int rank = mpi ? mpi->rank() : 0;
  const int ranks = mpi ? mpi->size() : 1;
  const bool root = rank == 0;
  const bool mpi_workers = mpi && ranks > 1;

  const std::optional<StudyConfig> study = read_study(opt, root);
  if (!study) return kExitConfig;
  const StudyConfig& st = *study;
  const std::vector<TrialSpec> specs = make_trial_specs(st);
  const TrialFn fn = st.avalanches ? make_avalanche_trial_fn(st) : make_silo_trial_fn(st);
  const StudyPaths paths = study_paths(opt);

  // Rank 0 checks the folder; on a refusal it still takes part in one
  // collective call (with no trials, so that every rank throws) to release
  // the workers.
  // --reuse-from copies the other folder's shared trials in before the run.
  std::string refusal = root ? prepare_output_folder(paths.out, st, paths.command) : "";
  if (root && refusal.empty() && !opt.reuse_from.empty()) refusal = reuse_into(opt, st, specs, paths);
  if (!refusal.empty()) {
    fmt::print(stderr, "wetsilo study: {}\n", refusal);
    if (mpi_workers) {
      try {
        (void)run_trials_mpi({}, fn, paths.out / "trials.csv");
      } catch (const std::exception&) {
      }
    }
    return kExitFailure;
  }

  const bool tty = ::isatty(STDERR_FILENO) != 0;
  const std::size_t jobs = opt.jobs == 0 ? std::max(1U, std::thread::hardware_concurrency()) : opt.jobs;
  const std::size_t workers = mpi_workers ? static_cast<std::size_t>(ranks - 1) : jobs;
  const std::string how = mpi_workers ? "MPI worker ranks" : "threads";
  if (root && !opt.quiet)
    fmt::print(stderr, "wetsilo study '{}': {} conditions, {} (condition, xi) points x {} {}trials = {} trials on {} {}; "
               "results in {}\n",
               st.title, st.conditions.size(), specs.size() / st.trials, st.trials, st.avalanches ? "avalanche " : "",
               specs.size(), workers, how, paths.out.string());

  std::optional<TrialDetailsLog> details;
  std::optional<AvalancheTrialLog> avalanches;
  std::optional<SharedDischargeLog> shared;
  try {
    if (root) details.emplace(paths.out / "trial_details.csv");
    if (root && st.avalanches) avalanches.emplace(paths.out);
    if (root && st.paired && st.share_discharges) shared.emplace(paths.out / "shared_discharges.csv");
  } catch (const std::exception& e) {
    fmt::print(stderr, "wetsilo study: error: {}\n", e.what());
    return kExitFailure;
  }
  AvalancheTrialLog* aval = avalanches ? &*avalanches : nullptr;
  const auto start = std::chrono::steady_clock::now();
  wetsilo::RunOptions ro;
  ro.jobs = jobs;
  ro.stop = &g_stop;
  ro.progress = progress_printer(opt, tty, details ? &*details : nullptr, aval, shared ? &*shared : nullptr,
                                 paths.rerun_prefix);
  // A trial whose avalanches were not saved (a crash after its trials.csv line) runs again.
  if (aval) ro.is_saved = [aval](const TrialSpec& s, const TrialResult&) { return aval->find(s).has_value(); };
  use_paired_samples(st, ro);  // study.samples = "paired": one sample for the trials that share it
  const std::optional<StudyRun> run =
      run_study_trials(specs, fn, paths.out, ro, mpi.has_value(), rank, tty && !opt.quiet);
  if (!run) return kExitFailure;
  if (!root) return kExitOk;
  if (tty && !opt.quiet) fmt::print(stderr, "\n");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const std::vector<StudyReportInput::Invocation> history = record_invocation(paths.out, run->ran, wall, workers, how);
  const auto table =
      write_results(st, *run, specs, *details, aval, shared ? &*shared : nullptr, paths, {wall, workers, history});
  if (!table) return kExitFailure;
  return print_summary(*run, specs.size(), paths, wall, *table);
}

}  // namespace wetsilo::app
