// Plots: configured size, not blank inside the axes, series colours drawn,
// ticks, bad input; and the example pictures (paper Figs. 6-8 look-alikes).
#include <cairo.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "wetsilo/pictures/plot.hpp"

namespace fs = std::filesystem;
using namespace wetsilo::io;

namespace {

fs::path picture_dir() {
  const char* keep = std::getenv("WETSILO_PICTURES_DIR");
  fs::path dir = keep ? fs::path(keep) : fs::path(::testing::TempDir()) / "wetsilo_plot";
  fs::create_directories(dir);
  return dir;
}

struct PngInfo {
  int width = 0, height = 0;
  long non_white_centre = 0;  ///< non-white pixels in the middle 60 % (inside the axes)
  long series_colored = 0;    ///< pixels close to `color`
};

PngInfo inspect(const fs::path& p, Rgb color = series_color(0)) {
  PngInfo info;
  cairo_surface_t* s = cairo_image_surface_create_from_png(p.c_str());
  if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(s);
    ADD_FAILURE() << "cannot read " << p;
    return info;
  }
  info.width = cairo_image_surface_get_width(s);
  info.height = cairo_image_surface_get_height(s);
  const int stride = cairo_image_surface_get_stride(s);
  const unsigned char* d = cairo_image_surface_get_data(s);
  const Rgb c0 = color;
  for (int y = info.height / 5; y < info.height * 4 / 5; ++y) {
    for (int x = info.width / 5; x < info.width * 4 / 5; ++x) {
      const unsigned char* px = d + y * stride + 4 * x;  // B, G, R, A
      if (px[0] < 250 || px[1] < 250 || px[2] < 250) ++info.non_white_centre;
      if (std::abs(px[2] - c0.r * 255) < 12 && std::abs(px[1] - c0.g * 255) < 12 &&
          std::abs(px[0] - c0.b * 255) < 12) {
        ++info.series_colored;
      }
    }
  }
  cairo_surface_destroy(s);
  return info;
}

/// A made-up wall pressure signal: rises while filling, steady while settling,
/// fluctuates with a peak during discharge (the shape of the paper's Fig. 6).
std::vector<double> pressure(const std::vector<double>& t, double scale, double peak_at) {
  std::vector<double> p;
  for (double s : t) {
    double v = s < 0.4 ? 2500.0 * s / 0.4 : 2500.0;
    if (s > 0.7) {
      v *= 0.7 + 0.25 * std::sin(60.0 * s) * std::sin(7.0 * s);
      v += 2500.0 * std::exp(-(s - peak_at) * (s - peak_at) / 0.0004);
    }
    p.push_back(scale * v);
  }
  return p;
}

/// Wilson 95 % interval of k successes in n trials.
ErrorBarPoint wilson(double x, int k, int n) {
  const double z = 1.959963984540054;
  const double p = static_cast<double>(k) / n;
  const double den = 1.0 + z * z / n;
  const double centre = (p + z * z / (2.0 * n)) / den;
  const double half = z * std::sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / den;
  return {x, p, centre - half, centre + half};
}

}  // namespace

TEST(PicturePlot, NiceTicks) {
  EXPECT_EQ(nice_ticks(0.0, 1.0, 5), (std::vector<double>{0.0, 0.2, 0.4, 0.6, 0.8, 1.0}));
  EXPECT_EQ(nice_ticks(-3.0, 7.0, 5), (std::vector<double>{-2.0, 0.0, 2.0, 4.0, 6.0}));
  EXPECT_EQ(nice_ticks(0.0, 10.0, 4), (std::vector<double>{0.0, 2.5, 5.0, 7.5, 10.0}));
  EXPECT_TRUE(nice_ticks(1.0, 1.0, 5).empty());
  const auto t = nice_ticks(0.0, 10.0, 4);
  EXPECT_EQ(format_tick(2.5, t), "2.5");
  EXPECT_EQ(format_tick(10.0, t), "10.0");
  EXPECT_EQ(format_tick(4.0, nice_ticks(0.0, 10.0, 5)), "4");
}

TEST(PicturePlot, LinePlotSizeAndNotBlank) {
  std::vector<double> t;
  for (int k = 0; k <= 1500; ++k) t.push_back(1.5 * k / 1500.0);
  const auto dry = pressure(t, 1.0, 0.95);
  const auto wet = pressure(t, 0.8, 1.1);
  std::size_t peak = 0;
  for (std::size_t k = 0; k < dry.size(); ++k) {
    if (dry[k] > dry[peak]) peak = k;
  }
  PlotOptions o;
  o.width_px = 1000;
  o.height_px = 600;
  o.title = "Wall normal stress at probe 1 (bottom of the right wall)";
  o.x_label = "time t [s]";
  o.y_label = "wall normal stress [Pa]";
  o.shaded = {{0.0, 0.4, "filling"}, {0.4, 0.7, "settling"}, {0.7, 1.5, "discharge"}};
  o.legend_position = LegendPosition::top_left;
  o.marks = {{t[peak], dry[peak], "peak (dry), t = " + std::to_string(t[peak]).substr(0, 5) + " s"}};
  const fs::path png = picture_dir() / "plot_wall_pressure.png";
  plot_lines({{"dry: linear spring-dashpot", t, dry}, {"wet: liquid bridge", t, wet}}, o, png);
  const PngInfo info = inspect(png);
  EXPECT_EQ(info.width, 1000);
  EXPECT_EQ(info.height, 600);
  EXPECT_GT(info.non_white_centre, 20000);
  EXPECT_GT(info.series_colored, 500);

  // Bad input is refused with a message.
  EXPECT_THROW(plot_lines({{"bad", {0.0, 1.0}, {1.0}}}, o, picture_dir() / "bad.png"),
               std::invalid_argument);
  EXPECT_THROW(plot_lines({{"empty", {}, {}}}, PlotOptions{}, picture_dir() / "bad.png"),
               std::invalid_argument);
}

TEST(PicturePlot, TenProbesAllPlotted) {
  std::vector<double> t;
  for (int k = 0; k <= 600; ++k) t.push_back(1.5 * k / 600.0);
  std::vector<Series> probes;
  for (int i = 0; i < 10; ++i) {
    probes.push_back({"probe " + std::to_string(i + 1), t, pressure(t, 1.0 - 0.09 * i, 0.9)});
  }
  PlotOptions o;
  o.x_label = "time t [s]";
  o.y_label = "wall normal stress [Pa]";
  o.shaded = {{0.0, 0.4, "filling"}, {0.4, 0.7, "settling"}, {0.7, 1.5, "discharge"}};
  const fs::path png = picture_dir() / "plot_ten_probes.png";
  plot_lines(probes, o, png);
  const PngInfo info = inspect(png);
  EXPECT_EQ(info.width, o.width_px);
  EXPECT_EQ(info.height, o.height_px);
  // More than 8 series: ordered viridis colours, each one present.
  for (int i = 0; i < 10; ++i) {
    EXPECT_GT(inspect(png, viridis(0.9 * i / 9.0)).series_colored, 100) << "probe " << i + 1;
  }
}

TEST(PicturePlot, JammingProbabilityWithWilsonBars) {
  const std::vector<double> xi = {2.5, 3.0, 3.5, 4.0, 4.5, 5.0};
  const std::vector<std::vector<int>> jams = {
      {100, 97, 80, 45, 12, 2}, {100, 90, 62, 25, 5, 0}, {100, 99, 91, 70, 33, 9}};
  const std::vector<std::string> names = {"polydisperse, dry", "monodisperse, dry",
                                          "polydisperse, wet F_cmax = 1 N"};
  std::vector<ErrorBarSeries> series;
  for (std::size_t c = 0; c < names.size(); ++c) {
    ErrorBarSeries s{names[c], {}, std::nullopt, true};
    for (std::size_t k = 0; k < xi.size(); ++k) s.points.push_back(wilson(xi[k], jams[c][k], 100));
    series.push_back(s);
  }
  ErrorBarOptions o;
  o.plot.width_px = 900;
  o.plot.height_px = 600;
  o.plot.x_label = "xi = D / (2 R_ave)";
  o.plot.y_label = "jamming probability P_J";
  o.plot.title = "P_J with 95 % Wilson intervals, 100 trials each";
  o.plot.y_min = 0.0;
  o.plot.y_max = 1.05;
  o.dodge = 0.04;
  o.plot.legend_position = LegendPosition::bottom_left;
  const fs::path png = picture_dir() / "plot_jamming_probability.png";
  plot_points_with_error_bars(series, o, png);
  const PngInfo info = inspect(png);
  EXPECT_EQ(info.width, 900);
  EXPECT_EQ(info.height, 600);
  EXPECT_GT(info.non_white_centre, 5000);
  EXPECT_GT(info.series_colored, 300);
  EXPECT_THROW(plot_points_with_error_bars(series, o, "/nonexistent_dir/p.png"), std::runtime_error);
  EXPECT_THROW(plot_points_with_error_bars({}, o, picture_dir() / "none.png"), std::invalid_argument);
}
