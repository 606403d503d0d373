// Tests of the closed-form capillary laws of Willett et al. 2000, Rabinovich
// et al. 2005 and Soulie et al. 2006 (src/wetsilo/contact/bridge/capillary.hpp).
// The reference values are computed here from the published formulas,
// written out again independently of the library code.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <vector>

#include "wetsilo/contact/bridge/capillary.hpp"
#include "wetsilo/contact/bridge/toroidal.hpp"
#include "wetsilo/core/constants.hpp"

namespace {

using wetsilo::CapillaryParameters;
using wetsilo::kPi;
using wetsilo::RabinovichCapillary;
using wetsilo::SoulieCapillary;
using wetsilo::WillettCapillary;

constexpr double kGamma = 0.0728;  // N/m

double rel(double got, double want) { return std::abs(got / want - 1.0); }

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

// Willett et al. 2000, Appendix: f_i = sum_j (sum_k C[i][j][k] theta^k) (ln V*)^j.
double willett_reference(double r1, double r2, double volume, double gamma, double theta,
                         double gap) {
  static const double c[4][4][3] = {
      {{-0.44507, 0.050832, -1.1466},
       {-0.1119, -0.000411, -0.1490},
       {-0.012101, -0.0036456, -0.01255},
       {-0.0005, -0.0003505, -0.00029076}},
      {{1.9222, -0.57473, -1.2918},
       {-0.0668, -0.1201, -0.22574},
       {-0.0013375, -0.0068988, -0.01137},
       {0.0, 0.0, 0.0}},
      {{1.268, -0.01396, -0.23566},
       {0.198, 0.092, -0.06418},
       {0.02232, 0.02238, -0.009853},
       {0.0008585, 0.001318, -0.00053}},
      {{-0.010703, 0.073776, -0.34742},
       {0.03345, 0.04543, -0.09056},
       {0.0018574, 0.004456, -0.006257},
       {0.0, 0.0, 0.0}},
  };
  const double radius = 2.0 * r1 * r2 / (r1 + r2);
  const double lnv = std::log(volume / std::pow(radius, 3));
  double f[4] = {0.0, 0.0, 0.0, 0.0};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      f[i] += (c[i][j][0] + c[i][j][1] * theta + c[i][j][2] * theta * theta) * std::pow(lnv, j);
  const double s_plus = (gap / 2.0) / std::sqrt(volume / radius);
  const double ln_s = std::log(s_plus);
  const double f_star = std::exp(f[0] - f[1] * std::exp(f[2] * ln_s + f[3] * ln_s * ln_s));
  return 2.0 * kPi * radius * gamma * f_star;
}

// Rabinovich et al. 2005, eqs. 19, 20, A3.
double rabinovich_reference(double r1, double r2, double volume, double gamma, double theta,
                            double h, bool full) {
  const double radius = 2.0 * r1 * r2 / (r1 + r2);
  const double d = h / 2.0 * (-1.0 + std::sqrt(1.0 + 2.0 * volume / (kPi * radius * h * h)));
  double f = 2.0 * kPi * radius * gamma * std::cos(theta) / (1.0 + h / (2.0 * d));
  const double alpha =
      std::sqrt(h / radius * (-1.0 + std::sqrt(1.0 + 2.0 * volume / (kPi * radius * h * h))));
  if (full) f += 2.0 * kPi * radius * gamma * std::sin(alpha) * std::sin(theta + alpha);
  return f;
}

// Soulie et al. 2006, R2 the larger radius.
double soulie_reference(double r1, double r2, double volume, double gamma, double theta,
                        double gap) {
  const double big = r1 > r2 ? r1 : r2;
  const double vs = volume / (big * big * big);
  const double a = -1.1 * std::pow(vs, -0.53);
  const double b = (-0.148 * std::log(vs) - 0.96) * theta * theta - 0.0082 * std::log(vs) + 0.48;
  const double c = 0.0018 * std::log(vs) + 0.078;
  return kPi * gamma * std::sqrt(r1 * r2) * (c + std::exp(a * gap / big + b));
}

TEST(WillettCapillary, FullFormMatchesHandComputedValues) {
  for (double theta : {0.0, 0.3}) {
    const CapillaryParameters p{1e-3, 1e-3, 1e-12, kGamma, theta};  // V* = 1e-3
    const WillettCapillary law(p);
    for (double gap : {1e-7, 1e-6, 5e-6, 2e-5, 5e-5}) {
      ASSERT_LT(gap, law.rupture_distance());
      EXPECT_LT(rel(law.force(gap), willett_reference(1e-3, 1e-3, 1e-12, kGamma, theta, gap)),
                1e-12)
          << theta << " " << gap;
    }
  }
}

TEST(WillettCapillary, ZeroGapIsTheContinuousLimit) {
  const CapillaryParameters p{1e-3, 1e-3, 1e-12, kGamma, 0.2};
  const WillettCapillary law(p);
  EXPECT_LT(rel(law.force(0.0), 2.0 * kPi * 1e-3 * kGamma * std::exp(law.f1())), 1e-14);
  EXPECT_LT(rel(law.force(1e-13), law.force(0.0)), 1e-3);
  EXPECT_EQ(law.force(-1e-6), law.force(0.0));  // overlap: the contact value
  EXPECT_LT(law.f4(), 0.0);
}

TEST(WillettCapillary, SimpleFormMatchesEqs12And13) {
  const double r = 1e-3;
  const double v = 1e-12;
  const double theta = 0.1;
  const WillettCapillary law({r, r, v, kGamma, theta}, wetsilo::WillettForm::simple);
  for (double gap : {0.0, 1e-6, 1e-5, 5e-5}) {
    const double s_plus = gap / 2.0 * std::sqrt(r / v);
    const double want =
        2.0 * kPi * r * kGamma * std::cos(theta) / (1.0 + 2.1 * s_plus + 10.0 * s_plus * s_plus);
    EXPECT_LT(rel(law.force(gap), want), 1e-14) << gap;
  }
}

TEST(WillettCapillary, UnequalSpheresUseDerjaguinRadiusAndReduceToEqual) {
  const double v = 2e-12;
  // R1 = R2: the unequal-sphere path gives the equal-sphere value.
  const WillettCapillary equal({1e-3, 1e-3, v, kGamma, 0.1});
  EXPECT_DOUBLE_EQ(equal.effective_radius(), 1e-3);
  for (double gap : {1e-6, 1e-5})
    EXPECT_LT(rel(equal.force(gap), willett_reference(1e-3, 1e-3, v, kGamma, 0.1, gap)), 1e-12);
  // R1 != R2: same as equal spheres of radius 2 R1 R2 / (R1 + R2), symmetric.
  const double r1 = 0.8e-3;
  const double r2 = 1.25e-3;
  const double rd = 2.0 * r1 * r2 / (r1 + r2);
  const WillettCapillary unequal({r1, r2, v, kGamma, 0.1});
  const WillettCapillary swapped({r2, r1, v, kGamma, 0.1});
  const WillettCapillary derjaguin({rd, rd, v, kGamma, 0.1});
  for (double gap : {0.0, 1e-6, 1e-5, 4e-5}) {
    EXPECT_LT(rel(unequal.force(gap), derjaguin.force(gap)), 1e-14) << gap;
    EXPECT_EQ(unequal.force(gap), swapped.force(gap));
  }
  EXPECT_LT(rel(unequal.force(1e-5), willett_reference(r1, r2, v, kGamma, 0.1, 1e-5)), 1e-12);
}

TEST(RabinovichCapillary, MatchesHandComputedValues) {
  const double r1 = 0.9e-3;
  const double r2 = 1.2e-3;
  const double v = 5e-13;
  for (double theta : {0.0, 0.35}) {
    const RabinovichCapillary full({r1, r2, v, kGamma, theta});
    const RabinovichCapillary first({r1, r2, v, kGamma, theta},
                                    wetsilo::RabinovichForm::without_filling_angle_term);
    for (double h : {1e-8, 1e-6, 1e-5, 5e-5}) {
      ASSERT_LT(h, full.rupture_distance());
      EXPECT_LT(rel(full.force(h), rabinovich_reference(r1, r2, v, kGamma, theta, h, true)), 1e-9)
          << theta << " " << h;
      EXPECT_LT(rel(first.force(h), rabinovich_reference(r1, r2, v, kGamma, theta, h, false)),
                1e-9)
          << theta << " " << h;
    }
  }
}

TEST(RabinovichCapillary, ContactLimitIsContinuousAndEqualSpheresReduce) {
  const double r = 1e-3;
  const double v = 1e-12;
  const double theta = 0.2;
  const RabinovichCapillary law({r, r, v, kGamma, theta});
  EXPECT_DOUBLE_EQ(law.effective_radius(), r);
  EXPECT_LT(rel(law.immersion_height(0.0), std::sqrt(v / (2.0 * kPi * r))), 1e-14);
  EXPECT_LT(rel(law.immersion_height(1e-12), law.immersion_height(0.0)), 1e-5);
  EXPECT_LT(rel(law.force(1e-12), law.force(0.0)), 1e-5);
  // Without the filling-angle term the contact force is exactly 2 pi R gamma cos(theta).
  const RabinovichCapillary first({r, r, v, kGamma, theta},
                                  wetsilo::RabinovichForm::without_filling_angle_term);
  EXPECT_LT(rel(first.force(0.0), 2.0 * kPi * r * kGamma * std::cos(theta)), 1e-15);
  // Immersion height at large H: no cancellation (d -> V / (2 pi R H)).
  const double h = 1e-1;
  EXPECT_LT(rel(law.immersion_height(h), v / (2.0 * kPi * r * h)), 1e-6);
}

TEST(SoulieCapillary, MatchesHandComputedValuesForUnequalSpheres) {
  const double r1 = 0.8e-3;
  const double r2 = 1.25e-3;
  const double v = 1e-12;
  for (double theta : {0.0, 0.4}) {
    const SoulieCapillary law({r1, r2, v, kGamma, theta});
    const SoulieCapillary swapped({r2, r1, v, kGamma, theta});
    for (double gap : {0.0, 1e-6, 1e-5, 5e-5}) {
      EXPECT_LT(rel(law.force(gap), soulie_reference(r1, r2, v, kGamma, theta, gap)), 1e-14)
          << theta << " " << gap;
      EXPECT_EQ(law.force(gap), swapped.force(gap));  // R2 is the larger either way
    }
  }
  // Equal spheres: pi gamma R (c + exp(a D/R + b)).
  const SoulieCapillary equal({1e-3, 1e-3, v, kGamma, 0.0});
  EXPECT_LT(rel(equal.force(1e-5), soulie_reference(1e-3, 1e-3, v, kGamma, 0.0, 1e-5)), 1e-14);
  EXPECT_LT(rel(equal.c(), 0.0018 * std::log(1e-3) + 0.078), 1e-14);
}

TEST(CapillaryLaws, NearTwoPiRGammaAtContactForSmallVolumes) {
  // At contact and V -> 0 every law tends to 2 pi R gamma cos(theta); at
  // finite V the exact force is smaller (toroidal: 2 pi R gamma / (1 +
  // tan(delta/2)), 0.93 of it at V/R^3 = 1e-3), which Willett's and
  // Soulie's fits follow and Rabinovich's Derjaguin form does not.
  const double r = 1e-3;
  const double two_pi_r_gamma = 2.0 * kPi * r * kGamma;
  for (double v_star : {1e-5, 1e-4, 1e-3}) {
    const CapillaryParameters p{r, r, v_star * r * r * r, kGamma, 0.0};
    const double toroidal = wetsilo::toroidal_from_volume(r, p.volume, kGamma).force;
    const double willett = WillettCapillary(p).force(0.0);
    const double rabinovich = RabinovichCapillary(p).force(0.0);
    const double soulie = SoulieCapillary(p).force(0.0);
    EXPECT_LT(rel(willett, two_pi_r_gamma), 0.10) << v_star;
    EXPECT_LT(rel(rabinovich, two_pi_r_gamma), 0.03) << v_star;  // + sin^2(alpha)
    EXPECT_LT(rel(soulie, two_pi_r_gamma), 0.15) << v_star;
    EXPECT_LT(rel(willett, toroidal), 0.05) << v_star;
    EXPECT_LT(rel(soulie, toroidal), 0.10) << v_star;
    EXPECT_LT(rel(WillettCapillary(p, wetsilo::WillettForm::simple).force(0.0), two_pi_r_gamma),
              1e-14);
  }
}

TEST(CapillaryLaws, ForceDecreasesWithGapAndVanishesBeyondRupture) {
  const double r = 1e-3;
  for (double theta : {0.0, 0.3}) {
    const CapillaryParameters p{r, 1.2 * r, 8e-15, kGamma, theta};
    const WillettCapillary willett(p);
    const WillettCapillary simple(p, wetsilo::WillettForm::simple);
    const RabinovichCapillary rabinovich(p);
    const SoulieCapillary soulie(p);
    const std::vector<std::function<double(double)>> laws = {
        [&](double g) { return willett.force(g); }, [&](double g) { return simple.force(g); },
        [&](double g) { return rabinovich.force(g); }, [&](double g) { return soulie.force(g); }};
    const double rupture = willett.rupture_distance();
    for (std::size_t k = 0; k < laws.size(); ++k) {
      double previous = laws[k](0.0);
      EXPECT_GT(previous, 0.0);
      for (int i = 1; i < 400; ++i) {
        const double f = laws[k](rupture * i / 400.0);
        EXPECT_LT(f, previous) << "law " << k << " step " << i;
        EXPECT_GT(f, 0.0);
        previous = f;
      }
      EXPECT_GT(laws[k](rupture), 0.0) << "law " << k;
      EXPECT_LT(laws[k](rupture), previous) << "law " << k;
      EXPECT_EQ(laws[k](rupture * (1.0 + 1e-12)), 0.0) << "law " << k;
    }
  }
}

TEST(CapillaryLaws, RuptureDistanceIsLianEq8) {
  for (double theta : {0.0, 0.5}) {
    const double v = 3e-14;
    const CapillaryParameters p{1e-3, 2e-3, v, kGamma, theta};
    const double want = (1.0 + 0.5 * theta) * std::cbrt(v);
    EXPECT_LT(rel(WillettCapillary(p).rupture_distance(), want), 1e-15);
    EXPECT_LT(rel(RabinovichCapillary(p).rupture_distance(), want), 1e-15);
    EXPECT_LT(rel(SoulieCapillary(p).rupture_distance(), want), 1e-15);
    EXPECT_LT(rel(wetsilo::lian_rupture_distance(v, theta), want), 1e-15);
  }
  // The paper's delta_n = 0.02 mm corresponds to V = 8e-15 m^3 at theta = 0.
  EXPECT_LT(rel(wetsilo::lian_rupture_distance(8e-15, 0.0), 2e-5), 1e-14);
}

TEST(CapillaryLaws, InvalidInputsThrowNamingTheArgument) {
  const CapillaryParameters good{1e-3, 1e-3, 1e-12, kGamma, 0.0};
  auto with = [&](auto change) {
    CapillaryParameters p = good;
    change(p);
    return p;
  };
  const auto bad_r1 = with([](CapillaryParameters& p) { p.radius1 = -1e-3; });
  const auto bad_r2 = with([](CapillaryParameters& p) { p.radius2 = 0.0; });
  const auto bad_v = with([](CapillaryParameters& p) { p.volume = 0.0; });
  const auto bad_t = with([](CapillaryParameters& p) { p.surface_tension = -0.07; });
  const auto bad_a = with([](CapillaryParameters& p) { p.contact_angle = 2.0; });
  expect_invalid([&] { WillettCapillary law(bad_r1); }, {"WillettCapillary", "radius1", "-0.001"});
  expect_invalid([&] { RabinovichCapillary law(bad_r2); }, {"RabinovichCapillary", "radius2"});
  expect_invalid([&] { SoulieCapillary law(bad_v); }, {"SoulieCapillary", "volume"});
  expect_invalid([&] { WillettCapillary law(bad_t); }, {"surface_tension", "-0.07"});
  expect_invalid([&] { SoulieCapillary law(bad_a); }, {"contact_angle", "2", "pi/2"});
  // V/R^3 = 10: far outside Willett's fit (f4 > 0, no limit at contact).
  const auto huge = with([](CapillaryParameters& p) { p.volume = 1e-8; });
  expect_invalid([&] { WillettCapillary law(huge); }, {"volume", "f4"});
  expect_invalid([] { wetsilo::lian_rupture_distance(-1.0, 0.0); }, {"volume"});
}

}  // namespace
