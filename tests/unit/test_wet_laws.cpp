// The wet contact laws through the contact pipeline: force-gap curves,
// formation only at touch, hysteresis, bond strengths (docs/physics.md §3.2-3.4).
#include <gtest/gtest.h>

#include <cmath>

#include "wetsilo/contact/models.hpp"
#include "wetsilo/sim/laws.hpp"

namespace wetsilo {
namespace {

constexpr double kR = 1e-3;

ContactGeometry at_gap(double gap, Vec velocity = {}) {
  ContactGeometry g;
  g.normal = {1.0, 0.0};
  g.gap = gap;
  g.radius_i = kR;
  g.radius_j = kR;
  g.mass_eff = 3.14e-3;
  g.mass_eff_root = std::sqrt(g.mass_eff);
  g.set_relative_velocity(velocity);
  g.dt = 1e-6;
  return g;
}

LinearBridgeModel linear_bridge(double fmax, double dn) {
  LinearBridgeModel m;
  m.dry.normal_damping = 0.0;
  m.dry.tangential_damping = 0.0;
  m.cohesion.max_force = fmax;
  m.cohesion.rupture_distance = dn;
  m.cohesion.active = true;
  return m;
}

TEST(WetLaws, LinearBridgePullOffCurve) {
  const double fmax = 1.0, dn = 2e-5;
  const LinearBridgeModel m = linear_bridge(fmax, dn);
  ContactHistory h;
  ContactEvents ev;
  // In contact: F_n = kn u - F_cmax (eq. 5).
  EXPECT_NEAR(m.force(at_gap(-1e-6), h, ev).normal, 1e6 * 1e-6 - fmax, 1e-12);
  EXPECT_EQ(ev.bridges_formed, 1u);
  EXPECT_NEAR(m.force(at_gap(0.0), h, ev).normal, -fmax, 1e-12);
  // Separating: linear from F_cmax to 0.1 F_cmax at delta_n.
  for (double f : {0.1, 0.25, 0.5, 0.75, 1.0}) {
    const double gap = f * dn;
    EXPECT_NEAR(m.force(at_gap(gap), h, ev).normal, -fmax * (1.0 - 0.9 * f), 1e-12) << "gap " << gap;
  }
  EXPECT_TRUE(h.has(ContactHistory::kBridge));
  // Beyond delta_n: ruptured, no force, and no force on the way back.
  EXPECT_EQ(m.force(at_gap(1.0001 * dn), h, ev).normal, 0.0);
  EXPECT_EQ(ev.bridges_ruptured, 1u);
  EXPECT_EQ(m.force(at_gap(0.5 * dn), h, ev).normal, 0.0);
  EXPECT_FALSE(h.has(ContactHistory::kBridge));
}

TEST(WetLaws, NoBridgeBetweenParticlesThatNeverTouched) {
  const LinearBridgeModel m = linear_bridge(1.0, 2e-5);
  ContactHistory h;
  ContactEvents ev;
  for (double gap : {3e-5, 2e-5, 1e-5, 1e-7}) EXPECT_EQ(m.force(at_gap(gap), h, ev).normal, 0.0) << gap;
  EXPECT_EQ(ev.bridges_formed, 0u);
  // Touch forms it; the same gaps now attract (hysteresis).
  m.force(at_gap(-1e-7), h, ev);
  EXPECT_LT(m.force(at_gap(1e-5), h, ev).normal, 0.0);
}

TEST(WetLaws, LinearBridgeShearLimitIsEq7) {
  // Sliding limit mu |F_n + F_cmax| + mu F_cmax = mu (kn u) + mu F_cmax.
  LinearBridgeModel m = linear_bridge(0.5, 2e-5);
  ContactHistory h;
  ContactEvents ev;
  const double u = 1e-6;
  ContactForce f;
  for (int s = 0; s < 2000; ++s) f = m.force(at_gap(-u, {0.0, 0.1}), h, ev);
  EXPECT_NEAR(magnitude(f.tangential), 0.5 * (1e6 * u) + 0.5 * 0.5, 1e-12);
}

TEST(WetLaws, InactiveBridgeIsDry) {
  LinearBridgeModel m = linear_bridge(1.0, 2e-5);
  m.cohesion.active = false;
  ContactHistory h;
  ContactEvents ev;
  EXPECT_NEAR(m.force(at_gap(-1e-6), h, ev).normal, 1.0, 1e-12);
  EXPECT_EQ(m.force(at_gap(1e-6), h, ev).normal, 0.0);
}

template <class Law>
ContactModel<CapillaryBridge<Law>> capillary_model(double volume) {
  ContactModel<CapillaryBridge<Law>> m;
  m.cohesion.volume = volume;
  m.cohesion.active = true;
  return m;
}

template <class Law>
void check_capillary_curve() {
  const double V = 8e-15;  // delta_n = 0.02 mm
  const auto m = capillary_model<Law>(V);
  const Law law(CapillaryParameters{kR, kR, V, 0.0728, 0.0});
  ContactHistory h;
  ContactEvents ev;
  EXPECT_EQ(m.force(at_gap(1e-6), h, ev).normal, 0.0);  // never touched
  const ContactForce c = m.force(at_gap(-1e-7), h, ev);
  EXPECT_NEAR(c.normal, 1e6 * 1e-7 - law.force(0.0), 1e-12);
  for (double gap : {1e-7, 1e-6, 5e-6, 1e-5, 1.9e-5})
    EXPECT_NEAR(m.force(at_gap(gap), h, ev).normal, -law.force(gap), 1e-15) << "gap " << gap;
  EXPECT_NEAR(m.cohesion.rupture_distance(), 2e-5, 1e-15);
  EXPECT_EQ(m.force(at_gap(2.01e-5), h, ev).normal, 0.0);
  EXPECT_EQ(ev.bridges_ruptured, 1u);
}

TEST(WetLaws, WillettPullOffFollowsClosedForm) { check_capillary_curve<WillettCapillary>(); }
TEST(WetLaws, RabinovichPullOffFollowsClosedForm) { check_capillary_curve<RabinovichCapillary>(); }
TEST(WetLaws, SouliePullOffFollowsClosedForm) { check_capillary_curve<SoulieCapillary>(); }

TEST(WetLaws, ViscousForceOpposesNormalMotion) {
  auto m = capillary_model<WillettCapillary>(8e-15);
  m.cohesion.viscosity = 1e-3;
  m.cohesion.viscous_cutoff = 1e-7;
  const WillettCapillary law(CapillaryParameters{kR, kR, 8e-15, 0.0728, 0.0});
  ContactHistory h;
  ContactEvents ev;
  m.force(at_gap(-1e-8), h, ev);
  const double gap = 5e-6, v = 0.01;  // separating at 1 cm/s: extra attraction
  const double visc = 6.0 * 3.14159265358979323846 * 1e-3 * (kR / 2) * (kR / 2) * v / gap;
  EXPECT_NEAR(m.force(at_gap(gap, {-v, 0.0}), h, ev).normal, -law.force(gap) - visc, 1e-12);
  EXPECT_NEAR(m.force(at_gap(gap, {v, 0.0}), h, ev).normal, -law.force(gap) + visc, 1e-12);
}

BondModel bonded_model(double strength) {
  BondModel m;
  m.dry.normal_damping = 0.0;
  m.dry.tangential_damping = 0.0;
  m.cohesion.normal_strength = strength;
  m.cohesion.shear_strength = strength;
  m.cohesion.active = true;
  return m;
}

TEST(WetLaws, BondBreaksExactlyAtItsNormalStrength) {
  const double S = 4.466e-4, kn = 1e6;
  const BondModel m = bonded_model(S);
  ContactHistory h;
  h.set(ContactHistory::kBonded);
  ContactEvents ev;
  // Tension up to the strength is carried across the gap.
  for (double f : {0.5, 0.9, 0.999}) {
    const double gap = f * S / kn;
    EXPECT_NEAR(m.force(at_gap(gap), h, ev).normal, -kn * gap, 1e-15) << f;
    EXPECT_TRUE(h.has(ContactHistory::kBonded));
  }
  EXPECT_EQ(m.force(at_gap(1.001 * S / kn), h, ev).normal, 0.0);
  EXPECT_FALSE(h.has(ContactHistory::kBonded));
  EXPECT_TRUE(h.has(ContactHistory::kBondBroken));
  EXPECT_EQ(ev.bonds_broken, 1u);
  // Broken is dry: no tension again, even back at a small gap.
  EXPECT_EQ(m.force(at_gap(0.5 * S / kn), h, ev).normal, 0.0);
}

TEST(WetLaws, BondBreaksExactlyAtItsShearStrengthAndDoesNotSlideBefore) {
  const double S = 0.0105;
  BondModel m = bonded_model(S);
  m.dry.friction = 0.1;  // mu F_n = 1e-4 N: far below S, a bond must not slide
  ContactHistory h;
  h.set(ContactHistory::kBonded);
  ContactEvents ev;
  const double u = 1e-9;  // F_n = 1e-3 N
  const double dfs = 1e6 * 1e-3 * 1e-6;  // k_s v dt per step = 1e-3 N
  ContactForce f;
  int steps = 0;
  while (h.has(ContactHistory::kBonded) && steps < 100) {
    f = m.force(at_gap(-u, {0.0, 1e-3}), h, ev);
    ++steps;
    if (h.has(ContactHistory::kBonded)) {
      EXPECT_NEAR(magnitude(f.tangential), steps * dfs, 1e-12);
    }
  }
  // |F_s| = k * dfs exceeds S = 10.5 dfs first at step 11.
  EXPECT_EQ(steps, 11);
  EXPECT_EQ(ev.bonds_broken, 1u);
  // Broken: the contact slides at mu F_n.
  EXPECT_NEAR(magnitude(f.tangential), 0.1 * 1e6 * u, 1e-12);
}

TEST(WetLaws, RegistryKnowsEveryModel) {
  std::vector<std::string> names;
  for (const auto& e : contact_laws()) names.emplace_back(e.keyword);
  EXPECT_EQ(names, (std::vector<std::string>{"dry", "bond", "bridge_linear", "willett", "rabinovich", "soulie"}));
  EXPECT_FALSE(is_wet_model("dry"));
  EXPECT_TRUE(is_wet_model("willett"));
  ContactSpec s;
  s.model = "nope";
  EXPECT_THROW(make_law(s), std::invalid_argument);
}

}  // namespace
}  // namespace wetsilo
