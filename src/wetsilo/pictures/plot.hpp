// Line plots (wall pressure vs time, paper Fig. 6; discharged mass vs time)
// and points with error bars (P_J vs xi with Wilson intervals, Figs. 7-8).
//
// Library choice: drawn with cairo here, not PLplot. PLplot 5.15 (Debian
// libplplot-dev + plplot-driver-cairo) was tried: it builds cleanly with our
// warnings and its pngcairo output is byte-for-byte repeatable, but it keeps
// one process-wide plotting state (not thread-safe, while a study runs many
// simulations side by side), loads its drivers as run-time plugins, and on an
// unwritable output path it retries and then calls exit() from inside the
// library ("PLPLOT ERROR, IMMEDIATE EXIT"), which would end a whole study.
// Axes, ticks, legend and error bars are ~500 lines of cairo, which also
// gives the plots the same fonts and colours as the snapshots.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "wetsilo/pictures/snapshot.hpp"

namespace wetsilo::io {

/// About `target` "nice" tick values (1, 2, 2.5 or 5 x 10^k steps) within [lo, hi].
std::vector<double> nice_ticks(double lo, double hi, int target);

/// A tick label with as many decimals as the ticks' spacing needs.
std::string format_tick(double value, const std::vector<double>& ticks);

/// The i-th colour of the qualitative palette used for series (Okabe-Ito).
/// Plots of more than 8 series without colours of their own (e.g. the 10
/// wall probes) take ordered colours from viridis instead, so none repeat.
Rgb series_color(std::size_t i);

struct Series {
  std::string label;       ///< legend entry; empty: not in the legend
  std::vector<double> x;   ///< same length as y; a NaN breaks the line
  std::vector<double> y;
  std::optional<Rgb> color = std::nullopt;  ///< default: series_color(index)
  double line_width_pt = 1.2;
  bool markers = false;  ///< a dot at each point as well
};

/// A shaded band over x in [x_begin, x_end] (e.g. the filling, settling and
/// discharge phases), with its label at the top of the axes.
struct ShadedInterval {
  double x_begin = 0.0;
  double x_end = 0.0;
  std::string label;
  std::optional<Rgb> color = std::nullopt;  ///< default: light greys/blues in turn
};

/// A marked point (e.g. the bottom probe's peak) with a label beside it.
struct MarkedPoint {
  double x = 0.0;
  double y = 0.0;
  std::string label;
  Rgb color{0.85, 0.10, 0.10};
};

enum class LegendPosition { top_right, top_left, bottom_right, bottom_left };

struct PlotOptions {
  int width_px = 1200;
  int height_px = 750;
  double dpi = 150.0;  ///< converts the point sizes, and is stored in the PNG
  double font_pt = 9.0;
  std::string title;
  std::string x_label;
  std::string y_label;
  std::optional<double> x_min = std::nullopt, x_max = std::nullopt, y_min = std::nullopt,
                        y_max = std::nullopt;  ///< default: data range (+5 % in y)
  /// y on a logarithmic scale, ticks at the decades (and at 2 and 5 times
  /// them when the range spans less than two); values <= 0 are not drawn
  /// (a line breaks there, an error bar reaching them is cut at the axis).
  bool log_y = false;
  bool legend = true;
  LegendPosition legend_position = LegendPosition::top_right;
  bool grid = true;
  std::vector<ShadedInterval> shaded;
  std::vector<MarkedPoint> marks;
};

Image render_plot_lines(const std::vector<Series>& series, const PlotOptions& options);
/// Writes a PNG; throws std::invalid_argument on bad input (x/y lengths differ,
/// no finite data) and std::runtime_error when the file cannot be written.
void plot_lines(const std::vector<Series>& series, const PlotOptions& options,
                const std::filesystem::path& path);

/// One measured value with its interval, e.g. P_J and its 95 % Wilson bounds.
struct ErrorBarPoint {
  double x = 0.0;
  double y = 0.0;
  double y_low = 0.0;
  double y_high = 0.0;
};

/// One condition (size distribution x contact model x F_cmax).
struct ErrorBarSeries {
  std::string label;
  std::vector<ErrorBarPoint> points;
  std::optional<Rgb> color = std::nullopt;
  bool connect = true;  ///< join the points by a line
};

struct ErrorBarOptions {
  PlotOptions plot;
  /// Shifts series k by (k - (n-1)/2) * dodge in x so that bars at the same x
  /// do not hide each other; 0 for none.
  double dodge = 0.0;
};

Image render_points_with_error_bars(const std::vector<ErrorBarSeries>& series,
                                    const ErrorBarOptions& options);
void plot_points_with_error_bars(const std::vector<ErrorBarSeries>& series,
                                 const ErrorBarOptions& options,
                                 const std::filesystem::path& path);

}  // namespace wetsilo::io
