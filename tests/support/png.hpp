// PNG files read back for tests: pixels through cairo, the pHYs dpi, raw bytes.
#pragma once

#include <cairo.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "wetsilo/pictures/snapshot.hpp"

namespace wetsilo::testing {

inline std::string read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct Png {
  int width = 0, height = 0;
  io::Image image;
};

/// Reads a PNG back through cairo into an Image.
inline Png read_png(const std::filesystem::path& p) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(p.c_str());
  Png out;
  if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(s);
    ADD_FAILURE() << "cannot read " << p;
    return out;
  }
  out.width = cairo_image_surface_get_width(s);
  out.height = cairo_image_surface_get_height(s);
  out.image.width = out.width;
  out.image.height = out.height;
  const int stride = cairo_image_surface_get_stride(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  for (int y = 0; y < out.height; ++y) {
    out.image.bgra.insert(out.image.bgra.end(), data + y * stride, data + y * stride + 4 * out.width);
  }
  cairo_surface_destroy(s);
  return out;
}

/// The pixels per metre of the PNG's pHYs chunk, or -1 when there is none.
inline long phys_ppm(const std::string& png) {
  const auto at = png.find("pHYs");
  if (at == std::string::npos || at + 13 > png.size()) return -1;
  auto byte = [&](std::size_t k) { return static_cast<unsigned char>(png[k]); };
  const long x = (long{byte(at + 4)} << 24) | (long{byte(at + 5)} << 16) | (long{byte(at + 6)} << 8) |
                 long{byte(at + 7)};
  return byte(at + 12) == 1 ? x : -1;
}

}  // namespace wetsilo::testing
