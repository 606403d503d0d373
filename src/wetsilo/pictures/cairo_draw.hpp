// What the plots and the snapshots share of cairo (not part of the public
// headers: they do not include cairo.h): owning pointers, a colour setter,
// and the drawing of one raster image.
#pragma once

#include <cairo.h>

#include <functional>
#include <memory>

#include "wetsilo/pictures/snapshot.hpp"

namespace wetsilo::io {

using CairoPtr = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;
using SurfacePtr = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;

inline void set_color(cairo_t* cr, Rgb c, double alpha = 1.0) { cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha); }

/// draw(cr) on a fresh ARGB32 surface of width x height pixels, returned as
/// an Image; a cairo error throws std::runtime_error("WHO: cairo: ...").
/// The caller checks the size.
Image draw_image(int width, int height, const char* who, const std::function<void(cairo_t*)>& draw);

}  // namespace wetsilo::io
