// Two-body collisions against the analytic linear spring-dashpot results.
#include <gtest/gtest.h>

#include <cmath>

#include "wetsilo/core/constants.hpp"
#include "wetsilo/sim/simulation.hpp"

namespace wetsilo {
namespace {

constexpr double kR = 1e-3;
constexpr double kRho = 2000.0;
const double kMass = kRho * kPi * kR * kR;

LinearSpringDashpot law(double beta) {
  LinearSpringDashpot l;
  l.normal_stiffness = 1e6;
  l.tangential_stiffness = 1e6;
  l.normal_damping = beta;
  l.tangential_damping = beta;
  l.friction = 0.5;
  return l;
}

Simulation make_sim(double beta, double dt_fraction = 0.02) {
  ContactSpec spec;
  spec.particle = law(beta);
  spec.wall = law(beta);
  SimulationParams p;
  p.gravity = {0.0, 0.0};
  p.dt = dt_fraction * contact_period(kMass / 2, 1e6);
  p.skin = 0.5 * kR;
  return Simulation(p, make_law(spec));
}

double analytic_restitution(double beta) { return std::exp(-kPi * beta / std::sqrt(1.0 - beta * beta)); }

/// Head-on collision of two equal disks; returns the ratio of separation to approach speed.
double pair_restitution(double beta, double* energy_ratio = nullptr) {
  Simulation sim = make_sim(beta);
  sim.add_particle({-kR - 1e-5, 0.0}, kR, kMass, 0.5);
  sim.add_particle({kR + 1e-5, 0.0}, kR, kMass, 0.5);
  const double v0 = 0.5;
  sim.particles().velocity[0] = {v0, 0.0};
  sim.particles().velocity[1] = {-v0, 0.0};
  const double e0 = sim.kinetic_energy();
  sim.initialize();
  for (int s = 0; s < 200000; ++s) {
    sim.step();
    const auto& x = sim.particles().position;
    if (s > 10 && norm(x[1] - x[0]) > 2 * kR + 2e-5) break;
  }
  const auto& v = sim.particles().velocity;
  if (energy_ratio) *energy_ratio = sim.kinetic_energy() / e0;
  return (v[1].x - v[0].x) / (2 * v0);
}

// exp(-pi beta / sqrt(1 - beta^2)) holds for a contact that ends when the
// overlap returns to zero. The dry contact clips tension, so it ends slightly
// earlier, when the force vanishes; the restitution then exceeds the formula
// by a margin growing with beta (Schwager & Poeschel 2007): within 1 % up to
// beta ~ 0.05, which covers the paper's 0.02.
TEST(Collision, PairRestitutionMatchesAnalytic) {
  for (double beta : {0.01, 0.02, 0.05}) {
    const double e = pair_restitution(beta);
    EXPECT_NEAR(e / analytic_restitution(beta), 1.0, 0.01) << "beta = " << beta;
  }
  EXPECT_NEAR(analytic_restitution(0.02), 0.9391, 5e-5);
  // The clipped contact still dissipates more with more damping.
  EXPECT_GT(pair_restitution(0.1), pair_restitution(0.3));
  EXPECT_GT(pair_restitution(0.3), 0.0);
}

TEST(Collision, UndampedPairConservesEnergy) {
  double ratio = 0.0;
  const double e = pair_restitution(0.0, &ratio);
  EXPECT_NEAR(e, 1.0, 1e-3);
  EXPECT_NEAR(ratio, 1.0, 1e-3);
}

TEST(Collision, WallRestitutionMatchesAnalytic) {
  for (double beta : {0.0, 0.02, 0.05}) {
    Simulation sim = make_sim(beta);
    sim.add_wall({{-0.01, 0.0}, {0.01, 0.0}, true, true, true, "floor"});
    sim.add_particle({0.0, kR + 1e-5}, kR, kMass, 0.5);
    sim.particles().velocity[0] = {0.0, -0.3};
    sim.initialize();
    for (int s = 0; s < 200000; ++s) {
      sim.step();
      if (s > 10 && sim.particles().position[0].y > kR + 2e-5) break;
    }
    const double e = sim.particles().velocity[0].y / 0.3;
    EXPECT_NEAR(e / analytic_restitution(beta), 1.0, beta == 0.0 ? 1e-3 : 0.01) << "beta = " << beta;
  }
}

}  // namespace
}  // namespace wetsilo
