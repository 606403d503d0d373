#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace wetsilo::app {

struct RenderOptions {
  std::string run_dir;
  std::string out;  ///< default: run_dir
  std::string format;
  int width_px = 0;
  std::string color_by;
  bool no_movie = false;
  bool no_plots = false;
};

CLI::App* add_render_command(CLI::App& app, RenderOptions& o);
int render_command(const RenderOptions& o);

}  // namespace wetsilo::app
