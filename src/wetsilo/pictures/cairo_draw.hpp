// What the plots and the snapshots share of cairo (not part of the public
// headers: they do not include cairo.h): owning pointers, a colour setter,
// anchored text, and the drawing of one raster image.
#pragma once

#include <cairo.h>

#include <functional>
#include <memory>
#include <string>

#include "wetsilo/pictures/snapshot.hpp"

namespace wetsilo::io {

using CairoPtr = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;
using SurfacePtr = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;

inline void set_color(cairo_t* cr, Rgb c, double alpha = 1.0) { cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha); }

/// Draws `text` with its anchor at (x, y): ax, ay in {0, 0.5, 1} are the
/// fraction of the text's width / height left of / above the anchor.
inline void draw_text(cairo_t* cr, double x, double y, const std::string& text, double ax, double ay) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, text.c_str(), &e);
  cairo_move_to(cr, x - e.x_bearing - ax * e.width, y - e.y_bearing - ay * e.height);
  cairo_show_text(cr, text.c_str());
}

/// How far `text` moves the current point (its advance in x).
inline double text_advance(cairo_t* cr, const std::string& text) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, text.c_str(), &e);
  return e.x_advance;
}

/// draw(cr) on a fresh ARGB32 surface of width x height pixels, returned as
/// an Image; a cairo error throws std::runtime_error("WHO: cairo: ...").
/// The caller checks the size.
Image draw_image(int width, int height, const char* who, const std::function<void(cairo_t*)>& draw);

}  // namespace wetsilo::io
