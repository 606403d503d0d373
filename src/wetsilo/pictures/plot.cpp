#include "wetsilo/pictures/plot.hpp"

#include <cairo.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "wetsilo/pictures/cairo_draw.hpp"

namespace wetsilo::io {

namespace {

constexpr Rgb ink{0.13, 0.13, 0.13};
constexpr Rgb grid_ink{0.88, 0.88, 0.88};
constexpr std::array<Rgb, 3> shade_colors{{
    {0.93, 0.93, 0.93}, {0.88, 0.93, 0.98}, {0.98, 0.94, 0.86}}};

/// Data range accumulated from everything a plot shows.
struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(hi >= lo); }
};

/// A value as the y axis places it: log10 on a log axis (nothing for v <= 0).
void add_y(Range& r, const PlotOptions& o, double v) {
  if (!o.log_y) r.add(v);
  else if (v > 0.0) r.add(std::log10(v));
}

/// Whether a point can be drawn (finite, and y > 0 on a log axis).
bool drawable(const PlotOptions& o, double x, double y) {
  return std::isfinite(x) && std::isfinite(y) && (!o.log_y || y > 0.0);
}

/// A user's y limit in axis units.
std::optional<double> axis_y(const PlotOptions& o, std::optional<double> v) {
  if (!v || !o.log_y) return v;
  if (!(*v > 0.0)) throw std::invalid_argument(fmt::format("plot: y limit {} on a log axis must be > 0", *v));
  return std::log10(*v);
}

/// Tick values in data units on a log axis spanning [lo, hi] in decades.
std::vector<double> log_ticks(double lo, double hi) {
  std::vector<double> t;
  const double k0 = std::ceil(lo - 1e-9), k1 = std::floor(hi + 1e-9);
  const bool fine = k1 - k0 < 2.0;
  for (double k = std::floor(lo); k <= k1 && t.size() < 200; k += 1.0)
    for (double m : {1.0, 2.0, 5.0}) {
      if (m != 1.0 && !fine) continue;
      const double v = m * std::pow(10.0, k);
      const double l = std::log10(v);
      if (l >= lo - 1e-9 && l <= hi + 1e-9) t.push_back(v);
    }
  return t;
}

std::string y_tick_label(const PlotOptions& o, double v, const std::vector<double>& yt) {
  return o.log_y ? fmt::format("{:g}", v) : format_tick(v, yt);
}

/// Final [lo, hi] from the data, the user's limits and a padding fraction.
std::pair<double, double> resolve(Range r, std::optional<double> user_lo,
                                  std::optional<double> user_hi, double pad, const char* axis,
                                  double pad_hi = -1.0) {
  if (pad_hi < 0.0) pad_hi = pad;
  if (r.empty() && !(user_lo && user_hi)) {
    throw std::invalid_argument(fmt::format("plot: no finite data for the {} axis", axis));
  }
  double lo = r.empty() ? *user_lo : r.lo;
  double hi = r.empty() ? *user_hi : r.hi;
  if (!(hi > lo)) {
    const double half = lo == 0.0 ? 0.5 : 0.05 * std::abs(lo);
    lo -= half;
    hi += half;
  } else {
    const double d = hi - lo;
    lo -= pad * d;
    hi += pad_hi * d;
  }
  lo = user_lo.value_or(lo);
  hi = user_hi.value_or(hi);
  if (!(hi > lo)) {
    throw std::invalid_argument(
        fmt::format("plot: {}_max = {} must be greater than {}_min = {}", axis, hi, axis, lo));
  }
  return {lo, hi};
}

struct Axes {
  double x0, y0, x1, y1;  // box in pixels, y0 the top
  double xlo, xhi, ylo, yhi;
  double font_px;
  bool log_y = false;
  double px(double x) const { return x0 + (x - xlo) / (xhi - xlo) * (x1 - x0); }
  double py(double y) const {
    const double t = !log_y ? y : y > 0.0 ? std::log10(y) : ylo - (yhi - ylo);  // <= 0: below the axis
    return y1 - (t - ylo) / (yhi - ylo) * (y1 - y0);
  }
};

struct LegendEntry {
  std::string label;
  Rgb color;
  bool line;
  bool marker;
};

void check_size(const PlotOptions& o) {
  if (o.width_px < 64 || o.height_px < 64 || o.width_px > 16384 || o.height_px > 16384) {
    throw std::invalid_argument(fmt::format(
        "plot: width_px = {}, height_px = {}: each must be in [64, 16384]", o.width_px,
        o.height_px));
  }
  if (!(o.dpi > 0.0) || !std::isfinite(o.dpi)) {
    throw std::invalid_argument(fmt::format("plot: dpi = {} must be > 0", o.dpi));
  }
}

/// The frame's margin and tick length, in pixels, for a font of f pixels.
double frame_margin(double f) { return 0.8 * f; }
double tick_length(double f) { return 0.45 * f; }

/// The axes box: room on the left for the y label and the widest y tick
/// label, below for the x tick labels and label, above for the title.
Axes lay_out_axes(cairo_t* cr, const PlotOptions& o, std::pair<double, double> xr,
                  std::pair<double, double> yr, const std::vector<double>& yt, double f) {
  const double m = frame_margin(f);
  double ytick_w = 0.0;
  for (double v : yt) ytick_w = std::max(ytick_w, text_advance(cr, y_tick_label(o, v, yt)));
  const double tick = tick_length(f);

  Axes a{};
  a.font_px = f;
  a.log_y = o.log_y;
  a.xlo = xr.first;
  a.xhi = xr.second;
  a.ylo = yr.first;
  a.yhi = yr.second;
  a.x0 = m + (o.y_label.empty() ? 0.0 : 1.8 * f) + ytick_w + tick + 0.4 * f;
  a.x1 = o.width_px - m - 0.6 * f;
  a.y0 = m + (o.title.empty() ? 0.4 * f : 2.0 * f);
  a.y1 = o.height_px - m - (o.x_label.empty() ? 0.0 : 1.8 * f) - 1.4 * f - tick;
  if (a.x1 - a.x0 < 10.0 || a.y1 - a.y0 < 10.0) {
    throw std::invalid_argument(fmt::format(
        "plot: {} x {} px leaves no room for the axes at font_pt {} and dpi {}", o.width_px,
        o.height_px, o.font_pt, o.dpi));
  }
  return a;
}

/// Inside the box (clipped to it): the shaded bands, the grid, the bands' labels.
void draw_bands_and_grid(cairo_t* cr, const PlotOptions& o, const Axes& a,
                         const std::vector<double>& xt, const std::vector<double>& yt) {
  const double f = a.font_px;
  cairo_save(cr);
  cairo_rectangle(cr, a.x0, a.y0, a.x1 - a.x0, a.y1 - a.y0);
  cairo_clip(cr);
  for (std::size_t k = 0; k < o.shaded.size(); ++k) {
    const auto& s = o.shaded[k];
    set_color(cr, s.color.value_or(shade_colors[k % shade_colors.size()]));
    const double xa = a.px(std::min(s.x_begin, s.x_end));
    const double xb = a.px(std::max(s.x_begin, s.x_end));
    cairo_rectangle(cr, xa, a.y0, xb - xa, a.y1 - a.y0);
    cairo_fill(cr);
  }
  if (o.grid) {
    set_color(cr, grid_ink);
    cairo_set_line_width(cr, 1.0);
    for (double v : xt) {
      const double x = std::round(a.px(v)) + 0.5;
      cairo_move_to(cr, x, a.y0);
      cairo_line_to(cr, x, a.y1);
    }
    for (double v : yt) {
      const double y = std::round(a.py(v)) + 0.5;
      cairo_move_to(cr, a.x0, y);
      cairo_line_to(cr, a.x1, y);
    }
    cairo_stroke(cr);
  }
  cairo_set_font_size(cr, 0.85 * f);
  for (const auto& s : o.shaded) {
    if (s.label.empty()) continue;
    const double xa = a.px(std::min(s.x_begin, s.x_end));
    const double xb = a.px(std::max(s.x_begin, s.x_end));
    set_color(cr, Rgb{0.35, 0.35, 0.35});
    draw_text(cr, 0.5 * (xa + xb), a.y0 + 0.35 * f, s.label, 0.5, 0.0);
  }
  cairo_restore(cr);
}

/// The box's outline, the ticks with their labels, the axis labels and the title.
void draw_box_and_labels(cairo_t* cr, const PlotOptions& o, const Axes& a,
                         const std::vector<double>& xt, const std::vector<double>& yt) {
  const double f = a.font_px;
  const double m = frame_margin(f);
  const double tick = tick_length(f);
  set_color(cr, ink);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, std::round(a.x0) + 0.5, std::round(a.y0) + 0.5,
                  std::round(a.x1) - std::round(a.x0), std::round(a.y1) - std::round(a.y0));
  cairo_stroke(cr);
  cairo_set_font_size(cr, f);
  for (double v : xt) {
    const double x = std::round(a.px(v)) + 0.5;
    cairo_move_to(cr, x, a.y1);
    cairo_line_to(cr, x, a.y1 + tick);
    cairo_stroke(cr);
    draw_text(cr, x, a.y1 + tick + 0.3 * f, format_tick(v, xt), 0.5, 0.0);
  }
  for (double v : yt) {
    const double y = std::round(a.py(v)) + 0.5;
    cairo_move_to(cr, a.x0 - tick, y);
    cairo_line_to(cr, a.x0, y);
    cairo_stroke(cr);
    draw_text(cr, a.x0 - tick - 0.3 * f, y, y_tick_label(o, v, yt), 1.0, 0.5);
  }
  if (!o.x_label.empty()) {
    draw_text(cr, 0.5 * (a.x0 + a.x1), o.height_px - m, o.x_label, 0.5, 1.0);
  }
  if (!o.y_label.empty()) {
    cairo_save(cr);
    cairo_translate(cr, m, 0.5 * (a.y0 + a.y1));
    cairo_rotate(cr, -std::numbers::pi / 2.0);
    draw_text(cr, 0.0, 0.0, o.y_label, 0.5, 0.0);
    cairo_restore(cr);
  }
  if (!o.title.empty()) {
    cairo_set_font_size(cr, 1.1 * f);
    draw_text(cr, 0.5 * (a.x0 + a.x1), m, o.title, 0.5, 0.0);
    cairo_set_font_size(cr, f);
  }
}

/// Lays out the axes box, paints the background, the shaded bands, the grid,
/// the frame, the ticks and the labels; the caller draws the data after it.
Axes draw_frame(cairo_t* cr, const PlotOptions& o, std::pair<double, double> xr,
                std::pair<double, double> yr) {
  const double f = o.font_pt * o.dpi / 72.0;
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, f);
  set_color(cr, Rgb{1, 1, 1});
  cairo_paint(cr);

  const auto xt = nice_ticks(xr.first, xr.second, 7);
  const auto yt = o.log_y ? log_ticks(yr.first, yr.second) : nice_ticks(yr.first, yr.second, 6);
  const Axes a = lay_out_axes(cr, o, xr, yr, yt, f);
  draw_bands_and_grid(cr, o, a, xt, yt);
  draw_box_and_labels(cr, o, a, xt, yt);
  return a;
}

void draw_marks(cairo_t* cr, const PlotOptions& o, const Axes& a) {
  const double f = a.font_px;
  cairo_set_font_size(cr, 0.9 * f);
  for (const auto& mk : o.marks) {
    const double x = a.px(mk.x);
    const double y = a.py(mk.y);
    cairo_new_path(cr);
    cairo_arc(cr, x, y, 0.45 * f, 0.0, 2.0 * std::numbers::pi);
    set_color(cr, mk.color);
    cairo_set_line_width(cr, 0.18 * f);
    cairo_stroke(cr);
    if (mk.label.empty()) continue;
    // Label to the right, or to the left near the right edge; kept inside the box.
    const double w = text_advance(cr, mk.label);
    const bool left = x + 0.8 * f + w > a.x1 - 0.3 * f;
    const double ty = std::clamp(y, a.y0 + 0.6 * f, a.y1 - 0.6 * f);
    draw_text(cr, left ? x - 0.8 * f : x + 0.8 * f, ty, mk.label, left ? 1.0 : 0.0, 0.5);
  }
}

void draw_legend(cairo_t* cr, const PlotOptions& o, const Axes& a,
                 const std::vector<LegendEntry>& entries) {
  if (!o.legend || entries.empty()) return;
  const double f = a.font_px;
  cairo_set_font_size(cr, 0.9 * f);
  double w = 0.0;
  for (const auto& e : entries) w = std::max(w, text_advance(cr, e.label));
  const double row = 1.4 * f;
  const double sample = 2.2 * f;
  const double bw = w + sample + 1.6 * f;
  const double bh = row * static_cast<double>(entries.size()) + 0.6 * f;
  const bool right = o.legend_position == LegendPosition::top_right ||
                     o.legend_position == LegendPosition::bottom_right;
  const bool top = o.legend_position == LegendPosition::top_right ||
                   o.legend_position == LegendPosition::top_left;
  const double bx = right ? a.x1 - bw - 0.6 * f : a.x0 + 0.6 * f;
  const double by = top ? a.y0 + (o.shaded.empty() ? 0.6 * f : 1.9 * f) : a.y1 - bh - 0.6 * f;
  cairo_rectangle(cr, bx, by, bw, bh);
  set_color(cr, Rgb{1, 1, 1}, 0.9);
  cairo_fill_preserve(cr);
  set_color(cr, Rgb{0.6, 0.6, 0.6});
  cairo_set_line_width(cr, 1.0);
  cairo_stroke(cr);
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const auto& e = entries[k];
    const double y = by + 0.3 * f + row * (static_cast<double>(k) + 0.5);
    const double x = bx + 0.6 * f;
    set_color(cr, e.color);
    if (e.line) {
      cairo_set_line_width(cr, 0.2 * f);
      cairo_move_to(cr, x, y);
      cairo_line_to(cr, x + sample, y);
      cairo_stroke(cr);
    }
    if (e.marker) {
      cairo_arc(cr, x + 0.5 * sample, y, 0.3 * f, 0.0, 2.0 * std::numbers::pi);
      cairo_fill(cr);
    }
    set_color(cr, ink);
    draw_text(cr, x + sample + 0.5 * f, y, e.label, 0.0, 0.5);
  }
}

Rgb default_color(std::size_t i, std::size_t n) {
  if (n <= 8) return series_color(i);
  return viridis(0.9 * static_cast<double>(i) / static_cast<double>(n - 1));  // no pale yellow
}

/// Extra room above the data for the shaded bands' labels.
double top_pad(const PlotOptions& o) {
  for (const auto& s : o.shaded) {
    if (!s.label.empty()) return 0.12;
  }
  return 0.05;
}

template <class Draw>
Image render(const PlotOptions& o, Draw&& draw) {
  check_size(o);
  return draw_image(o.width_px, o.height_px, "plot", draw);
}

}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo)) return {};
  target = std::max(target, 2);
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double s = 10.0;
  for (double c : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (c * mag >= raw * (1.0 - 1e-9)) {
      s = c;
      break;
    }
  }
  const double step = s * mag;
  // A tick is k * s * 10^e; for e < 0 divide by the exact integer 10^-e so
  // that 3 x 0.2 comes out as the double nearest 0.6, not 0.6000000000000001.
  const double e = std::floor(std::log10(raw));
  const double inv_mag = e < 0.0 ? std::pow(10.0, -e) : 0.0;
  std::vector<double> ticks;
  const double first = std::ceil(lo / step - 1e-9);
  for (double k = first;; k += 1.0) {
    double v = inv_mag > 0.0 ? (k * s) / inv_mag : k * s * mag;
    if (v > hi + 1e-9 * step) break;
    if (std::abs(v) < 1e-9 * step) v = 0.0;
    ticks.push_back(v);
    if (ticks.size() > 100) break;
  }
  return ticks;
}

std::string format_tick(double value, const std::vector<double>& ticks) {
  double big = 0.0;
  for (double v : ticks) big = std::max(big, std::abs(v));
  const double step = ticks.size() >= 2 ? ticks[1] - ticks[0] : (big > 0.0 ? big : 1.0);
  if (big >= 1e5 || (big > 0.0 && big < 1e-3)) return fmt::format("{:.3g}", value);
  int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  // 2.5 x 10^k needs one more digit than its magnitude.
  if (std::abs(step / std::pow(10.0, -decimals) - std::round(step / std::pow(10.0, -decimals))) >
      1e-6) {
    ++decimals;
  }
  return fmt::format("{:.{}f}", value, decimals);
}

Rgb series_color(std::size_t i) {
  // Okabe & Ito (2008), colour-blind safe, black last.
  static constexpr std::array<Rgb, 8> palette{{{0.000, 0.447, 0.698},
                                               {0.835, 0.369, 0.000},
                                               {0.000, 0.620, 0.451},
                                               {0.800, 0.475, 0.655},
                                               {0.902, 0.624, 0.000},
                                               {0.337, 0.706, 0.914},
                                               {0.941, 0.894, 0.259},
                                               {0.000, 0.000, 0.000}}};
  return palette[i % palette.size()];
}

Image render_plot_lines(const std::vector<Series>& series, const PlotOptions& o) {
  Range xr, yr;
  for (const auto& s : series) {
    if (s.x.size() != s.y.size()) {
      throw std::invalid_argument(fmt::format("plot_lines: series '{}' has {} x and {} y values",
                                              s.label, s.x.size(), s.y.size()));
    }
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      if (!drawable(o, s.x[k], s.y[k])) continue;
      xr.add(s.x[k]);
      add_y(yr, o, s.y[k]);
    }
  }
  for (const auto& sh : o.shaded) {
    xr.add(sh.x_begin);
    xr.add(sh.x_end);
  }
  for (const auto& mk : o.marks) {
    xr.add(mk.x);
    add_y(yr, o, mk.y);
  }
  const auto xlim = resolve(xr, o.x_min, o.x_max, 0.0, "x");
  const auto ylim = resolve(yr, axis_y(o, o.y_min), axis_y(o, o.y_max), 0.05, "y", top_pad(o));
  return render(o, [&](cairo_t* cr) {
    const Axes a = draw_frame(cr, o, xlim, ylim);
    std::vector<LegendEntry> legend;
    cairo_save(cr);
    cairo_rectangle(cr, a.x0, a.y0, a.x1 - a.x0, a.y1 - a.y0);
    cairo_clip(cr);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    for (std::size_t i = 0; i < series.size(); ++i) {
      const auto& s = series[i];
      const Rgb c = s.color.value_or(default_color(i, series.size()));
      set_color(cr, c);
      cairo_set_line_width(cr, s.line_width_pt * o.dpi / 72.0);
      bool pen_down = false;
      for (std::size_t k = 0; k < s.x.size(); ++k) {
        if (!drawable(o, s.x[k], s.y[k])) {
          pen_down = false;
          continue;
        }
        if (pen_down) {
          cairo_line_to(cr, a.px(s.x[k]), a.py(s.y[k]));
        } else {
          cairo_move_to(cr, a.px(s.x[k]), a.py(s.y[k]));
          pen_down = true;
        }
      }
      cairo_stroke(cr);
      if (s.markers) {
        for (std::size_t k = 0; k < s.x.size(); ++k) {
          if (!drawable(o, s.x[k], s.y[k])) continue;
          cairo_new_sub_path(cr);
          cairo_arc(cr, a.px(s.x[k]), a.py(s.y[k]), 0.25 * a.font_px, 0.0,
                    2.0 * std::numbers::pi);
        }
        cairo_fill(cr);
      }
      if (!s.label.empty()) legend.push_back({s.label, c, true, s.markers});
    }
    cairo_restore(cr);
    draw_marks(cr, o, a);
    draw_legend(cr, o, a, legend);
  });
}

void plot_lines(const std::vector<Series>& series, const PlotOptions& options,
                const std::filesystem::path& path) {
  write_png(render_plot_lines(series, options), path, options.dpi);
}

Image render_points_with_error_bars(const std::vector<ErrorBarSeries>& series,
                                    const ErrorBarOptions& eo) {
  const PlotOptions& o = eo.plot;
  const double n = static_cast<double>(series.size());
  auto shift = [&](std::size_t i) { return (static_cast<double>(i) - 0.5 * (n - 1.0)) * eo.dodge; };
  Range xr, yr;
  for (std::size_t i = 0; i < series.size(); ++i) {
    for (const auto& p : series[i].points) {
      if (!drawable(o, p.x, p.y)) continue;
      xr.add(p.x + shift(i));
      add_y(yr, o, p.y);
      add_y(yr, o, p.y_low);
      add_y(yr, o, p.y_high);
    }
  }
  for (const auto& mk : o.marks) {
    xr.add(mk.x);
    add_y(yr, o, mk.y);
  }
  const auto xlim = resolve(xr, o.x_min, o.x_max, 0.06, "x");
  const auto ylim = resolve(yr, axis_y(o, o.y_min), axis_y(o, o.y_max), 0.05, "y", top_pad(o));
  return render(o, [&](cairo_t* cr) {
    const Axes a = draw_frame(cr, o, xlim, ylim);
    const double f = a.font_px;
    std::vector<LegendEntry> legend;
    cairo_save(cr);
    cairo_rectangle(cr, a.x0, a.y0, a.x1 - a.x0, a.y1 - a.y0);
    cairo_clip(cr);
    for (std::size_t i = 0; i < series.size(); ++i) {
      const auto& s = series[i];
      const Rgb c = s.color.value_or(default_color(i, series.size()));
      set_color(cr, c);
      auto pts = s.points;
      std::sort(pts.begin(), pts.end(),
                [](const ErrorBarPoint& l, const ErrorBarPoint& r) { return l.x < r.x; });
      if (s.connect) {
        cairo_set_line_width(cr, 0.12 * f);
        bool first = true;
        for (const auto& p : pts) {
          if (!drawable(o, p.x, p.y)) continue;
          if (first) cairo_move_to(cr, a.px(p.x + shift(i)), a.py(p.y));
          else cairo_line_to(cr, a.px(p.x + shift(i)), a.py(p.y));
          first = false;
        }
        cairo_stroke(cr);
      }
      cairo_set_line_width(cr, 0.14 * f);
      for (const auto& p : pts) {
        if (!drawable(o, p.x, p.y)) continue;
        const double x = a.px(p.x + shift(i));
        const double cap = 0.35 * f;
        cairo_move_to(cr, x, a.py(p.y_low));
        cairo_line_to(cr, x, a.py(p.y_high));
        cairo_move_to(cr, x - cap, a.py(p.y_low));
        cairo_line_to(cr, x + cap, a.py(p.y_low));
        cairo_move_to(cr, x - cap, a.py(p.y_high));
        cairo_line_to(cr, x + cap, a.py(p.y_high));
        cairo_stroke(cr);
        cairo_arc(cr, x, a.py(p.y), 0.3 * f, 0.0, 2.0 * std::numbers::pi);
        cairo_fill(cr);
      }
      if (!s.label.empty()) legend.push_back({s.label, c, s.connect, true});
    }
    cairo_restore(cr);
    draw_marks(cr, o, a);
    draw_legend(cr, o, a, legend);
  });
}

void plot_points_with_error_bars(const std::vector<ErrorBarSeries>& series,
                                 const ErrorBarOptions& options,
                                 const std::filesystem::path& path) {
  write_png(render_points_with_error_bars(series, options), path, options.plot.dpi);
}

}  // namespace wetsilo::io
