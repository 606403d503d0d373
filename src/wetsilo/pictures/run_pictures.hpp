// The pictures of one silo run: snapshots, movie, VTK series, plots, and the
// saved frames that `wetsilo render` redraws them from.
//
// Written into the run's output folder (every file atomically: a temporary
// name, then a rename):
//   snapshots/t<time>_<event>.<fmt>  always at the end of filling
//            (filling-end), just before the gate opens (settled: force chains
//            and the probe points, paper Fig. 5), when half the particles
//            have left (half-discharged) and at the end (end; a jam's arch
//            outlined in red, plus jam-arch: a close-up of the outlet); also
//            t<time>.<fmt> at output.snapshots and every output.snapshot_every.
//   plots/pressure.png      wall pressure vs time at every probe, the phases
//                           shaded, the bottom probe's peak marked (Fig. 6);
//   plots/pressure_p1.png   the bottom probe alone;
//   plots/discharge.png     particles in the silo and discharged mass vs time.
//   movie.mp4, movie.gif    with output.movie / output.gif (the mp4 at the
//                           snapshots' size, the GIF at most 480 px wide);
//   vtk/particles_NNNNNN.vtp, vtk/contacts_NNNNNN.vtp, vtk/walls_closed.vtp,
//   vtk/walls_open.vtp, vtk/run.pvd   with output.vtk (parts 0 particles,
//                           1 contacts, 2 walls; TimeValue = simulated time);
//   frames/frame_NNNNNN.wsf every drawn frame (see frame_builder.hpp),
//   frames/index.jsonl      one JSON line a frame: file, time, movie, vtk,
//                           snapshots [{name, caption, view?}],
//   frames/pictures.json    the look every picture shares (size, dpi, colour,
//                           views, movie fps), with output.frames.
//
// Frame times: a periodic picture (movie frame, VTK step, snapshot_every) k
// is taken at the first output row (output.interval) whose time is >= k x
// its interval, k = 0, 1, ...; at most one per row. A run whose last row is
// at T therefore has floor(T / interval) + 1 movie frames when the interval
// is at least output.interval.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/pictures/frame.hpp"
#include "wetsilo/pictures/snapshot.hpp"
#include "wetsilo/silo/experiment.hpp"

namespace wetsilo::io {

struct PictureOptions {
  std::vector<double> snapshot_times;  ///< output.snapshots (s), extra snapshots
  double snapshot_every = 0.0;         ///< output.snapshot_every (s); 0: none
  int snapshot_width_px = 1000;        ///< output.snapshot_width_px; the height follows the view
  std::string snapshot_format = "png";  ///< output.snapshot_format: png | svg | pdf
  std::string color_by = "speed";       ///< output.color_by: speed | radius | bridges | none
  std::string view = "fill";            ///< output.view: fill (the sample) | silo (all walls)
  bool force_chains = true;             ///< output.force_chains: draw contacts, bonds, bridges
  bool movie = false;                   ///< output.movie: movie.mp4
  bool gif = false;                     ///< output.gif: movie.gif
  double movie_fps = 25.0;              ///< output.movie_fps
  double movie_frame_interval = 0.01;   ///< output.movie_frame_interval (s of simulated time a frame)
  bool vtk = false;                     ///< output.vtk
  double vtk_every = 0.01;              ///< output.vtk_every (s)
  bool plots = true;                    ///< output.plots
  int plot_width_px = 1200;             ///< output.plot_width_px
  int plot_height_px = 750;             ///< output.plot_height_px
  bool frames = true;                   ///< output.frames: save frames/ for `wetsilo render`
};

/// Reads the output.* picture keys (not output.interval). Call after
/// read_silo_spec so that color_by = "bridges" can be checked against the
/// model, and the periods of the pictures asked for (snapshot_every,
/// movie_frame_interval, vtk_every) against output.interval.
PictureOptions read_picture_options(ConfigReader& reader);

/// ColorBy of an output.color_by keyword; throws std::invalid_argument.
ColorBy color_by_from_name(const std::string& name);

/// What every snapshot of a run shares, fixed at its first frame.
struct SnapshotLook {
  int width_px = 1000;
  int height_px = 1000;
  double dpi = 150.0;
  ColorBy color_by = ColorBy::speed;
  bool force_chains = true;
  ViewBox view;                 ///< the world shown, as chosen
  ViewBox view_with_probes;     ///< = view
  ViewBox view_without_probes;  ///< widened so that the silo sits at the same pixels without the probe labels
};

/// The look for `view` at `width_px`: dpi grows with the width (150 at 1000
/// px, so text keeps its share of the picture) and the height fits the view.
SnapshotLook make_look(const ViewBox& view, int width_px, ColorBy color_by, bool force_chains);

/// The options a frame is drawn with: the look, and colour limits from the
/// frame itself (speed from 0 to a round number above the fastest particle,
/// at least 0.05 m/s; bridges from 0 to the most per particle).
SnapshotOptions snapshot_options(const Frame& frame, const SnapshotLook& look);

/// snapshot_options for the next frame of a movie: the colour scale only
/// grows (the largest upper limit so far, kept in `color_max_so_far`, 0 at
/// the start), so that a colour means the same speed from frame to frame
/// once the fastest motion has been seen.
SnapshotOptions movie_frame_options(const Frame& frame, const SnapshotLook& look, double& color_max_so_far);

/// The series of one run that the plots show (read back from timeseries.csv).
struct RunCurves {
  std::vector<double> time;
  std::vector<std::string> phase;
  std::vector<double> particles_in_silo;
  std::vector<double> discharged_mass;
  std::vector<std::vector<double>> pressure;  ///< [probe][row], probe 1 (bottom) first
  double fill_end_time = 0.0;
  double gate_open_time = 0.0;
  std::string outcome;
  struct Peak {
    double pressure = 0.0, time = 0.0;
    std::string phase;
  };
  std::vector<Peak> peaks;  ///< per probe
};

/// Parses timeseries.csv text and takes the times, outcome and probe peaks
/// from summary.json; throws std::runtime_error on malformed input.
RunCurves curves_from_files(const std::string& timeseries_csv, const std::string& summary_json);
/// The same from a finished run (through the CSV text, so that a redraw from
/// the files gives the same pictures).
RunCurves curves_from_result(const SiloResult& result);

/// Writes plots/pressure.png, plots/pressure_p1.png, plots/discharge.png.
void write_run_plots(const RunCurves& curves, int width_px, int height_px, const std::filesystem::path& plots_dir);

/// What `wetsilo render` may change; empty / 0: as the run drew it.
struct RenderOverrides {
  std::string snapshot_format;  ///< png | svg | pdf
  int width_px = 0;             ///< snapshots and movie
  std::string color_by;         ///< speed | radius | bridges | none
  bool movie = true;            ///< redraw movie.mp4 / movie.gif when the run made them
  bool plots = true;
};

struct RenderReport {
  int snapshots = 0;
  int movie_frames = 0;
  int plots = 0;
};

/// Redraws the snapshots, the movie and the plots of the finished run in
/// `run_dir` into `out_dir` (which may be run_dir) from frames/, timeseries.csv
/// and summary.json, without simulating. With no overrides the pictures are
/// byte-identical to the run's. Throws std::runtime_error naming the missing
/// or malformed file.
RenderReport render_run(const std::filesystem::path& run_dir, const std::filesystem::path& out_dir,
                        const RenderOverrides& overrides = {});

class RunPictures {
 public:
  /// Checks the options (throws std::runtime_error when a movie is asked for
  /// and ffmpeg is not on PATH) and clears the picture outputs of an earlier
  /// run in `out_dir`. A picture that fails during the run is reported
  /// through `warning` once and switched off; the run goes on.
  RunPictures(PictureOptions options, std::filesystem::path out_dir,
              std::function<void(const std::string&)> warning = {});
  ~RunPictures();
  RunPictures(const RunPictures&) = delete;
  RunPictures& operator=(const RunPictures&) = delete;

  void on_row(const Simulation& sim, const TimeseriesRow& row);
  void on_gate_open(const Simulation& sim, const std::vector<Vec>& probe_points);
  void on_finish(const Simulation& sim, const SiloResult& result);

  /// Adds this object's three callbacks to `cb`, after any already there.
  void attach(SiloCallbacks& cb);

  /// Movie frames written so far (mp4, else gif), once the frames queued
  /// for drawing are drawn (it waits for them).
  [[nodiscard]] int movie_frames() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace wetsilo::io
