// wetsilo: the one command line (DESIGN layout: apps/wetsilo).
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <exception>

#include "commands.hpp"

int main(int argc, char** argv) {
  using namespace wetsilo::app;
  CLI::App app{"wetsilo: 2D DEM simulation of the discharge of wet granular materials from a silo"};
  app.require_subcommand(1);
  RunOptions run;
  add_run_command(app, run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (app.got_subcommand("run")) return run_command(run);
  } catch (const std::exception& e) {
    fmt::print(stderr, "wetsilo: error: {}\n", e.what());
    return kExitFailure;
  }
  return kExitFailure;
}
