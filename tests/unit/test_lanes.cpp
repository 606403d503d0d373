// The force pass's four-at-a-time dry law (sim/lanes.hpp) against the law
// itself: for contacts of every kind (sticking, sliding either way, apart
// but in reach, equal and unequal masses, spinning) the lanes must give the
// pipeline's force, torque factor and spring bit for bit, one lane and four.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "wetsilo/contact/models.hpp"
#include "wetsilo/sim/lanes.hpp"

namespace wetsilo {
namespace {

struct Case {
  Vec xi, xj, vi, vj;
  double wi, wj, ri, rj, mi, mj, shear;
};

struct Reference {
  double fx, fy, t, shear, overlap;
};

// What the engine's scalar pair loop computes for the dry model: the
// geometry as it fills it, then DryModel::force, then the force on i.
Reference reference(const Case& c, const DryModel& model, double dt) {
  const Vec dx = c.xj - c.xi;
  const double d = std::sqrt(norm2(dx));
  ContactGeometry g;
  g.normal = (1.0 / d) * dx;
  g.gap = d - (c.ri + c.rj);
  g.radius_i = c.ri;
  g.radius_j = c.rj;
  g.mass_eff = c.mi * c.mj / (c.mi + c.mj);
  g.mass_eff_root = c.mi == c.mj ? 0.70710678118654752440 * std::sqrt(c.mi) : std::sqrt(g.mass_eff);
  const Vec dv = c.vi - c.vj;
  g.approach_speed = dot(dv, g.normal);
  g.slip = tangential_part(dv, g.normal) + (c.wi * c.ri + c.wj * c.rj);
  g.dt = dt;
  ContactHistory h;
  h.shear = c.shear;
  ContactEvents ev;
  const ContactForce cf = model.force(g, h, ev);
  const Vec f = tangent_vector(cf.tangential, g.normal) - cf.normal * g.normal;
  return {f.x, f.y, cf.tangential, h.shear, -g.gap};
}

lanes::DryIn<double> input(const Case& c) {
  lanes::DryIn<double> in;
  in.dx = c.xj.x - c.xi.x;
  in.dy = c.xj.y - c.xi.y;
  in.ri = c.ri;
  in.rj = c.rj;
  in.dvx = c.vi.x - c.vj.x;
  in.dvy = c.vi.y - c.vj.y;
  in.spin = c.wi * c.ri + c.wj * c.rj;
  in.root = lanes::pair_mass_root(c.mi, c.mj, std::sqrt(c.mi));
  in.shear = c.shear;
  return in;
}

std::vector<Case> cases() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Case> out;
  for (int n = 0; n < 4000; ++n) {
    Case c;
    c.ri = 1e-3 * (1.0 + 0.25 * u(rng));
    c.rj = n % 3 == 0 ? c.ri : 1e-3 * (1.0 + 0.25 * u(rng));
    c.mi = 2000.0 * 3.141592653589793 * c.ri * c.ri;
    c.mj = 2000.0 * 3.141592653589793 * c.rj * c.rj;
    const double angle = 3.141592653589793 * u(rng);
    // Gaps from 5 % overlap to just apart (in reach of a wider screen).
    const double d = (c.ri + c.rj) * (1.0 - 0.05 * (0.5 + 0.5 * u(rng)) + (n % 7 == 0 ? 0.01 : 0.0));
    c.xi = {0.1 * u(rng), 0.1 * u(rng)};
    c.xj = c.xi + Vec{d * std::cos(angle), d * std::sin(angle)};
    c.vi = {0.5 * u(rng), 0.5 * u(rng)};
    c.vj = {0.5 * u(rng), 0.5 * u(rng)};
    c.wi = 50.0 * u(rng);
    c.wj = 50.0 * u(rng);
    // Springs from none to well past the Coulomb limit, either sign.
    c.shear = n % 5 == 0 ? 0.0 : 40.0 * u(rng);
    out.push_back(c);
  }
  return out;
}

constexpr double kDt = 3.5e-6;

lanes::DryConstants constants_of(const DryModel& model, double dt) {
  const LinearSpringDashpot::Dashpots dp = model.dry.dashpots();
  return {model.dry.normal_stiffness, model.dry.tangential_stiffness * dt, model.dry.friction, dp.normal,
          dp.tangential};
}

bool same(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

TEST(Lanes, OneLaneGivesTheDryLawBitForBit) {
  const DryModel model;
  const lanes::DryConstants kc = constants_of(model, kDt);
  int slid = 0, apart = 0;
  for (const Case& c : cases()) {
    const Reference r = reference(c, model, kDt);
    const lanes::DryOut<double> o = lanes::dry_contact(input(c), kc);
    ASSERT_TRUE(same(o.fx, r.fx) && same(o.fy, r.fy) && same(o.t, r.t) && same(o.shear, r.shear) &&
                same(o.overlap, r.overlap))
        << o.fx << " " << r.fx << " / " << o.t << " " << r.t << " / " << o.shear << " " << r.shear;
    slid += std::abs(r.shear) < std::abs(c.shear) - 1e-9 ? 1 : 0;
    apart += r.overlap < 0.0 ? 1 : 0;
  }
  EXPECT_GT(slid, 100);  // the cases reach the Coulomb limit
  EXPECT_GT(apart, 50);  // and the apart branch
}

#if defined(__AVX2__)
TEST(Lanes, FourLanesGiveTheDryLawBitForBit) {
  const DryModel model;
  const lanes::DryConstants kc = constants_of(model, kDt);
  const std::vector<Case> all = cases();
  for (std::size_t n = 0; n + 4 <= all.size(); n += 4) {
    lanes::DryIn<double> one[4];
    for (int l = 0; l < 4; ++l) one[l] = input(all[n + static_cast<std::size_t>(l)]);
    const auto pack = [&](double lanes::DryIn<double>::*field) {
      return lanes::Lanes4{_mm256_setr_pd(one[0].*field, one[1].*field, one[2].*field, one[3].*field)};
    };
    using D = lanes::DryIn<double>;
    const lanes::DryIn<lanes::Lanes4> in{pack(&D::dx),    pack(&D::dy),   pack(&D::ri),   pack(&D::rj),
                                         pack(&D::dvx),   pack(&D::dvy),  pack(&D::spin), pack(&D::root),
                                         pack(&D::shear)};
    const lanes::DryOut<lanes::Lanes4> o = lanes::dry_contact(in, kc);
    alignas(32) double fx[4], fy[4], t[4], sh[4];
    _mm256_store_pd(fx, o.fx.v);
    _mm256_store_pd(fy, o.fy.v);
    _mm256_store_pd(t, o.t.v);
    _mm256_store_pd(sh, o.shear.v);
    for (int l = 0; l < 4; ++l) {
      const Reference r = reference(all[n + static_cast<std::size_t>(l)], model, kDt);
      ASSERT_TRUE(same(fx[l], r.fx) && same(fy[l], r.fy) && same(t[l], r.t) && same(sh[l], r.shear))
          << "case " << n + static_cast<std::size_t>(l);
    }
  }
}
#endif

}  // namespace
}  // namespace wetsilo
