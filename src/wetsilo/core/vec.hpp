// Small fixed-size vector for the 2D engine.
//
// The engine is written against `Vec` (position, velocity, force) and `Spin`
// (angular velocity, torque): in 2D a spin is a scalar (the z component), in
// 3D it would be a Vec3. Code that needs the cross products goes through
// cross(spin, r) and cross(a, b) below, so a 3D build swaps these types and
// the three functions, not the engine.
#pragma once

#include <cmath>

namespace wetsilo {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;

  constexpr Vec2() = default;
  constexpr Vec2(double x_, double y_) : x(x_), y(y_) {}

  constexpr Vec2& operator+=(Vec2 o) { x += o.x; y += o.y; return *this; }
  constexpr Vec2& operator-=(Vec2 o) { x -= o.x; y -= o.y; return *this; }
  constexpr Vec2& operator*=(double s) { x *= s; y *= s; return *this; }
  constexpr Vec2& operator/=(double s) { x /= s; y /= s; return *this; }
  friend constexpr Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
  friend constexpr Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
  friend constexpr Vec2 operator-(Vec2 a) { return {-a.x, -a.y}; }
  friend constexpr Vec2 operator*(Vec2 a, double s) { return {a.x * s, a.y * s}; }
  friend constexpr Vec2 operator*(double s, Vec2 a) { return {a.x * s, a.y * s}; }
  friend constexpr Vec2 operator/(Vec2 a, double s) { return {a.x / s, a.y / s}; }
  friend constexpr bool operator==(Vec2 a, Vec2 b) = default;
};

constexpr double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
inline double norm(Vec2 a) { return std::sqrt(dot(a, a)); }
constexpr double norm2(Vec2 a) { return dot(a, a); }
/// z component of a x b.
constexpr double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
/// (0,0,w) x r : the velocity of a point at r from the centre of a body spinning at w.
constexpr Vec2 cross(double w, Vec2 r) { return {-w * r.y, w * r.x}; }
/// Rotates a by the angle whose cosine and sine are c and s.
constexpr Vec2 rotate(Vec2 a, double c, double s) { return {c * a.x - s * a.y, s * a.x + c * a.y}; }
/// Perpendicular (rotated +90 degrees).
constexpr Vec2 perp(Vec2 a) { return {-a.y, a.x}; }
/// Turns a vector that lay in the tangent plane of an earlier normal into the
/// tangent plane of the unit normal n, keeping its length: the projection
/// s - (s.n) n rescaled to |s|. In 2D the tangent plane is the line of
/// t = perp(n), so this is sign(s.t) |s| t: one square root, no division.
/// (A vector along n has no tangential part: zero.)
inline Vec2 rotate_to_tangent(Vec2 s, Vec2 n) {
  const Vec2 t = perp(n);
  const double st = dot(s, t);
  if (st == 0.0) return {};
  const double len = std::sqrt(dot(s, s));
  return (st > 0.0 ? len : -len) * t;
}

using Vec = Vec2;
using Spin = double;
inline constexpr int kDim = 2;

}  // namespace wetsilo
