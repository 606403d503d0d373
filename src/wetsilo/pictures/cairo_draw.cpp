#include "wetsilo/pictures/cairo_draw.hpp"

#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <string>

namespace wetsilo::io {

Image draw_image(int width, int height, const char* who, const std::function<void(cairo_t*)>& draw) {
  SurfacePtr surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height), cairo_surface_destroy);
  CairoPtr cr(cairo_create(surface.get()), cairo_destroy);
  draw(cr.get());
  if (cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error(std::string(who) + ": cairo: " + cairo_status_to_string(cairo_status(cr.get())));
  cairo_surface_flush(surface.get());
  Image img;
  img.width = width;
  img.height = height;
  const auto row = static_cast<std::size_t>(width) * 4;
  img.bgra.resize(row * static_cast<std::size_t>(height));
  const unsigned char* src = cairo_image_surface_get_data(surface.get());
  const auto stride = static_cast<std::size_t>(cairo_image_surface_get_stride(surface.get()));
  for (int y = 0; y < height; ++y)
    std::memcpy(img.bgra.data() + static_cast<std::size_t>(y) * row, src + static_cast<std::size_t>(y) * stride, row);
  return img;
}

}  // namespace wetsilo::io
