// The contact pipeline against its formulas: a load-unload cycle of the
// tangential spring follows the Coulomb envelope; forces are objective.
#include <gtest/gtest.h>

#include <cmath>

#include "wetsilo/contact/models.hpp"
#include "wetsilo/core/constants.hpp"
#include "wetsilo/sim/simulation.hpp"

namespace wetsilo {
namespace {

TEST(ContactLaw, TangentialLoadUnloadFollowsCoulombEnvelope) {
  DryModel m;
  m.dry.normal_stiffness = 1e6;
  m.dry.tangential_stiffness = 2e5;
  m.dry.normal_damping = 0.0;
  m.dry.tangential_damping = 0.0;
  m.dry.friction = 0.4;
  ContactGeometry g;
  g.normal = {0.0, 1.0};
  g.gap = -1e-6;  // F_n = 1 N
  g.mass_eff = 1e-3;
  g.mass_eff_root = std::sqrt(g.mass_eff);
  g.dt = 1e-6;
  const double limit = 0.4 * 1.0;
  const double ks = 2e5, v = 0.01;  // displacement increment per step: 1e-8 m
  ContactHistory h;
  ContactEvents ev;
  double u = 0.0;  // tangential displacement of i relative to j
  // Loading: elastic slope k_s until the limit, then sliding at the limit.
  for (int s = 0; s < 400; ++s) {
    g.set_relative_velocity({v, 0.0});
    const ContactForce f = m.force(g, h, ev);
    u += v * g.dt;
    EXPECT_NEAR(f.normal, 1.0, 1e-12);
    const double elastic = -ks * u;
    EXPECT_NEAR(tangent_vector(f.tangential, g.normal).x, std::max(elastic, -limit), 1e-12) << "step " << s;
    EXPECT_LE(std::abs(tangent_vector(f.tangential, g.normal).x), limit + 1e-12);
  }
  // Unloading from the sliding state: the force comes back with slope k_s,
  // passes zero after limit/k_s, and reaches the opposite limit.
  double moved = 0.0;
  for (int s = 0; s < 600; ++s) {
    g.set_relative_velocity({-v, 0.0});
    const ContactForce f = m.force(g, h, ev);
    moved += v * g.dt;
    EXPECT_NEAR(tangent_vector(f.tangential, g.normal).x, std::min(-limit + ks * moved, limit), 1e-12) << "step " << s;
  }
}

TEST(ContactLaw, NoTensionWhenDry) {
  DryModel m;
  ContactGeometry g;
  g.normal = {1.0, 0.0};
  g.gap = -1e-9;
  g.mass_eff = 1e-3;
  g.mass_eff_root = std::sqrt(g.mass_eff);
  g.dt = 1e-6;
  g.set_relative_velocity({-10.0, 0.0});  // separating fast: the dashpot would pull
  ContactHistory h;
  ContactEvents ev;
  EXPECT_EQ(m.force(g, h, ev).normal, 0.0);
}

/// Forces after a few steps of a small, asymmetric scene, in the frame
/// rotated by phi (positions, velocities, spins, walls and gravity).
std::vector<Vec> scene_forces(double phi) {
  const double c = std::cos(phi), s = std::sin(phi);
  ContactSpec spec;
  SimulationParams p;
  p.dt = 5e-6;
  p.skin = 5e-4;
  p.gravity = rotate({0.3, -9.8}, c, s);
  p.sort_every = 0;
  Simulation sim(p, make_law(spec));
  // A wall of slope 0.1 through (0, -1e-4); disk 0 on it with a small
  // overlap, disk 1 beside it, disk 2 on disk 1.
  sim.add_wall({rotate({-0.01, -0.0011}, c, s), rotate({0.01, 0.0009}, c, s), true, true, true, "w"});
  const Vec p0 = Vec{0.0, -1e-4} + (0.995e-3 / std::sqrt(1.01)) * Vec{-0.1, 1.0};
  const Vec pos[3] = {p0, p0 + Vec{0.00199, 0.0001}, p0 + Vec{0.001, 0.001832}};
  const Vec vel[3] = {{0.005, -0.002}, {-0.003, 0.001}, {0.0, -0.008}};
  const double spin[3] = {3.0, -1.0, 0.5};
  for (int i = 0; i < 3; ++i) {
    sim.add_particle(rotate(pos[i], c, s), 1e-3, 6.3e-3, 0.5);
    sim.particles().velocity[static_cast<std::size_t>(i)] = rotate(vel[i], c, s);
    sim.particles().angular_velocity[static_cast<std::size_t>(i)] = spin[i];
  }
  sim.initialize();
  for (int k = 0; k < 10; ++k) sim.step();
  std::vector<Vec> f;
  for (std::size_t i = 0; i < 3; ++i) f.push_back(sim.particles().force[i]);
  for (std::size_t i = 0; i < 3; ++i) f.push_back({sim.particles().torque[i], 0.0});
  double touching = 0.0;
  for (double fn : sim.pair_normal_forces()) touching += fn > 0.0 ? 1.0 : 0.0;
  for (double fn : sim.wall_loads().normal_force) touching += fn > 0.0 ? 1.0 : 0.0;
  f.push_back({touching, 0.0});
  return f;
}

TEST(ContactLaw, ForcesAreObjective) {
  const std::vector<Vec> f0 = scene_forces(0.0);
  double scale = 0.0;
  for (const Vec& v : f0) scale = std::max(scale, norm(v));
  ASSERT_EQ(f0[6].x, 4.0);  // the scene is really in contact: disks 0 and 1 on the wall, 0-1, 1-2
  for (double phi : {0.3, 1.7, -2.5}) {
    const std::vector<Vec> f = scene_forces(phi);
    const double c = std::cos(phi), s = std::sin(phi);
    for (std::size_t i = 0; i < 3; ++i) {
      const Vec expect = rotate(f0[i], c, s);
      EXPECT_NEAR(f[i].x, expect.x, 1e-9 * scale) << "phi " << phi << " particle " << i;
      EXPECT_NEAR(f[i].y, expect.y, 1e-9 * scale) << "phi " << phi << " particle " << i;
      EXPECT_NEAR(f[3 + i].x, f0[3 + i].x, 1e-9 * scale) << "torque, phi " << phi;
    }
  }
}

}  // namespace
}  // namespace wetsilo
