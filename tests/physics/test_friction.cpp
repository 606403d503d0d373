// A disk on an inclined wall (docs/physics.md §2): static below the friction angle,
// sliding with a = g (sin t - mu cos t) above it; and a free disk rolling
// without slip with a = 2/3 g sin t, both analytic.
#include <gtest/gtest.h>

#include <cmath>

#include "wetsilo/core/constants.hpp"
#include "wetsilo/sim/simulation.hpp"

namespace wetsilo {
namespace {

constexpr double kR = 1e-3;
constexpr double kG = 9.8;
const double kMass = 2000.0 * kPi * kR * kR;

struct SlopeRun {
  double accel;  ///< along the slope, downhill positive (m/s^2)
  double spin;   ///< final angular velocity (rad/s)
};

/// Disk on a wall inclined by theta; inertia_factor huge = a sliding block.
SlopeRun run_slope(double theta, double mu, double inertia_factor) {
  ContactSpec spec;
  spec.particle.friction = mu;
  spec.wall.friction = mu;
  spec.wall.normal_damping = 0.3;  // settle the normal bounce fast
  SimulationParams p;
  p.dt = 0.02 * contact_period(kMass, 1e6);
  p.skin = 0.5 * kR;
  p.gravity = {0.0, -kG};
  Simulation sim(p, make_law(spec));
  const Vec down{std::cos(theta), -std::sin(theta)};  // along the slope, downhill
  const Vec n_out{std::sin(theta), std::cos(theta)};  // wall normal, towards the disk
  sim.add_wall({-2.0 * down, 2.0 * down, true, true, true, "slope"});
  const double u0 = kMass * kG * std::cos(theta) / 1e6;  // static overlap
  sim.add_particle((kR - u0) * n_out, kR, kMass, inertia_factor);
  sim.initialize();
  const auto steps_for = [&](double t) { return static_cast<int>(t / p.dt); };
  for (int s = 0; s < steps_for(0.01); ++s) sim.step();
  const double v1 = dot(sim.particles().velocity[0], down), t1 = sim.time();
  for (int s = 0; s < steps_for(0.04); ++s) sim.step();
  const double v2 = dot(sim.particles().velocity[0], down), t2 = sim.time();
  return {(v2 - v1) / (t2 - t1), sim.particles().angular_velocity[0]};
}

constexpr double kBlock = 1e12;  // inertia factor: rotation frozen

TEST(Friction, BlockStaysBelowFrictionAngle) {
  const double mu = 0.5;
  for (double deg : {10.0, 20.0, 25.0}) {
    const double theta = deg * kPi / 180.0;
    ASSERT_LT(std::tan(theta), mu);
    const SlopeRun r = run_slope(theta, mu, kBlock);
    EXPECT_NEAR(r.accel, 0.0, 1e-3 * kG) << deg << " degrees";
  }
}

TEST(Friction, BlockSlidesAboveFrictionAngleWithAnalyticAcceleration) {
  const double mu = 0.5;
  for (double deg : {30.0, 40.0, 55.0}) {
    const double theta = deg * kPi / 180.0;
    ASSERT_GT(std::tan(theta), mu);
    const double a = kG * (std::sin(theta) - mu * std::cos(theta));
    const SlopeRun r = run_slope(theta, mu, kBlock);
    EXPECT_NEAR(r.accel / a, 1.0, 0.01) << deg << " degrees";
  }
}

TEST(Friction, FreeDiskRollsWithoutSlip) {
  // A disk (I = m R^2 / 2) rolls without slip while tan(theta) < 3 mu.
  const double theta = 20.0 * kPi / 180.0;
  const SlopeRun r = run_slope(theta, 0.5, 0.5);
  EXPECT_NEAR(r.accel / (2.0 / 3.0 * kG * std::sin(theta)), 1.0, 0.01);
  // Rolling downhill (+x direction, y up): clockwise, negative spin.
  EXPECT_LT(r.spin, 0.0);
}

}  // namespace
}  // namespace wetsilo
