// wetsilo run CONFIG [--out DIR] [--set key=value ...]
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "cmd_study.hpp"
#include "commands.hpp"
#include "wetsilo/core/stop_flag.hpp"
#include "wetsilo/files/atomic_file.hpp"
#include "wetsilo/files/checkpoint_file.hpp"
#include "wetsilo/config/avalanche_config.hpp"
#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/files/avalanche_results.hpp"
#include "wetsilo/files/results.hpp"
#include "wetsilo/pictures/run_pictures.hpp"
#include "wetsilo/config/silo_config.hpp"
#include "wetsilo/silo/avalanche.hpp"
#include "wetsilo/silo/experiment.hpp"

namespace wetsilo::app {

CLI::App* add_run_command(CLI::App& app, RunOptions& opt) {
  CLI::App* run = app.add_subcommand("run", "run one silo experiment: fill, settle, open the gate, discharge");
  run->add_option("config", opt.config, "TOML config file (e.g. examples/paper/dry.toml; not with --resume)");
  run->add_option("--out,-o", opt.out, "output folder (default: out/<config name>)");
  run->add_option("--set", opt.set, "override a config key: --set silo.outlet_width=0.008 (repeatable)");
  run->add_flag("--quiet,-q", opt.quiet, "no progress output");
  run->add_option("--trial", run_trial_option(),
                  "with a study config: run its trial CONDITION/XI_INDEX/TRIAL alone (give the study's --set too)");
  run->add_option("--checkpoint-every", opt.checkpoint_every,
                  "write the complete run state to OUT/checkpoint.bin every T simulated seconds (and on SIGINT/SIGTERM)")
      ->check(CLI::PositiveNumber);
  run->add_option("--resume", opt.resume,
                  "continue the stopped run in folder DIR from DIR/checkpoint.bin (its config.resolved.toml is the config)");
  run->add_option("--stop-at", opt.stop_at, "for tests: stop at simulated time T as if SIGTERM had come")
      ->check(CLI::PositiveNumber)
      ->group("");
  return run;
}

namespace {

std::string resolved_toml(const ConfigReader& r) {
  std::ostringstream os;
  os << "# wetsilo: every value this run used, defaults included\n" << r.resolved() << "\n";
  return os.str();
}

/// The steps of `wetsilo run` over the state they share, in the order run()
/// takes them (docs/architecture.md §2, "One run"). A step that ends the
/// command returns its exit code, having said why; nullopt: go on.
struct RunCommand {
  using Exit = std::optional<int>;

  RunOptions opt;
  Checkpoint resume;  // with --resume: the stopped run's input and state
  SiloSpec spec;
  io::PictureOptions pictures;
  std::string resolved;
  std::filesystem::path out, checkpoint;
  Checkpoint origin;  // what every checkpoint of this run records
  bool tty = false;
  std::chrono::steady_clock::time_point last_line;
  SiloCallbacks cb;
  std::unique_ptr<io::RunPictures> run_pictures;
  SiloResult res;
  std::optional<AvalancheSpec> avalanche;  // an [avalanche] table: the avalanche run (docs/avalanches.md)
  AvalancheResult avalanches;

  explicit RunCommand(const RunOptions& opt_in) : opt(opt_in) {}

  int run() {
    if (const Exit e = take_resume()) return *e;
    if (!run_trial_option().empty() && (opt.checkpoint_every > 0.0 || !opt.resume.empty())) {
      fmt::print(stderr, "wetsilo: config error: --trial cannot be combined with --checkpoint-every or --resume\n");
      return kExitConfig;
    }
    // SIGINT/SIGTERM end the run cleanly at the next output row; a file-size
    // limit makes writes fail with a message instead of killing the program.
    install_stop_handlers();
    ::signal(SIGXFSZ, SIG_IGN);
    if (const Exit e = read_config()) return *e;
    // (--trial of an avalanche study runs that trial's avalanches: docs/avalanches.md §7.)
    if (avalanche && (opt.checkpoint_every > 0.0 || !opt.resume.empty())) {
      fmt::print(stderr, "wetsilo: config error: a config with [avalanche] cannot be run with --checkpoint-every "
                         "or --resume (the avalanche run keeps no checkpoint)\n");
      return kExitConfig;
    }
    out = opt.out.empty() ? std::filesystem::path("out") / std::filesystem::path(opt.config).stem()
                          : std::filesystem::path(opt.out);
    checkpoint = out / "checkpoint.bin";
    if (!opt.resume.empty() && fnv1a64(resolved) != resume.resolved_hash) {
      fmt::print(stderr, "wetsilo: checkpoint {} cannot be used: its config now resolves differently "
                         "(a state file it names has changed?)\n", checkpoint.string());
      return kExitFailure;
    }
    if (const Exit e = prepare_out()) return *e;
    if (const Exit e = set_callbacks()) return *e;
    if (const Exit e = run_experiment()) return *e;
    if (tty && !opt.quiet) fmt::print(stderr, "\n");
    if (const Exit e = write_results()) return *e;
    std::filesystem::remove(checkpoint);
    print_summary();
    return kExitOk;
  }

  /// --resume DIR: the config, the --set values and the folder are the stopped run's.
  Exit take_resume() {
    if (!opt.resume.empty()) {
      if (!opt.config.empty() || !opt.set.empty() || (!opt.out.empty() && opt.out != opt.resume)) {
        fmt::print(stderr, "wetsilo: config error: --resume DIR continues with the config and --set values of the "
                           "stopped run: give no CONFIG, --set or --out\n");
        return kExitConfig;
      }
      opt.out = opt.resume;
      try {
        resume = read_checkpoint_file(std::filesystem::path(opt.resume) / "checkpoint.bin");
      } catch (const std::exception& e) {
        fmt::print(stderr, "wetsilo: {}\n", e.what());
        return kExitFailure;
      }
      opt.config = resume.config_name;
      opt.set = resume.sets;
    } else if (opt.config.empty()) {
      fmt::print(stderr, "wetsilo: config error: give a CONFIG file (or --resume DIR)\n");
      return kExitConfig;
    }
    return std::nullopt;
  }

  /// The config file (or the checkpoint's copy), the --set values and
  /// --trial, read into the spec and the picture options; every key checked.
  Exit read_config() {
    try {
      toml::table cfg = opt.resume.empty() ? parse_config_file(opt.config)
                                           : parse_config_text(resume.config_text, resume.config_name);
      for (const auto& s : opt.set) apply_override(cfg, s);
      if (!run_trial_option().empty()) {
        std::string what;
        cfg = study_trial_config(std::move(cfg), opt.config, run_trial_option(), &what);
        fmt::print("{}\n", what);
      }
      ConfigReader reader(std::move(cfg));
      spec = read_silo_spec(reader);
      avalanche = read_avalanche_spec(reader, spec);
      pictures = io::read_picture_options(reader);
      reader.finish();
      resolved = resolved_toml(reader);
    } catch (const ConfigError& e) {
      fmt::print(stderr, "wetsilo: {}\n", e.what());
      return kExitConfig;
    }
    return std::nullopt;
  }

  /// The output folder: the resolved config written (a fresh run), the old
  /// results and checkpoint removed, and what every checkpoint records.
  Exit prepare_out() {
    try {
      ensure_writable_dir(out);
      if (opt.resume.empty()) {
        write_file_atomic(out / "config.resolved.toml", resolved);
        std::filesystem::remove(checkpoint);
        if (opt.checkpoint_every > 0.0) {
          std::ifstream f(opt.config, std::ios::binary);
          origin.config_text.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
          if (!f.good() && !f.eof()) throw std::runtime_error(fmt::format("cannot read {}", opt.config));
        }
      } else {
        origin.config_text = resume.config_text;
      }
      origin.config_name = opt.config;
      origin.sets = opt.set;
      origin.resolved_hash = fnv1a64(resolved);
      std::filesystem::remove(out / "summary.json");
      std::filesystem::remove(out / "timeseries.csv");
      std::filesystem::remove(out / "avalanches.csv");
    } catch (const std::exception& e) {
      fmt::print(stderr, "wetsilo: {}\n", e.what());
      return kExitFailure;
    }
    return std::nullopt;
  }

  /// Progress lines, warnings, the pictures, the stop request and the checkpoints.
  Exit set_callbacks() {
    tty = ::isatty(STDERR_FILENO) != 0;
    last_line = std::chrono::steady_clock::now() - std::chrono::hours(1);
    if (!opt.quiet) cb.progress = [this](const Progress& p) { print_progress(p); };
    cb.warning = [this](const std::string& w) { fmt::print(stderr, "{}wetsilo: warning: {}\n", tty ? "\n" : "", w); };
    try {
      run_pictures = std::make_unique<io::RunPictures>(pictures, out, cb.warning);
    } catch (const std::exception& e) {
      fmt::print(stderr, "wetsilo: {}\n", e.what());
      return kExitFailure;
    }
    run_pictures->attach(cb);

    cb.stop = [this](double t) { return stop_requested() || (opt.stop_at > 0.0 && t >= opt.stop_at); };
    if (opt.checkpoint_every > 0.0 || !opt.resume.empty()) {
      // A resumed run checkpoints every T only if --checkpoint-every is given
      // again, but always leaves a checkpoint when it is stopped.
      cb.checkpoint_every = opt.checkpoint_every;
      cb.on_checkpoint = [this](const std::string& state, double) {
        origin.state = state;
        write_checkpoint_file(checkpoint, origin);
        origin.state.clear();
      };
    }
    return std::nullopt;
  }

  /// A line on a terminal (overwritten in place), else one every 10 s.
  void print_progress(const Progress& p) {
    const auto now = std::chrono::steady_clock::now();
    if (!tty && now - last_line < std::chrono::seconds(10)) return;
    last_line = now;
    const std::string line =
        fmt::format("{:<9} t = {:7.4f} s  in silo {:5} / {:5}  {:6.2f} M particle-steps/s", phase_name(p.phase),
                    p.time, p.particles_in_silo, p.particles_total, p.particle_steps_per_s / 1e6);
    if (tty)
      fmt::print(stderr, "\r{}", line);
    else
      fmt::print(stderr, "{}\n", line);
  }

  /// One line per avalanche as it ends (after the progress line on a terminal).
  void print_avalanche(const AvalancheRecord& a) {
    if (opt.quiet) return;
    fmt::print(stderr, "{}avalanche {:4}: {:5} particles in {:.3f} s, clogged at t = {:.3f} s, arch of {}\n",
               tty ? "\r" : "", a.index, a.size, a.duration, a.start + a.time_to_clog, a.arch_size);
  }

  /// The experiment, from the start or the checkpoint; a stop, a blown-up
  /// simulation (summary.json says "error") or a bad state end the command.
  Exit run_experiment() {
    try {
      if (avalanche)
        res = run_avalanches(spec, *avalanche, cb, avalanches, [this](const AvalancheRecord& a) { print_avalanche(a); });
      else
        res = opt.resume.empty() ? run_silo(spec, cb) : resume_silo(spec, resume.state, cb);
    } catch (const RunStopped& e) {
      if (tty && !opt.quiet) fmt::print(stderr, "\n");
      const int code = stop_signal() != 0 ? 128 + stop_signal() : 128 + SIGTERM;
      if (e.checkpointed())
        fmt::print(stderr, "wetsilo: {} by {}; the run state is in {}; continue with: wetsilo run --resume {}\n",
                   e.what(), stop_requested() ? stop_signal_name() : "--stop-at", checkpoint.string(), out.string());
      else
        fmt::print(stderr, "wetsilo: {} by {}; no results written (use --checkpoint-every T to be able to resume)\n",
                   e.what(), stop_requested() ? stop_signal_name() : "--stop-at");
      return code;
    } catch (const SimulationError& e) {
      if (tty && !opt.quiet) fmt::print(stderr, "\n");
      fmt::print(stderr, "wetsilo: error: {}\n", e.what());
      nlohmann::json j = {{"outcome", "error"}, {"error", e.what()}, {"seed", spec.seed}};
      try {
        write_file_atomic(out / "summary.json", j.dump(2) + "\n");
      } catch (const std::exception& w) {
        fmt::print(stderr, "wetsilo: {}\n", w.what());
      }
      return kExitSimulation;
    } catch (const std::runtime_error& e) {
      if (tty && !opt.quiet) fmt::print(stderr, "\n");
      fmt::print(stderr, "wetsilo: error: {}\n", e.what());
      return kExitFailure;
    }
    return std::nullopt;
  }

  /// Both result files or neither: summary.json (written last) marks a finished run.
  Exit write_results() const {
    try {
      write_file_atomic(out / "timeseries.csv", timeseries_csv(res));
      nlohmann::json summary = summary_json(res, spec);
      if (avalanche) {
        write_file_atomic(out / "avalanches.csv", avalanches_csv(avalanches));
        summary["avalanches"] = avalanches_json(avalanches, *avalanche);
      }
      write_file_atomic(out / "summary.json", summary.dump(2) + "\n");
    } catch (const std::exception& e) {
      std::error_code ec;
      std::filesystem::remove(out / "timeseries.csv", ec);
      std::filesystem::remove(out / "avalanches.csv", ec);
      fmt::print(stderr, "wetsilo: error: {}; no results written\n", e.what());
      return kExitFailure;
    }
    return std::nullopt;
  }

  void print_summary() const {
    if (avalanche)  // every exit was put back: the count of exits exceeds the sample's
      fmt::print("outcome: {}  ({} exits of a silo kept at {} particles, in {:.3f} s)\n", res.outcome,
                 res.discharged, res.particles, res.discharge_time);
    else
      fmt::print("outcome: {}  ({} of {} particles discharged in {:.3f} s)\n", res.outcome, res.discharged,
                 res.particles, res.discharge_time);
    if (res.flow_rate) fmt::print("flow rate (steady part): {:.4f} kg/s\n", *res.flow_rate);
    if (!res.probes.empty())
      fmt::print("bottom probe peak: {:.1f} Pa at t = {:.4f} s ({})\n", res.probes[0].peak, res.probes[0].peak_time,
                 phase_name(res.probes[0].peak_phase));
    fmt::print("settled porosity {:.3f}, fill height {:.4f} m, xi = {:.3f}\n", res.settled_porosity, res.fill_height,
               res.xi);
    fmt::print("{:.3g} particle-steps/s over {} steps ({:.1f} s wall)\n", res.particle_steps_per_s, res.steps,
               res.wall_seconds);
    if (avalanche) {
      const AvalancheStats& st = avalanches.stats;
      fmt::print("avalanches: {} (ended by {}), mean size {} (first left out), clog probability {}\n", st.count,
                 avalanches.ended_by, st.mean_size ? fmt::format("{:.4g}", *st.mean_size) : "-",
                 st.clog_probability ? fmt::format("{:.4g}", *st.clog_probability) : "-");
    }
    fmt::print("results in {}\n", out.string());
  }
};

}  // namespace

int run_command(const RunOptions& opt_in) { return RunCommand(opt_in).run(); }

}  // namespace wetsilo::app
