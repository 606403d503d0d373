// The planar silo of the paper (Fig. 4): a hopper whose straight walls make
// alpha with the horizontal and end at a centred outlet of width D on the
// line y = 0, vertical walls above it up to y = H, a gate closing the outlet.
// alpha = 0 gives a flat-bottomed silo.
#pragma once

#include <vector>

#include "wetsilo/silo/spec.hpp"
#include "wetsilo/walls/segment.hpp"

namespace wetsilo {

struct SiloGeometry {
  double height = 0, width = 0, outlet = 0, alpha = 0;  ///< alpha in radians
  double hopper_height = 0;                             ///< (W - D)/2 tan alpha

  explicit SiloGeometry(const SiloGeometrySpec& s);

  /// Interior half-width at height y (0 <= y <= H).
  [[nodiscard]] double half_width(double y) const;
  /// Interior area between y = 0 and y = top.
  [[nodiscard]] double area_below(double top) const;
  /// Height whose interior area below is `area`.
  [[nodiscard]] double height_for_area(double area) const;
  /// Distance from p to the nearest silo wall (gate included), or negative outside.
  [[nodiscard]] double clearance(Vec p) const;

  /// The walls, in this order: left hopper, right hopper, left vertical, right vertical, gate.
  [[nodiscard]] const std::vector<Segment>& walls() const { return walls_; }
  static constexpr std::size_t kLeftHopper = 0, kRightHopper = 1, kLeftVertical = 2, kRightVertical = 3, kGate = 4;

  /// The right wall as a path from the outlet edge upwards: arc length of a
  /// point on it, and the point at an arc length.
  [[nodiscard]] double right_wall_length() const;
  [[nodiscard]] double arc_length_at_height(double y) const;
  [[nodiscard]] Vec right_wall_point(double s) const;
  [[nodiscard]] double arc_length_of(Vec p) const;

 private:
  std::vector<Segment> walls_;
};

}  // namespace wetsilo
