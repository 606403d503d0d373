// One picture's worth of state: what the snapshot, VTK and movie writers draw.
//
// Plain data in SI units with no dependency on the engine, so that the
// simulation fills a Frame (sim/silo code copies its arrays into it) and the
// writers never see engine types. A Frame can also be built by hand (tests).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace wetsilo::io {

struct FrameParticle {
  double x = 0.0;       ///< centre [m]
  double y = 0.0;       ///< centre [m]
  double radius = 0.0;  ///< [m]
  double vx = 0.0;      ///< [m/s]
  double vy = 0.0;      ///< [m/s]
  double omega = 0.0;   ///< angular velocity about z [rad/s]
  double fx = 0.0;      ///< total force [N]
  double fy = 0.0;      ///< total force [N]
  int contact_count = 0;
  double scalar = 0.0;  ///< optional per-particle value (see Frame::scalar_name)
};

struct FrameWall {
  double x1 = 0.0, y1 = 0.0, x2 = 0.0, y2 = 0.0;  ///< segment end points [m]
  bool is_gate = false;
  bool active = true;  ///< a removed gate is kept but inactive
};

enum class ContactKind : std::uint8_t { contact = 0, bond = 1, bridge = 2 };

/// A particle-particle interaction drawn as a line between the two centres.
struct FrameContact {
  std::uint32_t i = 0;  ///< index into Frame::particles
  std::uint32_t j = 0;
  double normal_force = 0.0;  ///< [N]; sign as the engine reports it, drawn by magnitude
  ContactKind kind = ContactKind::contact;
};

struct FrameProbe {
  double x = 0.0;  ///< [m]
  double y = 0.0;  ///< [m]
  std::string label;  ///< "1".."10" for the paper's wall probes
};

struct FrameOutlet {
  double x_left = 0.0;   ///< [m]
  double x_right = 0.0;  ///< [m]
  double y = 0.0;        ///< [m]
};

struct Frame {
  double time = 0.0;  ///< [s]
  std::string phase;  ///< "filling", "settling", "discharge", ...
  std::vector<FrameParticle> particles;
  std::vector<FrameWall> walls;
  std::vector<FrameContact> contacts;
  std::vector<FrameProbe> probes;
  std::vector<std::uint32_t> highlighted;  ///< particle indices, e.g. a jam arch
  std::optional<FrameOutlet> outlet = std::nullopt;
  /// Name and unit of FrameParticle::scalar; empty when it is unused.
  std::string scalar_name;
  std::string scalar_unit;
};

}  // namespace wetsilo::io
