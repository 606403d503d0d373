// The pictures of `wetsilo run` and `wetsilo render`, end to end through the
// binary on small silos: which files, how many frames (ffprobe), VTK read back
// by VTK, byte-identical redraws, a jam's arch, and the output.* key errors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "support/cli.hpp"
#include "support/media.hpp"
#include "support/png.hpp"
#include "support/silo_fixture.hpp"
#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/pictures/frame_builder.hpp"
#include "wetsilo/pictures/run_pictures.hpp"
#include "wetsilo/config/silo_config.hpp"
#include "wetsilo/sim/dense_box.hpp"

namespace wetsilo {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::fresh_dir;
using testing::read_bytes;
using testing::read_text;
using testing::run_cli;
using testing::write_text;

constexpr double kMovieInterval = 0.05;
constexpr double kVtkEvery = 0.1;
constexpr int kWidth = 400;

/// File names in `dir` (not recursive), sorted.
std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::size_t count_ending(const std::vector<std::string>& names, const std::string& end) {
  return static_cast<std::size_t>(std::count_if(names.begin(), names.end(), [&](const std::string& n) {
    return n.size() >= end.size() && n.compare(n.size() - end.size(), end.size(), end) == 0;
  }));
}

/// The time of the last timeseries row.
double last_row_time(const fs::path& run) {
  std::istringstream in(read_text(run / "timeseries.csv"));
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return std::stod(last.substr(0, last.find(',')));
}

std::vector<json> index_lines(const fs::path& run) {
  std::istringstream in(read_text(run / "frames" / "index.jsonl"));
  std::vector<json> out;
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(json::parse(line));
  return out;
}

/// One small discharge with every picture on, run once for the tests below
/// (once per process: ctest runs each test alone, two at a time with -j2, so
/// the folder is the process's own).
class RunPicturesTest : public ::testing::Test {
 protected:
  static fs::path dir() {
    return fs::temp_directory_path() / ("wetsilo_test_run_pictures_" + std::to_string(::getpid()));
  }
  static fs::path run() { return dir() / "out"; }

  /// The run, once per process, in SetUp rather than SetUpTestSuite: a
  /// failure there is then each test's failure, not a skip.
  static void run_once() {
    if (exit_code_ != -1) return;
    std::error_code ec;
    fs::remove_all(dir(), ec);
    fs::create_directories(dir());
    write_text(dir() / "c.toml", testing::small_silo_toml(8.0, 4));
    const auto r = run_cli(fmt_args(testing::have_ffmpeg()));
    exit_code_ = r.exit_code;
    output_ = r.output;
  }

  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(dir(), ec);
  }

  static std::string fmt_args(bool movie) {
    std::string a = "run " + (dir() / "c.toml").string() + " --out " + run().string() +
                    " --quiet --set sample.count=60 --set output.snapshots=[0.02]" +
                    " --set output.snapshot_width_px=" + std::to_string(kWidth) +
                    " --set output.plot_width_px=600 --set output.plot_height_px=400" +
                    " --set output.vtk=true --set output.vtk_every=" + std::to_string(kVtkEvery);
    if (movie)
      a += " --set output.movie=true --set output.gif=true --set output.movie_frame_interval=" +
           std::to_string(kMovieInterval);
    return a;
  }

  void SetUp() override {
    run_once();
    ASSERT_EQ(exit_code_, 0) << output_;
  }

  static inline int exit_code_ = -1;
  static inline std::string output_;
};

TEST_F(RunPicturesTest, EventSnapshotsAtTheConfiguredSizeAndDpi) {
  const auto names = names_in(run() / "snapshots");
  for (const char* event : {"_filling-end.png", "_settled.png", "_half-discharged.png", "_end.png"})
    EXPECT_EQ(count_ending(names, event), 1u) << event;
  EXPECT_EQ(std::count(names.begin(), names.end(), "t0.0200.png"), 1) << "output.snapshots = [0.02]";
  EXPECT_EQ(names.size(), 5u);
  EXPECT_EQ(count_ending(names, "_jam-arch.png"), 0u) << "the run discharged";
  for (const auto& n : names) {
    const auto png = testing::read_png(run() / "snapshots" / n);
    EXPECT_EQ(png.width, kWidth) << n;
    EXPECT_EQ(png.height, testing::read_png(run() / "snapshots" / names.front()).height)
        << n << ": every snapshot of a run has the same size, the grey settled one too";
    // dpi = 150 x width / 1000 = 60 -> 60 / 0.0254 px per m.
    EXPECT_EQ(testing::phys_ppm(read_bytes(run() / "snapshots" / n)), std::lround(60.0 / 0.0254)) << n;
  }
  for (const char* plot : {"pressure.png", "pressure_p1.png", "discharge.png"}) {
    const auto png = testing::read_png(run() / "plots" / plot);
    EXPECT_EQ(png.width, 600) << plot;
    EXPECT_EQ(png.height, 400) << plot;
  }
}

TEST_F(RunPicturesTest, FramesIndexNamesEverySavedFrame) {
  const auto lines = index_lines(run());
  const auto files = names_in(run() / "frames");
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(count_ending(files, ".wsf"), lines.size());
  std::size_t snapshots = 0;
  for (const json& l : lines) {
    EXPECT_TRUE(fs::exists(run() / "frames" / l["file"].get<std::string>())) << l.dump();
    snapshots += l["snapshots"].size();
  }
  EXPECT_EQ(snapshots, names_in(run() / "snapshots").size());
  EXPECT_EQ(lines.back()["phase"], "end");
}

TEST_F(RunPicturesTest, MovieHasTheFramesAskedFor) {
  if (!testing::have_ffmpeg()) GTEST_SKIP() << "ffmpeg/ffprobe not installed";
  const double t_end = last_row_time(run());
  const int asked = static_cast<int>(std::floor(t_end / kMovieInterval + 1e-9)) + 1;
  ASSERT_GT(asked, 3);
  int in_index = 0;
  for (const json& l : index_lines(run())) in_index += l["movie"].get<bool>() ? 1 : 0;
  EXPECT_EQ(in_index, asked);
  const std::string mp4 = testing::ffprobe_video(run() / "movie.mp4");
  EXPECT_EQ(mp4.substr(mp4.rfind(',') + 1), std::to_string(asked)) << mp4;
  EXPECT_EQ(mp4.substr(0, mp4.find(',')), std::to_string(kWidth)) << mp4;
  const std::string gif = testing::ffprobe_video(run() / "movie.gif");
  EXPECT_EQ(gif.substr(gif.rfind(',') + 1), std::to_string(asked)) << gif;
  EXPECT_FALSE(fs::exists(run() / "movie.mp4.part"));
}

TEST_F(RunPicturesTest, VtkSeriesReadsBackWithVtk) {
  const auto files = names_in(run() / "vtk");
  const double t_end = last_row_time(run());
  const std::size_t steps = static_cast<std::size_t>(std::floor(t_end / kVtkEvery + 1e-9)) + 1;
  EXPECT_EQ(count_ending(files, ".vtp"), 2 * steps + 2) << "particles, contacts a step; walls closed and open";
  ASSERT_TRUE(fs::exists(run() / "vtk" / "run.pvd"));
  if (!testing::have_python_vtk()) GTEST_SKIP() << "python3-vtk9 is not installed";
  const json pvd = testing::read_with_vtk(run() / "vtk" / "run.pvd");
  ASSERT_FALSE(pvd.is_null());
  ASSERT_EQ(pvd["datasets"].size(), 3 * steps);
  double prev = -1.0;
  for (std::size_t k = 0; k < steps; ++k) {
    const json& p = pvd["datasets"][3 * k];
    EXPECT_EQ(p["part"].get<int>(), 0);
    EXPECT_GT(p["timestep"].get<double>(), prev);
    EXPECT_GE(p["timestep"].get<double>() + 1e-9, static_cast<double>(k) * kVtkEvery);
    prev = p["timestep"].get<double>();
  }
  // The first step: all 60 disks of radius 1 mm, in the silo (|x| < W / 2).
  const json first = testing::read_with_vtk(run() / "vtk" / "particles_000000.vtp");
  ASSERT_EQ(first["n_points"].get<int>(), 60);
  for (std::size_t i = 0; i < 60; ++i) {
    EXPECT_EQ(first["point_data"]["radius"][i].get<double>(), 0.001);
    EXPECT_LT(std::abs(first["points"][i][0].get<double>()), 0.025 + 1e-12);
  }
}

TEST_F(RunPicturesTest, RenderRedrawsTheSameBytesWithoutSimulating) {
  const fs::path again = dir() / "rendered";
  fs::remove_all(again);
  const auto r = run_cli("render " + run().string() + " --out " + again.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto snaps = names_in(run() / "snapshots");
  ASSERT_EQ(names_in(again / "snapshots"), snaps);
  for (const auto& n : snaps)
    EXPECT_TRUE(read_bytes(run() / "snapshots" / n) == read_bytes(again / "snapshots" / n)) << n;
  for (const char* plot : {"pressure.png", "pressure_p1.png", "discharge.png"})
    EXPECT_TRUE(read_bytes(run() / "plots" / plot) == read_bytes(again / "plots" / plot)) << plot;
  EXPECT_FALSE(fs::exists(again / "timeseries.csv")) << "render writes pictures only";
  if (testing::have_ffmpeg()) {
    EXPECT_EQ(testing::ffprobe_video(again / "movie.mp4"), testing::ffprobe_video(run() / "movie.mp4"));
    EXPECT_NE(r.output.find(std::to_string(snaps.size()) + " snapshots, "), std::string::npos) << r.output;
  }
}

TEST_F(RunPicturesTest, RenderOverridesFormatAndWidth) {
  const fs::path again = dir() / "rendered_svg";
  fs::remove_all(again);
  const auto r = run_cli("render " + run().string() + " --out " + again.string() +
                         " --format svg --width 300 --no-movie --no-plots");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto names = names_in(again / "snapshots");
  EXPECT_EQ(count_ending(names, ".svg"), names_in(run() / "snapshots").size());
  EXPECT_FALSE(fs::exists(again / "movie.mp4"));
  EXPECT_FALSE(fs::exists(again / "plots"));
  const std::string svg = read_text(again / "snapshots" / names.front());
  // 300 px at 45 dpi = 480 pt wide (the same physical size as the PNG).
  EXPECT_NE(svg.find("width=\"480\""), std::string::npos) << svg.substr(0, 300);
}

TEST(RunPictures, RenderNeedsSavedFrames) {
  const auto dir = fresh_dir("render_no_frames");
  auto r = run_cli("render " + dir.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, "wetsilo render: " + dir.string() +
                          " has no frames/pictures.json: was it run with output.frames = true?\n");
  r = run_cli("render " + dir.string() + " --format jpg");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("jpg"), std::string::npos) << r.output;
}

// The pictures are drawn on a worker thread (run_pictures.cpp), or in line
// when the simulation's threads take every core (here: 256 threads; a
// 100-disk box runs serially whatever the count). A picture that fails is
// reported once, through the warning callback on the thread that runs the
// simulation, and is switched off for the rest of the run; the others go on.
TEST(RunPictures, AFailedPictureWarnsOnceOnTheSimulationsThread) {
  for (const int threads : {1, 256}) {
    SCOPED_TRACE(threads);
    const auto dir = fresh_dir("pictures_warning");
    io::PictureOptions o;
    o.plots = false;
    o.frames = false;
    o.vtk = true;
    std::vector<std::pair<std::string, std::thread::id>> warnings;
    {
      io::RunPictures pictures(o, dir, [&](const std::string& w) {
        warnings.emplace_back(w, std::this_thread::get_id());
      });
      DenseBoxSpec b;
      b.count = 100;
      b.threads = threads;
      Simulation sim = make_dense_box(b);
      sim.initialize();
      // A folder where the settled snapshot goes: writing it fails.
      fs::create_directories(dir / "snapshots" / "t0.0000_settled.png");
      TimeseriesRow row;
      row.time = sim.time();
      pictures.on_row(sim, row);  // a VTK step (filling, t = 0)
      pictures.on_gate_open(sim, {});
      sim.step();
      SiloResult result;
      result.outcome = "discharged";
      pictures.on_finish(sim, result);
    }
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_EQ(warnings[0].first.rfind("snapshots switched off: ", 0), 0u) << warnings[0].first;
    EXPECT_NE(warnings[0].first.find("t0.0000_settled.png"), std::string::npos) << warnings[0].first;
    EXPECT_EQ(warnings[0].second, std::this_thread::get_id());
    const auto names = names_in(dir / "snapshots");
    EXPECT_EQ(count_ending(names, "_filling-end.png"), 1u);  // drawn before the failure
    EXPECT_EQ(count_ending(names, "_end.png"), 0u);          // switched off
    EXPECT_TRUE(fs::exists(dir / "vtk" / "run.pvd"));         // the other pictures go on
  }
}

TEST(RunPictures, PlotsAndFramesOffStillLeaveTheEndSnapshot) {
  const auto dir = fresh_dir("pictures_off");
  write_text(dir / "c.toml", testing::small_silo_toml(8.0, 4));
  const auto r = run_cli("run " + (dir / "c.toml").string() + " --out " + (dir / "out").string() +
                         " --quiet --set sample.count=40 --set output.plots=false --set output.frames=false");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out" / "plots"));
  EXPECT_FALSE(fs::exists(dir / "out" / "frames"));
  EXPECT_FALSE(fs::exists(dir / "out" / "vtk"));
  EXPECT_FALSE(fs::exists(dir / "out" / "movie.mp4"));
  EXPECT_EQ(count_ending(names_in(dir / "out" / "snapshots"), "_end.png"), 1u);
}

TEST(RunPictures, JamEndsWithTheArchHighlighted) {
  const auto dir = fresh_dir("pictures_jam");
  // F_cmax = 1 N bridges at xi = 5 jam (tests/physics/test_wet_cohesion.cpp).
  write_text(dir / "c.toml",
             testing::small_silo_toml(
                 5.0, 21, "[contact]\nmodel = \"bridge_linear\"\nmax_bridge_force = 1.0\nrupture_distance = 2e-5\n"
                          "[output]\nsnapshot_width_px = 1000\ncolor_by = \"bridges\"\nplots = false\n"));
  const auto r = run_cli("run " + (dir / "c.toml").string() + " --out " + (dir / "out").string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json summary = json::parse(read_text(dir / "out" / "summary.json"));
  ASSERT_EQ(summary["outcome"], "jammed");
  const auto names = names_in(dir / "out" / "snapshots");
  ASSERT_EQ(count_ending(names, "_end.png"), 1u);
  ASSERT_EQ(count_ending(names, "_jam-arch.png"), 1u);
  const auto lines = index_lines(dir / "out");
  EXPECT_EQ(lines.back()["snapshots"].size(), 2u);
  // The saved end frame marks the arch's particles, as summary.json lists them.
  const io::Frame end = io::load_frame(dir / "out" / "frames" / lines.back()["file"].get<std::string>());
  EXPECT_EQ(end.highlighted.size(), summary["arch_size"].get<std::size_t>());
  EXPECT_GT(end.highlighted.size(), 1u);
  // The arch is outlined in red (0.90, 0.05, 0.05) = (230, 13, 13), apart
  // from the probes' (217, 26, 26): the close-up has many such pixels, the
  // settled picture (no arch yet) none.
  const auto red_pixels = [](const fs::path& png) {
    const auto p = testing::read_png(png);
    int n = 0;
    for (int y = 0; y < p.height; ++y)
      for (int x = 0; x < p.width; ++x) {
        const auto q = p.image.at(x, y);
        n += (std::abs(q.r - 230) <= 3 && std::abs(q.g - 13) <= 3 && std::abs(q.b - 13) <= 3) ? 1 : 0;
      }
    return n;
  };
  const auto arch = std::find_if(names.begin(), names.end(),
                                 [](const std::string& n) { return n.find("_jam-arch.png") != std::string::npos; });
  const auto settled = std::find_if(names.begin(), names.end(),
                                    [](const std::string& n) { return n.find("_settled.png") != std::string::npos; });
  ASSERT_NE(settled, names.end());
  EXPECT_GT(red_pixels(dir / "out" / "snapshots" / *arch), 200);
  EXPECT_EQ(red_pixels(dir / "out" / "snapshots" / *settled), 0);
  // The close-up's own view is saved with its frame: render redraws it too.
  const auto again = run_cli("render " + (dir / "out").string() + " --out " + (dir / "again").string() + " --no-plots");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_TRUE(read_bytes(dir / "out" / "snapshots" / *arch) == read_bytes(dir / "again" / "snapshots" / *arch));
}

TEST(RunPictures, MovieColourScaleOnlyGrows) {
  io::Frame f;
  f.walls = {{0.0, 0.0, 0.0, 0.1}, {0.1, 0.0, 0.1, 0.1}};
  f.particles.resize(1);
  f.particles[0] = {0.05, 0.05, 0.005, 0.03, 0.0};
  const io::SnapshotLook look = io::make_look({0.0, 0.0, 0.1, 0.1}, 400, io::ColorBy::speed, true);
  double so_far = 0.0;
  EXPECT_EQ(io::movie_frame_options(f, look, so_far).color_max, 0.05);  // at least 0.05 m/s
  f.particles[0].vx = 0.3;
  EXPECT_EQ(io::movie_frame_options(f, look, so_far).color_max, 0.5);  // 1, 2, 2.5, 5 x 10^k above 0.3
  f.particles[0].vx = 0.01;
  EXPECT_EQ(io::movie_frame_options(f, look, so_far).color_max, 0.5) << "the movie's scale does not shrink";
  EXPECT_EQ(io::snapshot_options(f, look).color_max, 0.05) << "a snapshot's scale is its own";
  EXPECT_EQ(so_far, 0.5);
}

/// The message read_picture_options stops with for `toml` ("" when none).
std::string picture_error(const std::string& toml) {
  try {
    ConfigReader r(parse_config_text(testing::small_silo_toml(8.0, 1, toml), "test.toml"));
    (void)read_silo_spec(r);
    (void)io::read_picture_options(r);
    r.finish();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(RunPictures, BadOutputKeysNameKeyValueAndWhatIsAllowed) {
  EXPECT_EQ(picture_error("[output]\nsnapshot_format = \"jpg\"\n"),
            "config error: output.snapshot_format = \"jpg\": expected one of \"png\" | \"svg\" | \"pdf\"");
  EXPECT_EQ(picture_error("[output]\ncolor_by = \"bridges\"\n"),
            "config error: output.color_by = \"bridges\": expected \"speed\" | \"radius\" | \"none\" with "
            "contact.model = \"dry\" (no bridges or bonds)");
  EXPECT_EQ(picture_error("[output]\ncolor_by = \"force\"\n"),
            "config error: output.color_by = \"force\": expected one of \"speed\" | \"radius\" | \"bridges\" | \"none\"");
  EXPECT_EQ(picture_error("[output]\nsnapshot_width_px = 50\n"),
            "config error: output.snapshot_width_px = 50: expected an integer: a value in [200, 8000]");
  EXPECT_EQ(picture_error("[output]\nmovie = \"yes\"\n"),
            "config error: output.movie = \"yes\": expected true or false, not a string");
  EXPECT_EQ(picture_error("[output]\nmovie_fps = 0.0\n"),
            "config error: output.movie_fps = 0.0: expected a value in (0, 240] (frames per s of movie)");
  EXPECT_EQ(picture_error("[output]\nsnapshots = [0.5, -0.5]\n"),
            "config error: output.snapshots = [ 0.5, -0.5 ]: expected every element a value >= 0 (s of simulated "
            "time); -0.5 is not");
  EXPECT_EQ(picture_error("[output]\nvtk_every = 0.0\n"),
            "config error: output.vtk_every = 0.0: expected a value > 0 (s of simulated time per VTK step)");
  EXPECT_EQ(picture_error("[output]\nmovie = true\nmovie_frame_interval = 0.001\n"),
            "config error: output.movie_frame_interval = 0.001: expected a value >= output.interval = 0.002 s "
            "(pictures are taken at output rows)");
  EXPECT_EQ(picture_error("[output]\nmovie_frame_interval = 0.001\n"), "") << "no movie: not checked";
  EXPECT_EQ(picture_error("[output]\ninterval = 0.01\nvtk = true\nvtk_every = 0.005\n"),
            "config error: output.vtk_every = 0.005: expected a value >= output.interval = 0.01 s (pictures are "
            "taken at output rows)");
  EXPECT_EQ(picture_error("[output]\nsnapshot_every = 0.0015\n"),
            "config error: output.snapshot_every = 0.0015: expected a value >= output.interval = 0.002 s (pictures "
            "are taken at output rows)");
  EXPECT_EQ(picture_error("[output]\nview = \"zoom\"\n"),
            "config error: output.view = \"zoom\": expected one of \"fill\" | \"silo\"");
  EXPECT_EQ(picture_error("[output]\nmovei = true\n"),
            "config error: unknown key 'output.movei' = true (did you mean 'output.movie'?)");
  EXPECT_EQ(picture_error("[output]\nmovie = true\nmovie_fps = 12.5\ncolor_by = \"radius\"\n"), "");
  // Through the binary: exit code 2, nothing run.
  const auto dir = fresh_dir("pictures_bad_key");
  write_text(dir / "c.toml", testing::small_silo_toml(8.0, 1, "[output]\nsnapshot_format = \"jpg\"\n"));
  const auto r = run_cli("run " + (dir / "c.toml").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.output,
            "wetsilo: config error: output.snapshot_format = \"jpg\": expected one of \"png\" | \"svg\" | \"pdf\"\n");
  EXPECT_FALSE(fs::exists(dir / "out" / "snapshots"));
}

}  // namespace
}  // namespace wetsilo
