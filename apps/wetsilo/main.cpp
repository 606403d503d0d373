// wetsilo: the one command line (docs/architecture.md: apps/wetsilo).
// Each command lives in its own cmd_*.cpp and registers itself here in one line.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <exception>
#include <functional>
#include <vector>

#include "cmd_bridge.hpp"
#include "cmd_render.hpp"
#include "cmd_study.hpp"
#include "commands.hpp"

int main(int argc, char** argv) {
  using namespace wetsilo::app;
  CLI::App app{"wetsilo: 2D DEM simulation of the discharge of wet granular materials from a silo"};
  app.require_subcommand(1);
  std::vector<std::function<int()>> handlers;  // one per command, in registration order
  std::vector<CLI::App*> commands;
  const auto reg = [&](CLI::App* cmd, std::function<int()> h) {
    commands.push_back(cmd);
    handlers.push_back(std::move(h));
  };

  RunOptions run;
  reg(add_run_command(app, run), [&] { return run_command(run); });
  BridgeOptions bridge;
  reg(add_bridge_command(app, bridge), [&] { return bridge_command(bridge); });
  StudyOptions study;
  reg(add_study_command(app, study), [&] { return study_command(study); });
  RenderOptions render;
  reg(add_render_command(app, render), [&] { return render_command(render); });

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (std::size_t i = 0; i < commands.size(); ++i)
      if (commands[i]->parsed()) return handlers[i]();
  } catch (const std::exception& e) {
    fmt::print(stderr, "wetsilo: error: {}\n", e.what());
    return kExitFailure;
  }
  return kExitFailure;
}
