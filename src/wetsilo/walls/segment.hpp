// A wall is a line segment. Its ends may be rounded (a cap: contact with the
// end point) or open (no contact past the end): where two walls meet in a
// concave corner an open end avoids counting the corner twice; at a free lip
// (the outlet edge) a cap gives the corner contact.
#pragma once

#include <algorithm>
#include <limits>
#include <string>

#include "wetsilo/core/vec.hpp"

namespace wetsilo {

struct Segment {
  Vec a;
  Vec b;
  bool cap_a = true;
  bool cap_b = true;
  bool active = true;
  std::string name;
};

struct SegmentClosest {
  Vec point;        ///< closest point of the segment
  double distance;  ///< distance from the query point; +inf when past an open end
};

/// The closest point and the squared distance (+inf past an open end).
struct SegmentClosest2 {
  Vec point;
  double distance2;
};

/// A segment with its direction and 1/|b - a|^2 computed once (the force loop's form).
struct PreparedSegment {
  Vec a, ab;
  double inv_len2 = 0.0;  ///< 0 for a point
  bool cap_a = true, cap_b = true;
};

inline PreparedSegment prepare(const Segment& s) {
  const Vec ab = s.b - s.a;
  const double len2 = norm2(ab);
  return {s.a, ab, len2 > 0.0 ? 1.0 / len2 : 0.0, s.cap_a, s.cap_b};
}

inline SegmentClosest2 closest_on_segment2(const PreparedSegment& s, Vec p) {
  double t = dot(p - s.a, s.ab) * s.inv_len2;
  if (t <= 0.0) {
    if (!s.cap_a && s.inv_len2 > 0.0 && t < 0.0) return {s.a, std::numeric_limits<double>::infinity()};
    t = 0.0;
  } else if (t >= 1.0) {
    if (!s.cap_b && t > 1.0) return {s.a + s.ab, std::numeric_limits<double>::infinity()};
    t = 1.0;
  }
  const Vec c = s.a + t * s.ab;
  return {c, norm2(p - c)};
}

inline SegmentClosest closest_on_segment(const Segment& s, Vec p) {
  const Vec ab = s.b - s.a;
  const double len2 = norm2(ab);
  double t = len2 > 0.0 ? dot(p - s.a, ab) / len2 : 0.0;
  if (t <= 0.0) {
    if (!s.cap_a && len2 > 0.0 && t < 0.0) return {s.a, std::numeric_limits<double>::infinity()};
    t = 0.0;
  } else if (t >= 1.0) {
    if (!s.cap_b && t > 1.0) return {s.b, std::numeric_limits<double>::infinity()};
    t = 1.0;
  }
  const Vec c = s.a + t * ab;
  return {c, norm(p - c)};
}

}  // namespace wetsilo
