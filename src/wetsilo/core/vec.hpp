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
/// Tangential quantities of a contact (spring, force, slip velocity). In 2D
/// the tangent plane of a contact with unit normal n is the line of
/// t = perp(n), so a tangential quantity is its signed component along t (in
/// 3D it would be a Vec3 in the plane, as Spin is a Vec3 there). A spring kept
/// as this component turns with the contact by itself, its length kept: the
/// rotation into the new tangent plane costs nothing (no square root).
using Tangent = double;
/// The component of v along the tangent t = perp(n).
constexpr double tangential_part(Vec2 v, Vec2 n) { return dot(v, perp(n)); }
/// The vector of a tangential quantity s of the contact with normal n.
constexpr Vec2 tangent_vector(double s, Vec2 n) { return s * perp(n); }
/// Length of a tangential quantity.
inline double magnitude(double s) { return std::abs(s); }

using Vec = Vec2;
using Spin = double;
inline constexpr int kDim = 2;

}  // namespace wetsilo
