#include "wetsilo/pictures/run_pictures.hpp"

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "wetsilo/files/atomic_file.hpp"
#include "wetsilo/pictures/frame_builder.hpp"
#include "wetsilo/pictures/movie.hpp"
#include "wetsilo/pictures/plot.hpp"
#include "wetsilo/files/results.hpp"
#include "wetsilo/pictures/vtk.hpp"
#include "wetsilo/sim/laws.hpp"

namespace wetsilo::io {

namespace fs = std::filesystem;
using nlohmann::json;

// ---------------------------------------------------------------- options

PictureOptions read_picture_options(ConfigReader& r) {
  PictureOptions o;
  o.snapshot_times = r.get_double_list("output.snapshots", std::vector<double>{}, Range::non_negative(),
                                       "s of simulated time");
  std::sort(o.snapshot_times.begin(), o.snapshot_times.end());
  o.snapshot_every = r.get_double("output.snapshot_every", 0.0, Range::non_negative(), "s; 0 = off");
  o.snapshot_width_px = static_cast<int>(r.get_int("output.snapshot_width_px", 1000, Range::closed(200, 8000)));
  o.snapshot_format = r.get_choice("output.snapshot_format", "png", {"png", "svg", "pdf"});
  o.color_by = r.get_choice("output.color_by", "speed", {"speed", "radius", "bridges", "none"});
  if (o.color_by == "bridges") {
    const auto model = r.resolved()["contact"]["model"].value<std::string>();
    if (model && !is_wet_model(*model))
      ConfigReader::fail("output.color_by", "\"bridges\"",
                         fmt::format("\"speed\" | \"radius\" | \"none\" with contact.model = \"{}\" (no bridges or bonds)",
                                     *model));
  }
  o.view = r.get_choice("output.view", "fill", {"fill", "silo"});
  o.force_chains = r.get_bool("output.force_chains", true);
  o.movie = r.get_bool("output.movie", false);
  o.gif = r.get_bool("output.gif", false);
  o.movie_fps = r.get_double("output.movie_fps", 25.0, {0.0, 240.0, true, false}, "frames per s of movie");
  o.movie_frame_interval =
      r.get_double("output.movie_frame_interval", 0.01, Range::positive(), "s of simulated time per frame");
  o.vtk = r.get_bool("output.vtk", false);
  o.vtk_every = r.get_double("output.vtk_every", 0.01, Range::positive(), "s of simulated time per VTK step");
  o.plots = r.get_bool("output.plots", true);
  o.plot_width_px = static_cast<int>(r.get_int("output.plot_width_px", 1200, Range::closed(300, 8000)));
  o.plot_height_px = static_cast<int>(r.get_int("output.plot_height_px", 750, Range::closed(200, 8000)));
  o.frames = r.get_bool("output.frames", true);
  // Periodic pictures are taken at output rows, at most one a row: a shorter
  // period would silently give fewer pictures than asked for.
  if (const auto row = r.resolved()["output"]["interval"].value<double>()) {
    const auto at_least_a_row = [&](const char* key, double v) {
      if (v > 0.0 && v < *row * (1.0 - 1e-9))
        ConfigReader::fail(key, fmt::format("{}", v),
                           fmt::format("a value >= output.interval = {} s (pictures are taken at output rows)", *row));
    };
    at_least_a_row("output.snapshot_every", o.snapshot_every);
    if (o.movie || o.gif) at_least_a_row("output.movie_frame_interval", o.movie_frame_interval);
    if (o.vtk) at_least_a_row("output.vtk_every", o.vtk_every);
  }
  return o;
}

ColorBy color_by_from_name(const std::string& name) {
  if (name == "speed") return ColorBy::speed;
  if (name == "radius") return ColorBy::radius;
  if (name == "bridges") return ColorBy::scalar;
  if (name == "none") return ColorBy::uniform;
  throw std::invalid_argument("color_by must be one of speed | radius | bridges | none, not '" + name + "'");
}

namespace {

/// "A small GIF": at most this wide (ffmpeg scales it down); the mp4 keeps the snapshots' size.
constexpr int kGifMaxWidthPx = 480;

MovieOptions gif_options(double fps, int width_px) {
  MovieOptions m{fps};
  if (width_px > kGifMaxWidthPx) m.scale_width_px = kGifMaxWidthPx;
  return m;
}

const char* color_by_name(ColorBy c) {
  switch (c) {
    case ColorBy::speed: return "speed";
    case ColorBy::radius: return "radius";
    case ColorBy::scalar: return "bridges";
    case ColorBy::uniform: return "none";
  }
  return "speed";
}

json box_json(const ViewBox& v) { return json::array({v.x_min, v.y_min, v.x_max, v.y_max}); }

/// The smallest of 1, 2, 2.5, 5 x 10^k that is >= v (v > 0).
double nice_ceil(double v) {
  const double p = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * p >= v * (1.0 - 1e-12)) return m * p;
  return 10.0 * p;
}

}  // namespace

// ---------------------------------------------------------------- look

SnapshotLook make_look(const ViewBox& view, int width_px, ColorBy color_by, bool force_chains) {
  SnapshotLook look;
  look.width_px = width_px;
  look.dpi = 150.0 * width_px / 1000.0;
  look.color_by = color_by;
  look.force_chains = force_chains;
  look.view = view;
  look.view_with_probes = view;
  look.view_without_probes = view;

  Frame with_probe;
  with_probe.probes.push_back({0.5 * (view.x_min + view.x_max), 0.5 * (view.y_min + view.y_max), "10"});
  const Frame without_probe;
  SnapshotOptions o;
  o.width_px = width_px;
  o.dpi = look.dpi;
  o.color_by = color_by;
  o.draw_contacts = force_chains;
  o.view = view;
  constexpr int kMaxHeight = 16384;
  const auto scale_at = [&](const Frame& f, int h) {
    o.height_px = h;
    return make_view_transform(f, o).scale;
  };
  // The width limits the scale (probe labels taking their room); the height
  // is the least that does not limit it further.
  const double s = scale_at(with_probe, kMaxHeight);
  int lo = 16, hi = kMaxHeight;
  while (lo < hi) {
    const int mid = lo + (hi - lo) / 2;
    if (scale_at(with_probe, mid) >= s * (1.0 - 1e-12))
      hi = mid;
    else
      lo = mid + 1;
  }
  look.height_px = lo;
  // Without probes the drawing area is wider by the labels' column: widen the
  // view by as much, at its right, so that the world maps to the same pixels.
  const double s_wide = scale_at(without_probe, kMaxHeight);
  look.view_without_probes.x_max += (s_wide / s - 1.0) * (view.x_max - view.x_min);
  return look;
}

SnapshotOptions snapshot_options(const Frame& frame, const SnapshotLook& look) {
  SnapshotOptions o;
  o.width_px = look.width_px;
  o.height_px = look.height_px;
  o.dpi = look.dpi;
  o.view = frame.probes.empty() ? look.view_without_probes : look.view_with_probes;
  o.color_by = look.color_by;
  o.draw_contacts = look.force_chains;
  if (look.color_by != ColorBy::uniform) o.particle_opacity = 0.8;  // lighter, so that the black chains show
  if (look.color_by == ColorBy::speed) {
    double v = 0.0;
    for (const FrameParticle& p : frame.particles) v = std::max(v, color_value(p, ColorBy::speed));
    o.color_min = 0.0;
    o.color_max = nice_ceil(std::max(v, 0.05));
  } else if (look.color_by == ColorBy::scalar) {
    double v = 0.0;
    for (const FrameParticle& p : frame.particles) v = std::max(v, p.scalar);
    o.color_min = 0.0;
    o.color_max = std::max(1.0, std::ceil(v));
  }
  return o;
}

SnapshotOptions movie_frame_options(const Frame& frame, const SnapshotLook& look, double& color_max_so_far) {
  SnapshotOptions o = snapshot_options(frame, look);
  if (o.color_max) {
    color_max_so_far = std::max(color_max_so_far, *o.color_max);
    o.color_max = color_max_so_far;
  }
  return o;
}

// The movie of a run (mp4, gif or both): the writers open at the first
// frame, and every frame is drawn with movie_frame_options (one colour scale,
// which only grows). The run's pictures and `wetsilo render` both use it.
struct MovieSink {
  MovieSink() = default;
  MovieSink(fs::path d, bool mp4_wanted, bool gif_wanted, double frames_per_s)
      : dir(std::move(d)), want_mp4(mp4_wanted), want_gif(gif_wanted), fps(frames_per_s) {}

  fs::path dir;
  bool want_mp4 = false, want_gif = false;
  double fps = 25.0;
  std::unique_ptr<MovieWriter> mp4, gif;
  double color_max = 0.0;

  [[nodiscard]] bool open() const { return mp4 || gif; }
  void add(const Frame& f, const SnapshotLook& look) {
    if (!open()) {
      if (want_mp4) mp4 = std::make_unique<MovieWriter>(dir / "movie.mp4", look.width_px, look.height_px, MovieOptions{fps});
      if (want_gif)
        gif = std::make_unique<MovieWriter>(dir / "movie.gif", look.width_px, look.height_px, gif_options(fps, look.width_px));
    }
    const Image img = render_snapshot_image(f, movie_frame_options(f, look, color_max));
    if (mp4) mp4->add_frame(img);
    if (gif) gif->add_frame(img);
  }
  [[nodiscard]] int frame_count() const { return mp4 ? mp4->frame_count() : gif ? gif->frame_count() : 0; }
  void close() {
    if (mp4) mp4->close();
    if (gif) gif->close();
  }
};

// ---------------------------------------------------------------- plots

namespace {

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream is(line);
  while (std::getline(is, cur, sep)) out.push_back(cur);
  if (!line.empty() && line.back() == sep) out.emplace_back();
  return out;
}

double to_double(const std::string& s, const std::string& what) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size())
    throw std::runtime_error(fmt::format("timeseries.csv: {} = '{}' is not a number", what, s));
  return v;
}

std::vector<ShadedInterval> phase_bands(const RunCurves& c) {
  const double t_end = c.time.empty() ? c.gate_open_time : c.time.back();
  std::vector<ShadedInterval> bands;
  const Rgb fill{0.93, 0.93, 0.93}, settle{0.86, 0.91, 0.97}, discharge{0.96, 0.92, 0.84};
  bands.push_back({0.0, c.fill_end_time, "filling", fill});
  if (c.gate_open_time > c.fill_end_time) bands.push_back({c.fill_end_time, c.gate_open_time, "settling", settle});
  if (t_end > c.gate_open_time) bands.push_back({c.gate_open_time, t_end, "discharge", discharge});
  return bands;
}

PlotOptions base_plot(const RunCurves& c, int w, int h, std::string title, std::string y_label) {
  PlotOptions o;
  o.width_px = w;
  o.height_px = h;
  o.dpi = 150.0 * w / 1200.0;
  o.title = std::move(title);
  o.x_label = "time [s]";
  o.y_label = std::move(y_label);
  o.x_min = 0.0;
  if (!c.time.empty()) o.x_max = c.time.back();
  o.shaded = phase_bands(c);
  return o;
}

MarkedPoint peak_mark(const RunCurves& c) {
  const RunCurves::Peak& p = c.peaks.front();
  return {p.time, p.pressure, fmt::format("probe 1 peak {:.0f} Pa ({})", p.pressure, p.phase)};
}

/// Stacks two pictures of the same width, `top` above `bottom`.
Image stack(const Image& top, const Image& bottom) {
  Image out;
  out.width = top.width;
  out.height = top.height + bottom.height;
  out.bgra = top.bgra;
  out.bgra.insert(out.bgra.end(), bottom.bgra.begin(), bottom.bgra.end());
  return out;
}

/// The left edge of a plot's axes box [px]: the first column that is dark
/// over much of the picture's height (the box line; text is shorter).
int axes_left(const Image& img) {
  for (int x = 0; x < img.width / 2; ++x) {
    int dark = 0;
    for (int y = 0; y < img.height; ++y) {
      const Image::Pixel q = img.at(x, y);
      dark += (q.r < 110 && q.g < 110 && q.b < 110) ? 1 : 0;
    }
    if (dark > img.height / 3) return x;
  }
  return 0;
}

/// `img` with `d` white columns added on its left.
Image pad_left(const Image& img, int d) {
  Image out;
  out.width = img.width + d;
  out.height = img.height;
  out.bgra.reserve(static_cast<std::size_t>(out.width) * static_cast<std::size_t>(out.height) * 4);
  const auto row = static_cast<std::size_t>(img.width) * 4;
  for (int y = 0; y < img.height; ++y) {
    out.bgra.insert(out.bgra.end(), static_cast<std::size_t>(d) * 4, 0xFF);
    const auto* r = img.bgra.data() + static_cast<std::size_t>(y) * row;
    out.bgra.insert(out.bgra.end(), r, r + row);
  }
  return out;
}

/// Two panels over the same time axis: the one with the narrower tick
/// labels is drawn narrower and moved right, so that the axes line up.
Image aligned_panels(const std::vector<Series>& a, PlotOptions oa, const std::vector<Series>& b, PlotOptions ob) {
  Image top = render_plot_lines(a, oa);
  Image bottom = render_plot_lines(b, ob);
  const int d = axes_left(top) - axes_left(bottom);
  if (d > 0 && d < ob.width_px / 4) {
    ob.width_px -= d;
    bottom = pad_left(render_plot_lines(b, ob), d);
  } else if (d < 0 && -d < oa.width_px / 4) {
    oa.width_px += d;
    top = pad_left(render_plot_lines(a, oa), -d);
  }
  return stack(top, bottom);
}

}  // namespace

RunCurves curves_from_files(const std::string& csv, const std::string& summary_text) {
  RunCurves c;
  std::istringstream in(csv);
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error("timeseries.csv is empty");
  const std::vector<std::string> head = split(line, ',');
  const auto col = [&](const std::string& name) -> std::size_t {
    const auto it = std::find(head.begin(), head.end(), name);
    if (it == head.end()) throw std::runtime_error("timeseries.csv has no column " + name);
    return static_cast<std::size_t>(it - head.begin());
  };
  const std::size_t c_t = col("time_s"), c_ph = col("phase"), c_in = col("particles_in_silo"),
                    c_m = col("discharged_mass_kg");
  std::vector<std::size_t> c_p;
  for (std::size_t k = 1;; ++k) {
    const auto it = std::find(head.begin(), head.end(), fmt::format("p{}_pa", k));
    if (it == head.end()) break;
    c_p.push_back(static_cast<std::size_t>(it - head.begin()));
  }
  c.pressure.resize(c_p.size());
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::vector<std::string> f = split(line, ',');
    if (f.size() != head.size())
      throw std::runtime_error(fmt::format("timeseries.csv: a row has {} fields, the header {}", f.size(), head.size()));
    c.time.push_back(to_double(f[c_t], "time_s"));
    c.phase.push_back(f[c_ph]);
    c.particles_in_silo.push_back(to_double(f[c_in], "particles_in_silo"));
    c.discharged_mass.push_back(to_double(f[c_m], "discharged_mass_kg"));
    for (std::size_t k = 0; k < c_p.size(); ++k) c.pressure[k].push_back(to_double(f[c_p[k]], head[c_p[k]]));
  }
  try {
    const json s = json::parse(summary_text);
    c.fill_end_time = s.at("fill_end_time_s").get<double>();
    c.gate_open_time = s.at("gate_open_time_s").get<double>();
    c.outcome = s.at("outcome").get<std::string>();
    for (const json& p : s.at("probes"))
      c.peaks.push_back({p.at("peak_pa").get<double>(), p.at("peak_time_s").get<double>(),
                         p.at("peak_phase").get<std::string>()});
  } catch (const json::exception& e) {
    throw std::runtime_error(std::string("summary.json: ") + e.what());
  }
  return c;
}

RunCurves curves_from_result(const SiloResult& r) {
  json s;
  s["fill_end_time_s"] = r.fill_end_time;
  s["gate_open_time_s"] = r.gate_open_time;
  s["outcome"] = r.outcome;
  s["probes"] = json::array();
  for (const ProbeSummary& p : r.probes)
    s["probes"].push_back({{"peak_pa", p.peak}, {"peak_time_s", p.peak_time}, {"peak_phase", phase_name(p.peak_phase)}});
  return curves_from_files(timeseries_csv(r), s.dump());
}

void write_run_plots(const RunCurves& c, int w, int h, const fs::path& dir) {
  if (c.time.empty()) throw std::invalid_argument("no timeseries rows to plot");
  fs::create_directories(dir);
  const std::size_t np = c.pressure.size();
  if (np > 0) {
    std::vector<Series> all;
    for (std::size_t k = 0; k < np; ++k) {
      Series s;
      s.label = k == 0 ? "probe 1 (bottom)" : k + 1 == np ? fmt::format("probe {} (top)", k + 1) : fmt::format("probe {}", k + 1);
      s.x = c.time;
      s.y = c.pressure[k];
      s.line_width_pt = 0.9;
      all.push_back(std::move(s));
    }
    PlotOptions o = base_plot(c, w, h, "wall pressure at the probes (right wall, probe 1 at the outlet)", "pressure [Pa]");
    o.y_min = 0.0;
    if (c.peaks.size() == np) o.marks.push_back(peak_mark(c));
    plot_lines(all, o, dir / "pressure.png");

    Series p1;
    p1.label = "probe 1 (bottom)";
    p1.x = c.time;
    p1.y = c.pressure[0];
    p1.color = Rgb{0.0, 0.45, 0.70};
    PlotOptions o1 = base_plot(c, w, h, "wall pressure at probe 1 (bottom)", "pressure [Pa]");
    o1.y_min = 0.0;
    o1.legend = false;
    if (!c.peaks.empty()) o1.marks.push_back(peak_mark(c));
    plot_lines({p1}, o1, dir / "pressure_p1.png");
  }

  Series in_silo;
  in_silo.x = c.time;
  in_silo.y = c.particles_in_silo;
  in_silo.color = Rgb{0.0, 0.45, 0.70};
  PlotOptions top = base_plot(c, w, h / 2, fmt::format("discharge ({})", c.outcome), "particles in the silo");
  top.legend = false;
  top.y_min = 0.0;
  Series mass;
  mass.x = c.time;
  mass.y = c.discharged_mass;
  mass.color = Rgb{0.84, 0.37, 0.0};
  PlotOptions bottom = base_plot(c, w, h - h / 2, "", "discharged mass [kg]");
  bottom.legend = false;
  bottom.y_min = 0.0;
  const Image img = aligned_panels({in_silo}, top, {mass}, bottom);
  write_png(img, dir / "discharge.png", top.dpi);
}

// ---------------------------------------------------------------- RunPictures

namespace {

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::string p(path);
  std::size_t start = 0;
  while (start <= p.size()) {
    const std::size_t end = std::min(p.find(':', start), p.size());
    const fs::path dir = end > start ? fs::path(p.substr(start, end - start)) : fs::path(".");
    if (::access((dir / program).c_str(), X_OK) == 0) return true;
    start = end + 1;
  }
  return false;
}

/// Takes periodic picture k at the first row with time >= k x interval; at
/// most one per row, k then jumps past the row's time.
bool take_periodic(double t, double interval, std::uint64_t& k) {
  if (!(interval > 0.0)) return false;
  const double eps = 1e-9 * interval;
  if (t + eps < static_cast<double>(k) * interval) return false;
  k = static_cast<std::uint64_t>(std::floor((t + eps) / interval)) + 1;
  return true;
}

std::string stem_at(double t, const std::string& event) {
  return event.empty() ? fmt::format("t{:.4f}", t) : fmt::format("t{:.4f}_{}", t, event);
}

struct SnapshotRequest {
  std::string name;     ///< file stem
  std::string caption;  ///< drawn as the phase
  std::optional<ViewBox> view = std::nullopt;  ///< a close-up: its own look
  std::optional<ColorBy> color_by = std::nullopt;  ///< other than the run's: its own look
};

struct Uses {
  std::vector<SnapshotRequest> snapshots;
  bool movie = false;
  bool vtk = false;
  [[nodiscard]] bool any() const { return !snapshots.empty() || movie || vtk; }
  void add(SnapshotRequest r) {
    for (const auto& s : snapshots)
      if (s.name == r.name) return;
    snapshots.push_back(std::move(r));
  }
};

/// Draws snapshot `r` of `f` (its caption as the phase) with the run's look
/// or the request's own.
void draw_request(Frame& f, const SnapshotLook& look, const SnapshotRequest& r, const fs::path& file) {
  SnapshotLook l = r.view || r.color_by ? make_look(r.view.value_or(look.view), look.width_px,
                                                   r.color_by.value_or(look.color_by), look.force_chains)
                                        : look;
  // Another colouring of the run's view keeps the run's picture size (the
  // silo then sits centred, as large as the height allows); a close-up has
  // its own.
  if (!r.view) l.height_px = look.height_px;
  std::string phase = std::exchange(f.phase, r.caption);
  try {
    render_snapshot(f, snapshot_options(f, l), file);
  } catch (...) {
    f.phase = std::move(phase);
    throw;
  }
  f.phase = std::move(phase);
}

}  // namespace

// The pictures are drawn and written on a worker thread, so that the
// simulation goes on meanwhile: capture() takes a Frame (a copy of what the
// pictures show) on the simulation's thread and queues it; the worker draws
// the queued frames in order (snapshots, movie frame, VTK, saved frame), the
// same files with the same bytes as when drawn in line. On the paper's dry
// silo with the movie, VTK and snapshots of examples/paper/dry.toml, drawing
// took about half the run's wall time on the simulation's thread. At most
// kMaxQueued frames wait (a larger backlog blocks capture()). Failures are
// passed on to `warn` on the simulation's thread (flush_warnings), so that a
// warning never cuts into a progress line.
struct RunPictures::State {
  static constexpr std::size_t kMaxQueued = 4;

  PictureOptions o;
  fs::path out;
  std::function<void(const std::string&)> warn;

  // Simulation's thread only.
  std::optional<SnapshotLook> look;  // set before the first frame is queued, then read-only
  std::vector<Vec> probes;
  std::size_t n_total = 0;
  bool fill_end_done = false, half_done = false;
  std::size_t next_request = 0;
  std::uint64_t movie_k = 0, vtk_k = 0, every_k = 0;

  // Cleared by the thread whose picture failed; read by both.
  std::atomic<bool> snapshots_ok = true, movie_ok = true, vtk_ok = true, frames_ok = true;

  // The worker's (and the simulation's thread's once drain() has returned).
  MovieSink movie;
  std::optional<PvdWriter> pvd;
  int vtk_steps = 0;
  bool walls_closed = false, walls_open = false;
  std::size_t frames_saved = 0;
  std::ofstream index;

  // The queue, under mu.
  struct Job {
    Frame frame;
    Uses uses;
  };
  std::mutex mu;
  std::condition_variable changed;
  std::deque<Job> queue;
  bool drawing = false, closing = false;
  std::vector<std::string> warnings;
  std::thread worker;
  // Drawn in line, without the worker, when the simulation's threads take
  // every core (fixed at the first frame): a third thread beside a
  // two-thread run on two cores made it slower (8000 disks with every
  // picture: 48.8 s and 42.2 s against 46.1 s and 40.9 s in line).
  std::optional<bool> in_line;

  State() = default;
  State(const State&) = delete;
  State& operator=(const State&) = delete;
  ~State() {  // draws what is queued (the run may have stopped early), then ends the worker
    if (!worker.joinable()) return;
    {
      const std::lock_guard lock(mu);
      closing = true;
    }
    changed.notify_all();
    worker.join();
    try {
      flush_warnings();
    } catch (...) {  // a destructor must not throw
    }
  }

  void report(std::atomic<bool>& ok, const std::string& what, const std::exception& e) {
    ok = false;
    const std::lock_guard lock(mu);
    warnings.push_back(fmt::format("{} switched off: {}", what, e.what()));
  }

  template <class F>
  void guarded(std::atomic<bool>& ok, const std::string& what, F&& f) {
    if (!ok) return;
    try {
      f();
    } catch (const std::exception& e) {
      report(ok, what, e);
    }
  }

  void init_look(const Simulation& sim);
  void capture(const Simulation& sim, const std::string& phase, const Uses& uses,
               const std::vector<ParticleId>& highlight = {});
  void draw(Job& job);
  void work();
  /// Waits until every queued frame is drawn; then passes on the warnings.
  void drain();
  /// Passes the worker's warnings on to `warn` (simulation's thread).
  void flush_warnings();
  void write_snapshot(Frame& f, const SnapshotRequest& r);
  void write_vtk(const Frame& f);
  void save(const Frame& f, const Uses& uses);
};

void RunPictures::State::init_look(const Simulation& sim) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  ViewBox w{inf, inf, -inf, -inf};
  for (const Segment& s : sim.walls())
    for (const Vec& q : {s.a, s.b}) {
      w.x_min = std::min(w.x_min, q.x);
      w.y_min = std::min(w.y_min, q.y);
      w.x_max = std::max(w.x_max, q.x);
      w.y_max = std::max(w.y_max, q.y);
    }
  ViewBox p{inf, inf, -inf, -inf};
  const Particles& ps = sim.particles();
  for (std::size_t i = 0; i < ps.size(); ++i) {
    p.x_min = std::min(p.x_min, ps.position[i].x - ps.radius[i]);
    p.y_min = std::min(p.y_min, ps.position[i].y - ps.radius[i]);
    p.x_max = std::max(p.x_max, ps.position[i].x + ps.radius[i]);
    p.y_max = std::max(p.y_max, ps.position[i].y + ps.radius[i]);
  }
  if (!std::isfinite(w.x_min)) w = p;
  if (!std::isfinite(w.x_min)) w = {-0.5, -0.5, 0.5, 0.5};
  ViewBox v = w;
  if (o.view == "fill" && std::isfinite(p.x_min)) {
    // The sample as generated (the largest it will be), a margin around it,
    // symmetric about the silo's axis, within the walls.
    const double pad = 0.08 * std::max(p.x_max - p.x_min, p.y_max - p.y_min);
    const double cx = 0.5 * (w.x_min + w.x_max);
    const double half = std::min(std::max(cx - (p.x_min - pad), (p.x_max + pad) - cx), 0.5 * (w.x_max - w.x_min));
    v.x_min = cx - half;
    v.x_max = cx + half;
    v.y_max = std::min(w.y_max, p.y_max + pad);
  }
  // Room below the outlet for the particles falling out.
  v.y_min = w.y_min - 0.18 * (v.x_max - v.x_min);
  look = make_look(v, o.snapshot_width_px, color_by_from_name(o.color_by), o.force_chains);

  if (o.frames) {
    guarded(frames_ok, "saving frames", [&] {
      const SnapshotLook& l = *look;
      json j;
      j["format"] = "wetsilo-frames 1";
      j["snapshot"] = {{"width_px", l.width_px},
                       {"height_px", l.height_px},
                       {"dpi", l.dpi},
                       {"color_by", color_by_name(l.color_by)},
                       {"force_chains", l.force_chains},
                       {"view", box_json(l.view)},
                       {"format", o.snapshot_format}};
      j["movie"] = {{"mp4", o.movie}, {"gif", o.gif}, {"fps", o.movie_fps}, {"frame_interval_s", o.movie_frame_interval}};
      j["plots"] = {{"enabled", o.plots}, {"width_px", o.plot_width_px}, {"height_px", o.plot_height_px}};
      write_file_atomic(out / "frames" / "pictures.json", j.dump(2) + "\n");
      index.open(out / "frames" / "index.jsonl", std::ios::trunc);
      if (!index) throw std::runtime_error("cannot write " + (out / "frames" / "index.jsonl").string());
    });
  }
}

void RunPictures::State::write_snapshot(Frame& f, const SnapshotRequest& r) {
  guarded(snapshots_ok, "snapshots",
          [&] { draw_request(f, *look, r, out / "snapshots" / (r.name + "." + o.snapshot_format)); });
}

void RunPictures::State::write_vtk(const Frame& f) {
  guarded(vtk_ok, "VTK output", [&] {
    const fs::path dir = out / "vtk";
    if (!pvd) pvd.emplace(dir / "run.pvd");
    const std::string n = fmt::format("{:06d}", vtk_steps++);
    write_vtp_particles(dir / ("particles_" + n + ".vtp"), f);
    write_vtp_contacts(dir / ("contacts_" + n + ".vtp"), f);
    bool gate_open = false;
    for (const FrameWall& w : f.walls) gate_open = gate_open || (w.is_gate && !w.active);
    const std::string walls = gate_open ? "walls_open.vtp" : "walls_closed.vtp";
    bool& written = gate_open ? walls_open : walls_closed;
    if (!written) {
      write_vtp_walls(dir / walls, f);
      written = true;
    }
    pvd->add(f.time, "particles_" + n + ".vtp", 0);
    pvd->add(f.time, "contacts_" + n + ".vtp", 1);
    pvd->add(f.time, walls, 2);
    pvd->write();
  });
}

void RunPictures::State::save(const Frame& f, const Uses& uses) {
  guarded(frames_ok, "saving frames", [&] {
    const std::string file = fmt::format("frame_{:06d}.wsf", frames_saved++);
    save_frame(f, out / "frames" / file);
    json snaps = json::array();
    for (const SnapshotRequest& r : uses.snapshots) {
      json s = {{"name", r.name}, {"caption", r.caption}};
      if (r.view) s["view"] = box_json(*r.view);
      if (r.color_by) s["color_by"] = color_by_name(*r.color_by);
      snaps.push_back(std::move(s));
    }
    const json line = {{"file", file}, {"time", f.time}, {"phase", f.phase},
                       {"movie", uses.movie}, {"vtk", uses.vtk}, {"snapshots", snaps}};
    index << line.dump() << '\n' << std::flush;
    if (!index) throw std::runtime_error("cannot write " + (out / "frames" / "index.jsonl").string());
  });
}

namespace {

/// The cores this process may run on (its affinity mask), at least 1.
int available_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

}  // namespace

void RunPictures::State::capture(const Simulation& sim, const std::string& phase, const Uses& uses,
                                 const std::vector<ParticleId>& highlight) {
  if (!look) init_look(sim);
  Job job{make_frame(sim, probes, phase, highlight), uses};
  if (!in_line) in_line = sim.params().threads >= available_cores();
  if (*in_line) {
    draw(job);
    flush_warnings();
    return;
  }
  {
    std::unique_lock lock(mu);
    changed.wait(lock, [&] { return queue.size() < kMaxQueued; });
    queue.push_back(std::move(job));
    if (!worker.joinable()) worker = std::thread([this] { work(); });
  }
  changed.notify_all();
  flush_warnings();
}

void RunPictures::State::work() {
  // The stop signals (core/stop_flag) go to the simulation's thread: here they
  // would interrupt a write of a picture (the handler has no SA_RESTART).
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);
  std::unique_lock lock(mu);
  for (;;) {
    changed.wait(lock, [&] { return closing || !queue.empty(); });
    if (queue.empty()) return;  // closing, and all drawn
    Job job = std::move(queue.front());
    queue.pop_front();
    drawing = true;
    lock.unlock();
    changed.notify_all();  // room in the queue
    draw(job);
    lock.lock();
    drawing = false;
    changed.notify_all();  // drain() may be waiting
  }
}

void RunPictures::State::draw(Job& job) {
  Frame& f = job.frame;
  const Uses& uses = job.uses;
  try {
    for (const SnapshotRequest& r : uses.snapshots) write_snapshot(f, r);
    if (uses.movie && (movie.open() || movie_ok)) guarded(movie_ok, "the movie", [&] { movie.add(f, *look); });
    if (uses.vtk) write_vtk(f);
    if (o.frames) save(f, uses);
  } catch (...) {  // guarded() takes every std::exception; nothing else may end the worker
    const std::lock_guard lock(mu);
    warnings.emplace_back("pictures: an unknown error while drawing a frame");
  }
}

void RunPictures::State::drain() {
  {
    std::unique_lock lock(mu);
    changed.wait(lock, [&] { return queue.empty() && !drawing; });
  }
  flush_warnings();
}

void RunPictures::State::flush_warnings() {
  std::vector<std::string> w;
  {
    const std::lock_guard lock(mu);
    w.swap(warnings);
  }
  if (warn)
    for (const std::string& line : w) warn(line);
}

RunPictures::RunPictures(PictureOptions options, fs::path out_dir, std::function<void(const std::string&)> warning)
    : s_(std::make_unique<State>()) {
  s_->o = std::move(options);
  s_->out = std::move(out_dir);
  s_->warn = std::move(warning);
  const PictureOptions& o = s_->o;
  s_->movie = MovieSink(s_->out, o.movie, o.gif, o.movie_fps);
  if ((o.movie || o.gif) && !on_path("ffmpeg"))
    throw std::runtime_error(fmt::format("output.{} = true needs ffmpeg (Debian package ffmpeg); it is not on PATH",
                                         o.movie ? "movie" : "gif"));
  // Pictures of an earlier run in the same folder would mix with this one's.
  for (const char* d : {"snapshots", "plots", "vtk", "frames"}) fs::remove_all(s_->out / d);
  for (const char* f : {"movie.mp4", "movie.gif"}) fs::remove(s_->out / f);
  fs::create_directories(s_->out / "snapshots");
  if (o.plots) fs::create_directories(s_->out / "plots");
  if (o.vtk) fs::create_directories(s_->out / "vtk");
  if (o.frames) fs::create_directories(s_->out / "frames");
}

RunPictures::~RunPictures() = default;

int RunPictures::movie_frames() const {
  s_->drain();
  return s_->movie.frame_count();
}

void RunPictures::on_row(const Simulation& sim, const TimeseriesRow& row) {
  State& s = *s_;
  const PictureOptions& o = s.o;
  if (!s.look) s.init_look(sim);
  const double t = row.time;
  Uses u;
  if (!s.fill_end_done && row.phase != Phase::filling) {
    s.fill_end_done = true;
    u.add({stem_at(t, "filling-end"), "filling end"});
  }
  if (!s.half_done && row.phase == Phase::discharge && s.n_total > 0 && 2 * row.particles_in_silo <= s.n_total) {
    s.half_done = true;
    u.add({stem_at(t, "half-discharged"),
           fmt::format("discharge, half discharged ({} of {} left)", row.particles_in_silo, s.n_total)});
  }
  bool requested = false;
  while (s.next_request < o.snapshot_times.size() && t + 1e-12 >= o.snapshot_times[s.next_request]) {
    ++s.next_request;
    requested = true;
  }
  if (take_periodic(t, o.snapshot_every, s.every_k)) requested = true;
  if (requested) u.add({stem_at(t, ""), phase_name(row.phase)});
  if ((o.movie || o.gif) && s.movie_ok) u.movie = take_periodic(t, o.movie_frame_interval, s.movie_k);
  if (o.vtk && s.vtk_ok) u.vtk = take_periodic(t, o.vtk_every, s.vtk_k);
  if (u.any()) s.capture(sim, phase_name(row.phase), u);
}

void RunPictures::on_gate_open(const Simulation& sim, const std::vector<Vec>& probe_points) {
  State& s = *s_;
  s.probes = probe_points;
  s.n_total = sim.particles().size();
  Uses u;
  const double t = sim.time();
  if (!s.fill_end_done) {  // settle.max_time came while still filling
    s.fill_end_done = true;
    u.add({stem_at(t, "filling-end"), "filling end"});
  }
  // Settled, every particle is still: grey disks let the force chains show (Fig. 5).
  std::optional<ColorBy> still;
  if (s.o.color_by == "speed") still = ColorBy::uniform;
  u.add({stem_at(t, "settled"), "settled, gate about to open", std::nullopt, still});
  s.capture(sim, "settling", u);
}

void RunPictures::on_finish(const Simulation& sim, const SiloResult& res) {
  State& s = *s_;
  const double t = sim.time();
  Uses u;
  const bool jam = res.outcome == "jammed" && !res.arch.particles.empty();
  u.add({stem_at(t, "end"),
         jam ? fmt::format("end: jammed, arch of {} particles", res.arch.particles.size()) : "end: " + res.outcome});
  if (jam) {
    // A close-up of the outlet with the arch in the middle.
    const Particles& p = sim.particles();
    double x0 = 0.0, x1 = 0.0, y1 = 0.0, rmax = 0.0;
    bool first = true;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (std::find(res.arch.particles.begin(), res.arch.particles.end(), p.id[i]) != res.arch.particles.end()) {
        const double x = p.position[i].x, y = p.position[i].y;
        x0 = first ? x : std::min(x0, x);
        x1 = first ? x : std::max(x1, x);
        y1 = first ? y : std::max(y1, y);
        rmax = std::max(rmax, p.radius[i]);
        first = false;
      }
    const double half = std::max(0.5 * (x1 - x0) + 6.0 * rmax, 12.0 * rmax);
    const double cx = 0.5 * (x0 + x1);
    const ViewBox zoom{cx - 1.5 * half, -0.6 * half, cx + 1.5 * half, std::max(y1 + 6.0 * rmax, 1.6 * half)};
    u.add({stem_at(t, "jam-arch"), "end: jammed, the arch", zoom});
  }
  s.capture(sim, "end", u, jam ? res.arch.particles : std::vector<ParticleId>{});
  s.drain();  // the worker is idle from here on

  if (s.movie.open()) s.guarded(s.movie_ok, "the movie", [&] { s.movie.close(); });
  if (s.o.plots && !res.rows.empty()) {
    std::atomic<bool> plots_ok = true;
    s.guarded(plots_ok, "plots", [&] {
      write_run_plots(curves_from_result(res), s.o.plot_width_px, s.o.plot_height_px, s.out / "plots");
    });
  }
  if (s.index.is_open()) s.index.close();
  s.flush_warnings();
}

void RunPictures::attach(SiloCallbacks& cb) {
  auto prev_row = std::move(cb.on_row);
  cb.on_row = [this, prev = std::move(prev_row)](const Simulation& sim, const TimeseriesRow& row) {
    if (prev) prev(sim, row);
    on_row(sim, row);
  };
  auto prev_gate = std::move(cb.on_gate_open);
  cb.on_gate_open = [this, prev = std::move(prev_gate)](const Simulation& sim, const std::vector<Vec>& pts) {
    if (prev) prev(sim, pts);
    on_gate_open(sim, pts);
  };
  auto prev_finish = std::move(cb.on_finish);
  cb.on_finish = [this, prev = std::move(prev_finish)](const Simulation& sim, const SiloResult& r) {
    if (prev) prev(sim, r);
    on_finish(sim, r);
  };
}

// ---------------------------------------------------------------- render

namespace {

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

ViewBox box_from_json(const json& j) {
  const auto v = j.get<std::vector<double>>();
  if (v.size() != 4) throw std::runtime_error("a view must be [x_min, y_min, x_max, y_max]");
  return {v[0], v[1], v[2], v[3]};
}

}  // namespace

RenderReport render_run(const fs::path& run_dir, const fs::path& out_dir, const RenderOverrides& ov) {
  const fs::path frames = run_dir / "frames";
  const fs::path pictures_file = frames / "pictures.json";
  if (!fs::exists(pictures_file))
    throw std::runtime_error(fmt::format("{} has no frames/pictures.json: was it run with output.frames = true?",
                                         run_dir.string()));
  RenderReport report;
  json pj;
  SnapshotLook look;
  std::string format;
  bool mp4 = false, gif = false;
  double fps = 25.0;
  int plot_w = 1200, plot_h = 750;
  try {
    pj = json::parse(read_file(pictures_file));
    if (pj.at("format") != "wetsilo-frames 1")
      throw std::runtime_error("unknown format " + pj.at("format").dump());
    const json& sj = pj.at("snapshot");
    const int width = ov.width_px > 0 ? ov.width_px : sj.at("width_px").get<int>();
    const std::string color = ov.color_by.empty() ? sj.at("color_by").get<std::string>() : ov.color_by;
    look = make_look(box_from_json(sj.at("view")), width, color_by_from_name(color), sj.at("force_chains").get<bool>());
    format = ov.snapshot_format.empty() ? sj.at("format").get<std::string>() : ov.snapshot_format;
    mp4 = pj.at("movie").at("mp4").get<bool>();
    gif = pj.at("movie").at("gif").get<bool>();
    fps = pj.at("movie").at("fps").get<double>();
    plot_w = pj.at("plots").at("width_px").get<int>();
    plot_h = pj.at("plots").at("height_px").get<int>();
  } catch (const json::exception& e) {
    throw std::runtime_error(fmt::format("{}: {}", pictures_file.string(), e.what()));
  }
  if (format != "png" && format != "svg" && format != "pdf")
    throw std::invalid_argument("snapshot format must be png | svg | pdf, not '" + format + "'");

  fs::create_directories(out_dir / "snapshots");
  MovieSink sink(out_dir, mp4, gif, fps);
  const bool movie = ov.movie && (mp4 || gif);
  std::ifstream index(frames / "index.jsonl");
  if (!index) throw std::runtime_error("cannot read " + (frames / "index.jsonl").string());
  std::string line;
  while (std::getline(index, line)) {
    if (line.empty()) continue;
    json e;
    try {
      e = json::parse(line);
    } catch (const json::exception& ex) {
      throw std::runtime_error(fmt::format("{}: {}", (frames / "index.jsonl").string(), ex.what()));
    }
    const bool in_movie = movie && e.value("movie", false);
    const json snaps = e.value("snapshots", json::array());
    if (!in_movie && snaps.empty()) continue;
    Frame f = load_frame(frames / e.at("file").get<std::string>());
    for (const json& sj : snaps) {
      SnapshotRequest r{sj.at("name").get<std::string>(), sj.at("caption").get<std::string>()};
      if (sj.contains("view")) r.view = box_from_json(sj.at("view"));
      if (sj.contains("color_by") && ov.color_by.empty()) r.color_by = color_by_from_name(sj.at("color_by"));
      draw_request(f, look, r, out_dir / "snapshots" / (r.name + "." + format));
      ++report.snapshots;
    }
    if (in_movie) {
      sink.add(f, look);
      ++report.movie_frames;
    }
  }
  sink.close();

  if (ov.plots && pj.at("plots").at("enabled").get<bool>()) {
    const RunCurves c = curves_from_files(read_file(run_dir / "timeseries.csv"), read_file(run_dir / "summary.json"));
    write_run_plots(c, plot_w, plot_h, out_dir / "plots");
    report.plots = 3;
  }
  return report;
}

}  // namespace wetsilo::io
