// A hand-made Frame that looks like the paper's silo (Figs. 4-5), for the
// picture tests and the example images: H = 0.5 m, W = 0.25 m, a 60 degree
// hopper with outlet D, particles of radius 1 mm on a triangular lattice in
// the hopper, "force chains" that grow with depth, some bonds and liquid
// bridges, 10 probes on the right hopper wall and an arch over the outlet.
// No physics: only made to exercise every drawing feature deterministically.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include "wetsilo/pictures/frame.hpp"

namespace wetsilo::testing {

inline io::Frame demo_silo_frame(int max_particles = 1000, double outlet = 0.01) {
  io::Frame f;
  f.time = 1.2345;
  f.phase = "discharge";
  f.scalar_name = "bridges";
  const double H = 0.5, W = 0.25, r = 0.001;
  const double tan_a = std::tan(60.0 * 3.14159265358979323846 / 180.0);
  const double half = 0.5 * W, d = 0.5 * outlet;
  const double y_h = (half - d) * tan_a;  // top of the hopper
  f.walls = {{-d, 0.0, -half, y_h}, {d, 0.0, half, y_h}, {-half, y_h, -half, H},
             {half, y_h, half, H},  {-d, 0.0, d, 0.0, true, false}};
  f.outlet = io::FrameOutlet{-d, d, 0.0};

  // Triangular lattice inside the hopper, one radius clear of the walls.
  const double dy = r * std::sqrt(3.0);
  double top = 0.0;
  for (int row = 0; static_cast<int>(f.particles.size()) < max_particles; ++row) {
    const double y = r * 1.2 + row * dy;
    const double x_edge = d + y / tan_a - r * 1.2;  // inner edge of the hopper at y
    // Sites x = (2k + row % 2) r of one lattice, so neighbours touch at 60 degrees.
    const int k_max = static_cast<int>(std::floor((x_edge - r) / (2.0 * r))) + 1;
    for (int k = -k_max; k <= k_max; ++k) {
      const double x = (2.0 * k + (row % 2)) * r;
      if (std::abs(x) > x_edge - r) continue;
      if (static_cast<int>(f.particles.size()) >= max_particles) break;
      io::FrameParticle p;
      p.x = x;
      p.y = y;
      p.radius = r;
      p.vx = 0.05 * std::sin(40.0 * x);
      p.vy = -0.4 * std::exp(-(x * x + y * y) / (0.03 * 0.03));  // fast near the outlet
      p.omega = 10.0 * x;
      p.fx = 1e-3 * x;
      p.fy = -0.0387;
      f.particles.push_back(p);
      top = y;
    }
  }
  const auto n = static_cast<std::uint32_t>(f.particles.size());
  // Neighbours on the lattice: normal force grows with depth and varies
  // along chains (a fixed hash, so the picture is the same every time).
  for (std::uint32_t i = 0; i < n; ++i) {
    for (std::uint32_t j = i + 1; j < n && j < i + 400; ++j) {
      const double ddx = f.particles[j].x - f.particles[i].x;
      const double ddy = f.particles[j].y - f.particles[i].y;
      if (ddx * ddx + ddy * ddy > (2.05 * r) * (2.05 * r)) continue;
      const std::uint32_t h = (i * 2654435761U) ^ (j * 40503U);
      const double depth = top - 0.5 * (f.particles[i].y + f.particles[j].y);
      const double chain = (h % 7U == 0U) ? 3.0 : 0.6 + 0.4 * ((h >> 8) % 5U) / 4.0;
      io::FrameContact c{i, j, 20.0 * depth * chain, io::ContactKind::contact};
      if (h % 23U == 0U) c.kind = io::ContactKind::bond;
      if (h % 11U == 1U) {
        c.kind = io::ContactKind::bridge;
        c.normal_force = 0.05;
      }
      f.contacts.push_back(c);
      ++f.particles[i].contact_count;
      ++f.particles[j].contact_count;
      if (c.kind == io::ContactKind::bridge) {
        f.particles[i].scalar += 1.0;
        f.particles[j].scalar += 1.0;
      }
    }
  }
  // Probes 1..10 on the right hopper wall, from the outlet edge up to the surface.
  const double y_top = std::min(top, y_h);
  for (int k = 0; k < 10; ++k) {
    const double y = (k + 0.5) / 10.0 * y_top;
    f.probes.push_back({d + y / tan_a, y, std::to_string(k + 1)});
  }
  // An "arch": the lowest particle of each of the first rows near the centre.
  for (std::uint32_t i = 0; i < n && f.highlighted.size() < 6; ++i) {
    if (std::abs(f.particles[i].x) < 4.0 * r) f.highlighted.push_back(i);
  }
  return f;
}

}  // namespace wetsilo::testing
