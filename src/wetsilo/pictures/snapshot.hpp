// Snapshot pictures of a Frame (paper Figs. 4-5): the silo walls, particles
// coloured through a viridis colour map with its colour bar, force chains as
// lines between centres whose width is proportional to the normal force,
// bonds and liquid bridges drawn distinctly, the wall probes with labels, a
// jam arch outlined in red, a scale bar, and the time and phase.
//
// Drawn with cairo (toy text API, DejaVu Sans through fontconfig). Output is
// deterministic: the same Frame and options give the same bytes.
//
// Sizes of lines and text are given in points (1/72 in) and converted with
// `dpi`; the PNG carries a pHYs chunk with that dpi (cairo writes none).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "wetsilo/pictures/frame.hpp"

namespace wetsilo::io {

struct Rgb {
  double r = 0.0, g = 0.0, b = 0.0;  ///< each in [0, 1]
  friend bool operator==(const Rgb&, const Rgb&) = default;
};

/// Perceptually uniform viridis colour map (matplotlib's, sampled at 17 knots
/// and interpolated linearly); t is clamped to [0, 1].
Rgb viridis(double t);

/// An opaque picture in cairo's ARGB32 layout: rows of `width` pixels, no
/// padding, each pixel the bytes B, G, R, A (little-endian ARGB32). This is
/// ffmpeg's `bgra` raw video format.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> bgra;

  /// The colour at pixel (px, py), (0, 0) the top-left corner, as 0..255.
  struct Pixel {
    std::uint8_t r, g, b, a;
  };
  Pixel at(int px, int py) const;
};

/// Writes `image` as PNG with a pHYs chunk for `dpi`; throws std::runtime_error.
void write_png(const Image& image, const std::filesystem::path& path, double dpi);

enum class ColorBy { speed, radius, scalar, uniform };

/// A rectangle of the world [m].
struct ViewBox {
  double x_min = 0.0, y_min = 0.0, x_max = 1.0, y_max = 1.0;
};

struct SnapshotOptions {
  int width_px = 800;
  int height_px = 1200;
  double dpi = 150.0;  ///< converts the point sizes below, and is stored in the PNG
  double margin_pt = 14.0;
  /// World region to show; default: the walls' bounding box (the particles'
  /// when there are no walls), so that every frame of a run has the same view.
  std::optional<ViewBox> view = std::nullopt;

  ColorBy color_by = ColorBy::speed;
  std::optional<double> color_min = std::nullopt;  ///< default: 0 for speed, data minimum otherwise
  std::optional<double> color_max = std::nullopt;  ///< default: data maximum
  Rgb uniform_color{0.62, 0.66, 0.72};
  double particle_opacity = 1.0;  ///< lower it to let force chains stand out
  bool draw_colorbar = true;

  bool draw_contacts = true;
  double max_chain_width_pt = 3.0;  ///< width of the line at the largest |normal force|
  std::optional<double> force_max = std::nullopt;  ///< [N] force drawn at full width; default: data maximum
  double min_force_fraction = 0.02;  ///< lines below this fraction of force_max are not drawn
  bool draw_bonds = true;
  bool draw_bridges = true;

  bool draw_walls = true;
  double wall_width_pt = 2.5;
  bool draw_inactive_gate = true;  ///< as a thin dashed line
  bool draw_outlet = true;
  bool draw_probes = true;
  bool draw_highlight = true;
  bool draw_scale_bar = true;
  double scale_bar_length = 0.01;  ///< [m]
  bool draw_text = true;           ///< time and phase, top-left
  std::string title;               ///< drawn after the time and phase when not empty
  double font_pt = 9.0;
};

/// The world -> pixel map of a snapshot: equal scale on both axes, the view
/// centred in the drawing area (the picture less the margins, the text band
/// and the colour bar's column).
struct ViewTransform {
  double scale = 1.0;  ///< pixels per metre
  double offset_x = 0.0;
  double offset_y = 0.0;
  double px(double x) const { return offset_x + scale * x; }
  double py(double y) const { return offset_y - scale * y; }  ///< y up in the world
};

ViewTransform make_view_transform(const Frame& frame, const SnapshotOptions& options);

/// The value a particle is coloured by (speed [m/s], radius [mm], scalar).
double color_value(const FrameParticle& p, ColorBy by);

/// The colour range [lo, hi] used for `frame` (options' limits or the data's).
std::pair<double, double> color_range(const Frame& frame, const SnapshotOptions& options);

Image render_snapshot_image(const Frame& frame, const SnapshotOptions& options);

/// Renders to `path`; the extension picks the format: .png, .svg or .pdf
/// (vector formats are width_px x height_px points at 72 per inch times
/// 72/dpi, i.e. the same physical size as the PNG).
void render_snapshot(const Frame& frame, const SnapshotOptions& options,
                     const std::filesystem::path& path);

}  // namespace wetsilo::io
