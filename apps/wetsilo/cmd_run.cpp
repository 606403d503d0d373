// wetsilo run CONFIG [--out DIR] [--set key=value ...]
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include <fmt/format.h>

#include "cmd_study.hpp"
#include "commands.hpp"
#include "wetsilo/io/atomic_file.hpp"
#include "wetsilo/io/config_reader.hpp"
#include "wetsilo/io/results.hpp"
#include "wetsilo/io/run_pictures.hpp"
#include "wetsilo/io/silo_config.hpp"
#include "wetsilo/silo/experiment.hpp"

namespace wetsilo::app {

CLI::App* add_run_command(CLI::App& app, RunOptions& opt) {
  CLI::App* run = app.add_subcommand("run", "run one silo experiment: fill, settle, open the gate, discharge");
  run->add_option("config", opt.config, "TOML config file (e.g. examples/paper/dry.toml)")->required();
  run->add_option("--out,-o", opt.out, "output folder (default: out/<config name>)");
  run->add_option("--set", opt.set, "override a config key: --set silo.outlet_width=0.008 (repeatable)");
  run->add_flag("--quiet,-q", opt.quiet, "no progress output");
  run->add_option("--trial", run_trial_option(),
                  "with a study config: run its trial CONDITION/XI_INDEX/TRIAL alone (give the study's --set too)");
  return run;
}

namespace {

std::string resolved_toml(const ConfigReader& r) {
  std::ostringstream os;
  os << "# wetsilo: every value this run used, defaults included\n" << r.resolved() << "\n";
  return os.str();
}

}  // namespace

int run_command(const RunOptions& opt) {
  SiloSpec spec;
  io::PictureOptions pictures;
  std::string resolved;
  try {
    toml::table cfg = parse_config_file(opt.config);
    for (const auto& s : opt.set) apply_override(cfg, s);
    if (!run_trial_option().empty()) {
      std::string what;
      cfg = study_trial_config(std::move(cfg), opt.config, run_trial_option(), &what);
      fmt::print("{}\n", what);
    }
    ConfigReader reader(std::move(cfg));
    spec = read_silo_spec(reader);
    pictures = io::read_picture_options(reader);
    reader.finish();
    resolved = resolved_toml(reader);
  } catch (const ConfigError& e) {
    fmt::print(stderr, "wetsilo: {}\n", e.what());
    return kExitConfig;
  }
  const std::filesystem::path out =
      opt.out.empty() ? std::filesystem::path("out") / std::filesystem::path(opt.config).stem() : std::filesystem::path(opt.out);
  try {
    ensure_writable_dir(out);
    write_file_atomic(out / "config.resolved.toml", resolved);
  } catch (const std::exception& e) {
    fmt::print(stderr, "wetsilo: {}\n", e.what());
    return kExitFailure;
  }
  std::filesystem::remove(out / "summary.json");
  std::filesystem::remove(out / "timeseries.csv");

  const bool tty = ::isatty(STDERR_FILENO) != 0;
  auto last_line = std::chrono::steady_clock::now() - std::chrono::hours(1);
  SiloCallbacks cb;
  if (!opt.quiet)
    cb.progress = [&](const Progress& p) {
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
    };
  cb.warning = [&](const std::string& w) { fmt::print(stderr, "{}wetsilo: warning: {}\n", tty ? "\n" : "", w); };
  std::unique_ptr<io::RunPictures> run_pictures;
  try {
    run_pictures = std::make_unique<io::RunPictures>(pictures, out, cb.warning);
  } catch (const std::exception& e) {
    fmt::print(stderr, "wetsilo: {}\n", e.what());
    return kExitFailure;
  }
  run_pictures->attach(cb);

  SiloResult res;
  try {
    res = run_silo(spec, cb);
  } catch (const SimulationError& e) {
    if (tty && !opt.quiet) fmt::print(stderr, "\n");
    fmt::print(stderr, "wetsilo: error: {}\n", e.what());
    nlohmann::json j = {{"outcome", "error"}, {"error", e.what()}, {"seed", spec.seed}};
    write_file_atomic(out / "summary.json", j.dump(2) + "\n");
    return kExitSimulation;
  } catch (const std::runtime_error& e) {
    if (tty && !opt.quiet) fmt::print(stderr, "\n");
    fmt::print(stderr, "wetsilo: error: {}\n", e.what());
    return kExitFailure;
  }
  if (tty && !opt.quiet) fmt::print(stderr, "\n");
  write_file_atomic(out / "timeseries.csv", timeseries_csv(res));
  const nlohmann::json summary = summary_json(res, spec);
  write_file_atomic(out / "summary.json", summary.dump(2) + "\n");

  fmt::print("outcome: {}  ({} of {} particles discharged in {:.3f} s)\n", res.outcome, res.discharged, res.particles,
             res.discharge_time);
  if (res.flow_rate) fmt::print("flow rate (steady part): {:.4f} kg/s\n", *res.flow_rate);
  if (!res.probes.empty())
    fmt::print("bottom probe peak: {:.1f} Pa at t = {:.4f} s ({})\n", res.probes[0].peak, res.probes[0].peak_time,
               phase_name(res.probes[0].peak_phase));
  fmt::print("settled porosity {:.3f}, fill height {:.4f} m, xi = {:.3f}\n", res.settled_porosity, res.fill_height,
             res.xi);
  fmt::print("{:.3g} particle-steps/s over {} steps ({:.1f} s wall)\n", res.particle_steps_per_s, res.steps,
             res.wall_seconds);
  fmt::print("results in {}\n", out.string());
  return kExitOk;
}

}  // namespace wetsilo::app
