#include "wetsilo/silo/geometry.hpp"

#include <algorithm>
#include <cmath>

#include "wetsilo/core/constants.hpp"

namespace wetsilo {

SiloGeometry::SiloGeometry(const SiloGeometrySpec& s)
    : height(s.height), width(s.width), outlet(s.outlet_width), alpha(s.hopper_angle_deg * kPi / 180.0) {
  hopper_height = 0.5 * (width - outlet) * std::tan(alpha);
  const double h = hopper_height;
  const Vec lip_l{-0.5 * outlet, 0.0}, lip_r{0.5 * outlet, 0.0};
  const Vec top_l{-0.5 * width, h}, top_r{0.5 * width, h};
  // Joints between walls are concave corners: open ends there; the outlet
  // lips and the top ends are free: capped.
  walls_ = {
      {lip_l, top_l, true, false, true, "left_hopper"},
      {lip_r, top_r, true, false, true, "right_hopper"},
      {top_l, {-0.5 * width, height}, false, true, true, "left_wall"},
      {top_r, {0.5 * width, height}, false, true, true, "right_wall"},
      {lip_l, lip_r, false, false, true, "gate"},
  };
}

double SiloGeometry::half_width(double y) const {
  if (y >= hopper_height) return 0.5 * width;
  return 0.5 * outlet + y / std::tan(alpha);
}

double SiloGeometry::area_below(double top) const {
  top = std::clamp(top, 0.0, height);
  if (alpha <= 0.0) return width * top;
  const double yh = std::min(top, hopper_height);
  double a = outlet * yh + yh * yh / std::tan(alpha);
  if (top > hopper_height) a += width * (top - hopper_height);
  return a;
}

double SiloGeometry::height_for_area(double area) const {
  double lo = 0.0, hi = height;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (area_below(mid) < area ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double SiloGeometry::clearance(Vec p) const {
  if (p.y < 0.0 || p.y > height || std::abs(p.x) > half_width(p.y)) return -1.0;
  double d = p.y;  // the gate / outlet line
  for (const Segment& w : walls_) d = std::min(d, closest_on_segment(w, p).distance);
  return d;
}

double SiloGeometry::right_wall_length() const {
  return norm(Vec{0.5 * width, hopper_height} - Vec{0.5 * outlet, 0.0}) + (height - hopper_height);
}

double SiloGeometry::arc_length_at_height(double y) const {
  const double hop = norm(Vec{0.5 * width, hopper_height} - Vec{0.5 * outlet, 0.0});
  if (y >= hopper_height) return hop + (std::min(y, height) - hopper_height);
  return hopper_height > 0.0 ? hop * std::max(y, 0.0) / hopper_height : 0.0;
}

Vec SiloGeometry::right_wall_point(double s) const {
  const Vec lip{0.5 * outlet, 0.0}, top{0.5 * width, hopper_height};
  const double hop = norm(top - lip);
  if (s <= hop) return lip + (hop > 0.0 ? s / hop : 0.0) * (top - lip);
  return {0.5 * width, hopper_height + (s - hop)};
}

double SiloGeometry::arc_length_of(Vec p) const {
  const Vec lip{0.5 * outlet, 0.0}, top{0.5 * width, hopper_height};
  const double hop = norm(top - lip);
  if (p.y > hopper_height || hop == 0.0) return hop + std::max(p.y - hopper_height, 0.0);
  return std::clamp(norm(p - lip), 0.0, hop);
}

}  // namespace wetsilo
