// wetsilo render RUN_DIR: redraws a finished run's snapshots, movie and plots
// from its saved frames (frames/), timeseries.csv and summary.json, without
// simulating (io::render_run).
#include "cmd_render.hpp"

#include <exception>
#include <filesystem>

#include <fmt/format.h>

#include "commands.hpp"
#include "wetsilo/pictures/run_pictures.hpp"

namespace wetsilo::app {

CLI::App* add_render_command(CLI::App& app, RenderOptions& o) {
  CLI::App* c = app.add_subcommand(
      "render", "redraw the snapshots, movie and plots of a finished run from its saved frames, without simulating");
  c->add_option("run_dir", o.run_dir, "output folder of a `wetsilo run` (with frames/)")->required();
  c->add_option("--out,-o", o.out, "where to write the pictures (default: RUN_DIR itself)");
  c->add_option("--format", o.format, "snapshot format (default: as the run drew them)")
      ->check(CLI::IsMember({"png", "svg", "pdf"}));
  c->add_option("--width", o.width_px, "snapshot and movie width in pixels (default: as the run)")
      ->check(CLI::Range(200, 8000));
  c->add_option("--color-by", o.color_by, "particle colours (default: as the run)")
      ->check(CLI::IsMember({"speed", "radius", "bridges", "none"}));
  c->add_flag("--no-movie", o.no_movie, "do not redraw movie.mp4 / movie.gif");
  c->add_flag("--no-plots", o.no_plots, "do not redraw plots/");
  return c;
}

int render_command(const RenderOptions& o) {
  const std::filesystem::path out = o.out.empty() ? std::filesystem::path(o.run_dir) : std::filesystem::path(o.out);
  io::RenderOverrides ov;
  ov.snapshot_format = o.format;
  ov.width_px = o.width_px;
  ov.color_by = o.color_by;
  ov.movie = !o.no_movie;
  ov.plots = !o.no_plots;
  io::RenderReport rep;
  try {
    rep = io::render_run(o.run_dir, out, ov);
  } catch (const std::exception& e) {
    fmt::print(stderr, "wetsilo render: {}\n", e.what());
    return kExitFailure;
  }
  fmt::print("{} snapshots, {} movie frames, {} plots in {}\n", rep.snapshots, rep.movie_frames, rep.plots,
             out.string());
  return kExitOk;
}

}  // namespace wetsilo::app
