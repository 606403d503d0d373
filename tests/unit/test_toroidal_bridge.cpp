// Tests of the toroidal (Fisher) bridge, paper eqs. 1-4 and 8
// (src/wetsilo/contact/bridge/toroidal.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <initializer_list>
#include <stdexcept>
#include <string>

#include "wetsilo/contact/bridge/toroidal.hpp"
#include "wetsilo/core/constants.hpp"

namespace {

using wetsilo::kPi;

constexpr double kRadius = 1e-3;       // m
constexpr double kTension = 0.0728;    // N/m, water at 20 C
constexpr double kTwoPiRT = 2.0 * kPi * kRadius * kTension;

double rel(double got, double want) { return std::abs(got / want - 1.0); }

// Runs fn, expects std::invalid_argument whose message contains every piece.
void expect_invalid(const std::function<void()>& fn, std::initializer_list<std::string> pieces) {
  try {
    fn();
    ADD_FAILURE() << "no exception thrown";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    for (const auto& piece : pieces)
      EXPECT_NE(what.find(piece), std::string::npos) << "'" << piece << "' not in: " << what;
  }
}

// Closed-form antiderivative of the same volume integral (toroidal.cpp
// integrates it numerically):
//   Int_0^a (y_c - sqrt(r^2 - x^2))^2 dx
//     = y_c^2 a - y_c (a sqrt(r^2 - a^2) + r^2 asin(a/r)) + r^2 a - a^3/3,
//   cap = pi a^2 (3R - a)/3, a = R (1 - cos delta),
//   V = 2 (pi Int - cap).  It cancels badly for small delta, so moderate
// delta only.
double closed_form_volume(double radius, double delta, double theta) {
  const double r = radius * (1.0 - std::cos(delta)) / std::cos(delta + theta);
  const double b = radius * std::sin(delta) - r * (1.0 - std::sin(delta + theta));
  const double yc = b + r;
  const double a = radius * (1.0 - std::cos(delta));
  const double integral = yc * yc * a - yc * (a * std::sqrt(r * r - a * a) + r * r * std::asin(a / r)) +
                          r * r * a - a * a * a / 3.0;
  const double cap = kPi * a * a * (3.0 * radius - a) / 3.0;
  return 2.0 * (kPi * integral - cap);
}

// Small-delta series of V (derived by expanding closed_form_volume):
//   V / R^3 = (pi/2) delta^4 [1 + c1 delta + c2 delta^2 + O(delta^3)],
//   c1 = tan(t) + (t - pi/2) / cos^2(t),
//   c2 = (30 t sin(t)/cos^3(t) - 15 pi sin(t)/cos^3(t) - 8 + 30/cos^2(t)) / 12,
// so at t = 0: V/R^3 = pi delta^4/2 - pi^2 delta^5/4 + 11 pi delta^6/12.
// Leading order: the gap between touching spheres is y^2/R at distance y
// from the axis, filled out to y = R delta: V ~ Int 2 pi y (y^2/R) dy.
double series_volume(double radius, double delta, double t, int terms) {
  const double c = std::cos(t);
  const double s = std::sin(t);
  const double c1 = std::tan(t) + (t - 0.5 * kPi) / (c * c);
  const double c2 = (30.0 * t * s / (c * c * c) - 15.0 * kPi * s / (c * c * c) - 8.0 + 30.0 / (c * c)) / 12.0;
  double bracket = 1.0;
  if (terms > 1) bracket += c1 * delta;
  if (terms > 2) bracket += c2 * delta * delta;
  return 0.5 * kPi * std::pow(radius, 3) * std::pow(delta, 4) * bracket;
}

TEST(ToroidalBridge, ForceTendsToTwoPiRTAsDeltaVanishes) {
  const auto bridge = wetsilo::toroidal_from_half_angle(kRadius, 1e-4, kTension, 0.0);
  EXPECT_LT(rel(bridge.force, kTwoPiRT), 1e-3);
  EXPECT_LT(bridge.force, kTwoPiRT);  // approaches from below
  EXPECT_NEAR(kTwoPiRT, 4.574e-4, 1e-7);
  // With a contact angle the limit is 2 pi R T cos(theta).
  const double theta = 0.4;
  const auto wetting = wetsilo::toroidal_from_half_angle(kRadius, 1e-5, kTension, theta);
  EXPECT_LT(rel(wetting.force, kTwoPiRT * std::cos(theta)), 1e-3);
}

TEST(ToroidalBridge, ThetaZeroMatchesPaperEqs3And4AndFisherForce) {
  for (double delta : {1e-3, 0.05, 0.3, 1.0, 1.4}) {
    const auto bridge = wetsilo::toroidal_from_half_angle(kRadius, delta, kTension, 0.0);
    const double sec = 1.0 / std::cos(delta);
    // Eqs. 3-4 as printed; sec - 1 cancels at small delta, hence the looser
    // tolerance there.
    const double tol = delta < 0.01 ? 1e-9 : 1e-12;
    EXPECT_LT(rel(bridge.r, kRadius * (sec - 1.0)), tol) << delta;                   // eq. 3
    EXPECT_LT(rel(bridge.b, kRadius * (std::tan(delta) + 1.0 - sec)), tol) << delta;  // eq. 4
    // The same with sec - 1 = tan(delta) tan(delta/2), free of cancellation.
    const double t = std::tan(delta);
    const double th = std::tan(0.5 * delta);
    EXPECT_LT(rel(bridge.r, kRadius * t * th), 1e-13) << delta;
    EXPECT_LT(rel(bridge.b, kRadius * t * (1.0 - th)), 1e-13) << delta;
    // Eqs. 1-2 with eqs. 3-4 simplify to Fisher's F = 2 pi R T / (1 + tan(delta/2)).
    EXPECT_LT(rel(bridge.force, kTwoPiRT / (1.0 + th)), 1e-12) << delta;
  }
}

TEST(ToroidalBridge, GeneralContactAngleMeetsSphereAtContactCircle) {
  for (double theta : {0.1, 0.5, 1.0}) {
    for (double delta : {0.01, 0.2, 0.5}) {
      const auto br = wetsilo::toroidal_from_half_angle(kRadius, delta, kTension, theta);
      // The meridian circle (centre (0, b + r), radius r) passes through the
      // contact circle (R (1 - cos delta), R sin delta), at angle theta.
      const double x = br.r * std::cos(delta + theta);
      const double y = br.b + br.r - br.r * std::sin(delta + theta);
      EXPECT_LT(rel(x, kRadius * (1.0 - std::cos(delta))), 1e-12);
      EXPECT_LT(rel(y, kRadius * std::sin(delta)), 1e-12);
      EXPECT_LT(rel(br.suction, kTension * (1.0 / br.r - 1.0 / br.b)), 1e-14);  // eq. 1
      EXPECT_LT(rel(br.force, br.suction * kPi * br.b * br.b + 2.0 * kPi * br.b * kTension),
                1e-14);  // eq. 2
      EXPECT_LT(rel(br.volume, wetsilo::toroidal_volume(kRadius, delta, theta)), 1e-15);
    }
  }
}

TEST(ToroidalBridge, VolumeMatchesSmallDeltaSeries) {
  for (double theta : {0.0, 0.3, 0.8}) {
    for (double delta : {1e-3, 3e-3, 1e-2}) {
      const double v = wetsilo::toroidal_volume(kRadius, delta, theta);
      // Leading order only: off by ~ |c1| delta.
      EXPECT_LT(rel(v, series_volume(kRadius, delta, theta, 1)), 3.0 * delta) << theta;
      // Three terms: off by O(delta^3).
      EXPECT_LT(rel(v, series_volume(kRadius, delta, theta, 3)), 10.0 * delta * delta * delta)
          << "theta " << theta << " delta " << delta;
    }
  }
}

TEST(ToroidalBridge, VolumeMatchesClosedFormAntiderivative) {
  for (double theta : {0.0, 0.3, 1.0}) {
    for (double delta : {0.1, 0.3, 0.5}) {
      EXPECT_LT(rel(wetsilo::toroidal_volume(kRadius, delta, theta),
                    closed_form_volume(kRadius, delta, theta)),
                1e-12)
          << theta << " " << delta;
    }
  }
}

TEST(ToroidalBridge, VolumeTendsToCylinderMinusHemispheresAtMaximumAngle) {
  // theta = 0, delta -> pi/2: the meridian straightens into a cylinder of
  // radius R and length 2R, less two hemispheres: V = 2 pi R^3 / 3.
  const double v = wetsilo::toroidal_volume(kRadius, 0.5 * kPi * (1.0 - 1e-7), 0.0);
  EXPECT_LT(rel(v, 2.0 * kPi * std::pow(kRadius, 3) / 3.0), 1e-5);
}

TEST(ToroidalBridge, VolumeIncreasesWithDelta) {
  for (double theta : {0.0, 0.4, 1.2}) {
    double previous = 0.0;
    const double top = 0.5 * kPi - theta;
    for (int i = 1; i < 200; ++i) {
      const double v = wetsilo::toroidal_volume(kRadius, top * i / 200.0, theta);
      EXPECT_GT(v, previous) << theta << " " << i;
      previous = v;
    }
  }
}

TEST(ToroidalBridge, VolumeRoundTripRecoversDelta) {
  double worst = 0.0;
  for (double theta : {0.0, 0.2, 0.5, 1.0}) {
    for (double delta : {1e-4, 1e-3, 0.01, 0.0484, 0.2, 0.5}) {
      if (delta >= 0.5 * kPi - theta) continue;
      const double v = wetsilo::toroidal_volume(kRadius, delta, theta);
      const auto bridge = wetsilo::toroidal_from_volume(kRadius, v, kTension, theta);
      worst = std::max(worst, rel(bridge.delta, delta));
      EXPECT_LT(rel(bridge.delta, delta), 1e-9) << theta << " " << delta;
      EXPECT_LT(rel(bridge.volume, v), 1e-9);
    }
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(ToroidalBridge, PaperRuptureDistanceGivesFcmax) {
  // R = 1 mm, T = 0.0728 N/m, theta = 0, delta_n = 0.02 mm (paper section 2.2):
  // V = delta_n^3 = 8e-15 m^3.
  const auto bridge = wetsilo::toroidal_from_rupture_distance(kRadius, 0.02e-3, kTension, 0.0);
  EXPECT_LT(rel(bridge.volume, 8e-15), 1e-12);
  // The spec's "about 4.4e-4 N": 4.466e-4 is 1.5 % above that round figure.
  EXPECT_LT(rel(bridge.force, 4.4e-4), 0.02);
  EXPECT_LT(rel(bridge.force, 4.46605865476e-4), 1e-6);
  // Independent: Fisher's closed form at the half-angle found.
  EXPECT_LT(rel(bridge.force, kTwoPiRT / (1.0 + std::tan(0.5 * bridge.delta))), 1e-12);
  EXPECT_NEAR(bridge.delta, 0.0484002354560, 1e-11);
}

TEST(ToroidalBridge, RuptureDistanceFollowsEq8) {
  EXPECT_LT(rel(wetsilo::volume_from_rupture_distance(2e-5, 0.0), 8e-15), 1e-14);
  const double theta = 0.5;
  const double v = 3e-14;
  const double dn = wetsilo::rupture_distance_from_volume(v, theta);
  EXPECT_LT(rel(dn, 1.25 * std::cbrt(v)), 1e-15);
  EXPECT_LT(rel(wetsilo::volume_from_rupture_distance(dn, theta), v), 1e-14);
  const auto bridge = wetsilo::toroidal_from_rupture_distance(kRadius, dn, kTension, theta);
  EXPECT_LT(rel(bridge.volume, v), 1e-12);
}

TEST(ToroidalBridge, EquivalentRadiusKinds) {
  using wetsilo::EquivalentRadius;
  EXPECT_DOUBLE_EQ(wetsilo::equivalent_radius(1e-3, 3e-3), 2e-3);  // default: arithmetic
  EXPECT_DOUBLE_EQ(wetsilo::equivalent_radius(1e-3, 3e-3, EquivalentRadius::arithmetic), 2e-3);
  EXPECT_DOUBLE_EQ(wetsilo::equivalent_radius(1e-3, 3e-3, EquivalentRadius::geometric),
                   std::sqrt(3.0) * 1e-3);
  EXPECT_DOUBLE_EQ(wetsilo::equivalent_radius(1e-3, 3e-3, EquivalentRadius::harmonic), 1.5e-3);
  for (auto kind : {EquivalentRadius::arithmetic, EquivalentRadius::geometric,
                    EquivalentRadius::harmonic})
    EXPECT_DOUBLE_EQ(wetsilo::equivalent_radius(1.2e-3, 1.2e-3, kind), 1.2e-3);
}

TEST(ToroidalBridge, InvalidInputsThrowNamingTheArgument) {
  using namespace wetsilo;
  expect_invalid([] { toroidal_from_half_angle(-1e-3, 0.1, kTension); }, {"radius", "-0.001"});
  expect_invalid([] { toroidal_from_half_angle(kRadius, 0.0, kTension); }, {"delta", "0"});
  expect_invalid([] { toroidal_from_half_angle(kRadius, 1.2, kTension, 0.5); },
                 {"delta", "1.2", "pi/2 - contact_angle"});
  expect_invalid([] { toroidal_from_half_angle(kRadius, 0.1, 0.0); }, {"surface_tension"});
  expect_invalid([] { toroidal_from_half_angle(kRadius, 0.1, kTension, -0.1); },
                 {"contact_angle", "-0.1"});
  expect_invalid([] { toroidal_volume(kRadius, std::nan(""), 0.0); }, {"delta"});
  expect_invalid([] { toroidal_from_volume(kRadius, -1e-15, kTension); }, {"volume"});
  // V above 2 pi R^3 / 3 = 2.09e-9 m^3, the largest toroidal bridge at R = 1 mm.
  expect_invalid([] { toroidal_from_volume(kRadius, 3e-9, kTension); }, {"volume", "3e-09"});
  expect_invalid([] { toroidal_from_rupture_distance(kRadius, 0.0, kTension); },
                 {"rupture_distance"});
  expect_invalid([] { rupture_distance_from_volume(0.0); }, {"volume"});
  expect_invalid([] { equivalent_radius(1e-3, -2e-3); }, {"radius2", "-0.002"});
}

}  // namespace
