// The dry contact law on several contacts at once (the force pass's lanes
// way, sim/force_pass_impl.hpp): the operations of pair_entry with ContactModel<
// NoCohesion> (contact/pipeline.hpp, contact/laws/linear.hpp), written once
// over a lane type, so that the same source gives the scalar version (one
// contact, D = double), the AVX2 version (four contacts, D = Lanes4) and the
// AVX-512 version (eight contacts, D = Lanes8).
// Every operation is an IEEE add, sub, mul, div or sqrt, a compare or a
// select, in the scalar code's order (the library is built without FMA and
// without contraction), so every lane gives the scalar bits exactly; min
// and max are written as the selects std::min and std::max are, signed
// zeros included (the _mm256_min_pd / max_pd instructions differ from them
// on those).
#pragma once

#include <cmath>

#if defined(__AVX2__)
// GCC 12 warns of the undefined upper lanes that its own AVX-512 intrinsics
// (_mm512_undefined_pd in insertf64x4, sqrt, max) pass through; the warning
// is placed at the header's lines, so it is silenced for them alone.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif

namespace wetsilo::lanes {

// One lane: the scalar code.
inline double select(bool m, double a, double b) { return m ? a : b; }
inline double vsqrt(double a) { return std::sqrt(a); }
inline double vmin(double a, double b) { return b < a ? b : a; }  // std::min
inline double vmax(double a, double b) { return a < b ? b : a; }  // std::max
inline double vabs(double a) { return std::abs(a); }
inline double splat(double a, double) { return a; }
inline bool mand(bool a, bool b) { return a && b; }
inline bool mor(bool a, bool b) { return a || b; }
inline bool mnot(bool a) { return !a; }

#if defined(__AVX2__)
struct Lanes4 {
  __m256d v;
};
struct Mask4 {
  __m256d m;
};
inline Lanes4 operator+(Lanes4 a, Lanes4 b) { return {_mm256_add_pd(a.v, b.v)}; }
inline Lanes4 operator-(Lanes4 a, Lanes4 b) { return {_mm256_sub_pd(a.v, b.v)}; }
inline Lanes4 operator*(Lanes4 a, Lanes4 b) { return {_mm256_mul_pd(a.v, b.v)}; }
inline Lanes4 operator/(Lanes4 a, Lanes4 b) { return {_mm256_div_pd(a.v, b.v)}; }
/// Exact negation (the sign bit), as the scalar unary minus.
inline Lanes4 operator-(Lanes4 a) { return {_mm256_xor_pd(a.v, _mm256_set1_pd(-0.0))}; }
inline Mask4 operator<(Lanes4 a, Lanes4 b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_LT_OQ)}; }
inline Mask4 operator>(Lanes4 a, Lanes4 b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_GT_OQ)}; }
inline Mask4 operator<=(Lanes4 a, Lanes4 b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_LE_OQ)}; }
inline Mask4 operator==(Lanes4 a, Lanes4 b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_EQ_OQ)}; }
inline Lanes4 select(Mask4 m, Lanes4 a, Lanes4 b) { return {_mm256_blendv_pd(b.v, a.v, m.m)}; }
inline Lanes4 vsqrt(Lanes4 a) { return {_mm256_sqrt_pd(a.v)}; }
inline Lanes4 vmin(Lanes4 a, Lanes4 b) { return select(b < a, b, a); }
inline Lanes4 vmax(Lanes4 a, Lanes4 b) { return select(a < b, b, a); }
inline Lanes4 vabs(Lanes4 a) { return {_mm256_andnot_pd(_mm256_set1_pd(-0.0), a.v)}; }
inline Lanes4 splat(double a, Lanes4) { return {_mm256_set1_pd(a)}; }
inline Mask4 mand(Mask4 a, Mask4 b) { return {_mm256_and_pd(a.m, b.m)}; }
inline Mask4 mor(Mask4 a, Mask4 b) { return {_mm256_or_pd(a.m, b.m)}; }
inline Mask4 mnot(Mask4 a) { return {_mm256_xor_pd(a.m, _mm256_castsi256_pd(_mm256_set1_epi64x(-1)))}; }
#endif

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
// Eight lanes (AVX-512): the same operations on a register twice as wide,
// the compares into a mask register. Where a core executes 512-bit vectors
// at full width (AMD Zen 5, Intel server cores), the law costs about half
// as much per contact as with four lanes.
struct Lanes8 {
  __m512d v;
};
struct Mask8 {
  __mmask8 m;
};
inline Lanes8 operator+(Lanes8 a, Lanes8 b) { return {_mm512_add_pd(a.v, b.v)}; }
inline Lanes8 operator-(Lanes8 a, Lanes8 b) { return {_mm512_sub_pd(a.v, b.v)}; }
inline Lanes8 operator*(Lanes8 a, Lanes8 b) { return {_mm512_mul_pd(a.v, b.v)}; }
inline Lanes8 operator/(Lanes8 a, Lanes8 b) { return {_mm512_div_pd(a.v, b.v)}; }
inline Lanes8 operator-(Lanes8 a) { return {_mm512_xor_pd(a.v, _mm512_set1_pd(-0.0))}; }
inline Mask8 operator<(Lanes8 a, Lanes8 b) { return {_mm512_cmp_pd_mask(a.v, b.v, _CMP_LT_OQ)}; }
inline Mask8 operator>(Lanes8 a, Lanes8 b) { return {_mm512_cmp_pd_mask(a.v, b.v, _CMP_GT_OQ)}; }
inline Mask8 operator<=(Lanes8 a, Lanes8 b) { return {_mm512_cmp_pd_mask(a.v, b.v, _CMP_LE_OQ)}; }
inline Mask8 operator==(Lanes8 a, Lanes8 b) { return {_mm512_cmp_pd_mask(a.v, b.v, _CMP_EQ_OQ)}; }
inline Lanes8 select(Mask8 m, Lanes8 a, Lanes8 b) { return {_mm512_mask_blend_pd(m.m, b.v, a.v)}; }
inline Lanes8 vsqrt(Lanes8 a) { return {_mm512_sqrt_pd(a.v)}; }
inline Lanes8 vmin(Lanes8 a, Lanes8 b) { return select(b < a, b, a); }
inline Lanes8 vmax(Lanes8 a, Lanes8 b) { return select(a < b, b, a); }
inline Lanes8 vabs(Lanes8 a) { return {_mm512_andnot_pd(_mm512_set1_pd(-0.0), a.v)}; }
inline Lanes8 splat(double a, Lanes8) { return {_mm512_set1_pd(a)}; }
inline Mask8 mand(Mask8 a, Mask8 b) { return {static_cast<__mmask8>(a.m & b.m)}; }
inline Mask8 mor(Mask8 a, Mask8 b) { return {static_cast<__mmask8>(a.m | b.m)}; }
inline Mask8 mnot(Mask8 a) { return {static_cast<__mmask8>(~a.m)}; }
#endif

/// Two lane vectors as one (Twice<Lanes8>: sixteen lanes): each operation
/// on both halves, so that the law's long chain of dependent operations
/// (a square root, a division) runs for two independent groups at once.
template <class L>
struct Twice {
  L a, b;
};
template <class L>
inline Twice<L> operator+(Twice<L> x, Twice<L> y) { return {x.a + y.a, x.b + y.b}; }
template <class L>
inline Twice<L> operator-(Twice<L> x, Twice<L> y) { return {x.a - y.a, x.b - y.b}; }
template <class L>
inline Twice<L> operator*(Twice<L> x, Twice<L> y) { return {x.a * y.a, x.b * y.b}; }
template <class L>
inline Twice<L> operator/(Twice<L> x, Twice<L> y) { return {x.a / y.a, x.b / y.b}; }
template <class L>
inline Twice<L> operator-(Twice<L> x) { return {-x.a, -x.b}; }
template <class L>
inline auto operator<(Twice<L> x, Twice<L> y) { return Twice<decltype(x.a < y.a)>{x.a < y.a, x.b < y.b}; }
template <class L>
inline auto operator>(Twice<L> x, Twice<L> y) { return Twice<decltype(x.a > y.a)>{x.a > y.a, x.b > y.b}; }
template <class L>
inline auto operator<=(Twice<L> x, Twice<L> y) { return Twice<decltype(x.a <= y.a)>{x.a <= y.a, x.b <= y.b}; }
template <class L>
inline auto operator==(Twice<L> x, Twice<L> y) { return Twice<decltype(x.a == y.a)>{x.a == y.a, x.b == y.b}; }
template <class M, class L>
inline Twice<L> select(Twice<M> m, Twice<L> x, Twice<L> y) { return {select(m.a, x.a, y.a), select(m.b, x.b, y.b)}; }
template <class L>
inline Twice<L> vsqrt(Twice<L> x) { return {vsqrt(x.a), vsqrt(x.b)}; }
template <class L>
inline Twice<L> vmin(Twice<L> x, Twice<L> y) { return {vmin(x.a, y.a), vmin(x.b, y.b)}; }
template <class L>
inline Twice<L> vmax(Twice<L> x, Twice<L> y) { return {vmax(x.a, y.a), vmax(x.b, y.b)}; }
template <class L>
inline Twice<L> vabs(Twice<L> x) { return {vabs(x.a), vabs(x.b)}; }
template <class L>
inline Twice<L> splat(double v, Twice<L>) { return {splat(v, L{}), splat(v, L{})}; }
template <class M>
inline Twice<M> mand(Twice<M> x, Twice<M> y) { return {mand(x.a, y.a), mand(x.b, y.b)}; }
template <class M>
inline Twice<M> mor(Twice<M> x, Twice<M> y) { return {mor(x.a, y.a), mor(x.b, y.b)}; }
template <class M>
inline Twice<M> mnot(Twice<M> x) { return {mnot(x.a), mnot(x.b)}; }

/// sqrt(m_eff) of a pair, as pair_entry has it: (1/sqrt 2) sqrt(m_i) for
/// equal masses, else sqrt(m_i m_j / (m_i + m_j)). It depends on the pair
/// alone, so the force pass keeps it per list entry.
inline double pair_mass_root(double mi, double mj, double sqrt_mi) {
  return mi == mj ? 0.70710678118654752440 * sqrt_mi : std::sqrt(mi * mj / (mi + mj));
}

/// The per-pass constants of the dry law.
struct DryConstants {
  double kn, ks_dt, friction;
  double dash_n, dash_t;  ///< 2 beta sqrt(k) (LinearSpringDashpot::Dashpots)
};

/// What the engine reads of one contact (a lane each).
template <class D>
struct DryIn {
  D dx, dy;      ///< x_j - x_i
  D ri, rj;      ///< radii
  D dvx, dvy;    ///< v_i - v_j
  D spin;        ///< w_i R_i + w_j R_j
  D root;        ///< sqrt(m_eff) as pair_entry has it (pair_mass_root)
  D shear;       ///< the stored tangential spring
};

template <class D>
struct DryOut {
  D fx, fy;   ///< force on i (the partner gets -f)
  D t;        ///< torque factor (torque R_i t on i, R_j t on j)
  D shear;    ///< the spring to store
  D overlap;  ///< -gap, for the largest-overlap check
  D rmin;     ///< min(R_i, R_j)
  D fn;       ///< the normal force (+ repulsive), as ContactForce::normal
};

/// The contact's frame as pair_entry fills ContactGeometry: the unit normal
/// from i to j, the gap, the approach speed and the slip.
template <class D>
struct Frame {
  D nx, ny, gap, approach, slip;
};

template <class D>
inline Frame<D> frame_of(const DryIn<D>& in) {
  const D d2 = in.dx * in.dx + in.dy * in.dy;
  const D sum_r = in.ri + in.rj;
  const D d = vsqrt(d2);
  const D inv = splat(1.0, in.dx) / d;
  const D nx = inv * in.dx, ny = inv * in.dy;
  return {nx, ny, d - sum_r, in.dvx * nx + in.dvy * ny, (in.dvx * -ny + in.dvy * nx) + in.spin};
}

/// The force on i, the torque factor and the rest of DryOut from the law's
/// normal (+ repulsive) and tangential forces: f = F_t perp(n) - F_n n.
template <class D>
inline DryOut<D> out_of(const DryIn<D>& in, D nx, D ny, D gap, D fn, D ft, D spring) {
  DryOut<D> out;
  out.shear = spring;
  out.fx = ft * -ny - fn * nx;
  out.fy = ft * nx - fn * ny;
  out.t = ft;
  out.overlap = -gap;
  out.rmin = vmin(in.ri, in.rj);
  out.fn = fn;
  return out;
}

/// pair_entry with the dry model for a contact in reach (d^2 < (R_i + R_j)^2
/// decided by the screen): the same operations in the same order.
template <class D>
inline DryOut<D> dry_contact(const DryIn<D>& in, const DryConstants& k) {
  const D zero = splat(0.0, in.dx);
  const auto [nx, ny, gap, approach, slip] = frame_of(in);
  const D root = in.root;
  // In contact: normal spring and dashpot, clipped at 0; the spring's trial
  // and the Coulomb clamp (LinearSpringDashpot::coulomb).
  const D fn_touch = vmax(splat(k.kn, in.dx) * -gap + (splat(k.dash_n, in.dx) * root) * approach, zero);
  const D s = in.shear - splat(k.ks_dt, in.dx) * slip;
  const D trial = s - (splat(k.dash_t, in.dx) * root) * slip;
  const D limit = splat(k.friction, in.dx) * vmax(fn_touch + zero, zero);
  const auto slide = vabs(trial) > limit;
  const D ft_touch = vmin(vmax(trial, -limit), limit);
  // Apart (gap > 0 though in reach by the screen's test): no force, the
  // spring cleared; ContactModel::force returns {-adhesion, {}} = {-0, 0}.
  const auto apart = gap > zero;
  const D fn = select(apart, splat(-0.0, in.dx), fn_touch - zero);
  const D ft = select(apart, zero, ft_touch);
  return out_of(in, nx, ny, gap, fn, ft, select(apart, zero, select(slide, ft_touch, s)));
}

/// The contact bond's strengths (ContactBond).
struct BondStrengths {
  double normal, shear;
};

/// What the bond law adds to DryOut: the lanes whose bond broke this step.
template <class D, class Mask>
struct BondOut {
  DryOut<D> dry;
  Mask broke;
};

/// pair_entry with ContactModel<ContactBond> (bond_new_contacts off: no new
/// bond is made here) for an entry in reach, `bonded` its intact-bond flag:
/// the pipeline's operations in its order. A broken bond's flags and count
/// are the caller's to set (broke).
template <class D, class Mask>
inline BondOut<D, Mask> bond_contact(const DryIn<D>& in, Mask bonded, const DryConstants& k, const BondStrengths& b) {
  const D zero = splat(0.0, in.dx);
  const auto [nx, ny, gap, approach, slip] = frame_of(in);
  const D root = in.root;
  const auto apart = gap > zero;
  // Normal force, clipped at 0 unless bonded; the spring's trial (stored).
  const D fn0 = splat(k.kn, in.dx) * -gap + (splat(k.dash_n, in.dx) * root) * approach;
  const D fn1 = select(bonded, fn0, vmax(fn0, zero));
  const D s = in.shear - splat(k.ks_dt, in.dx) * slip;
  const D trial = s - (splat(k.dash_t, in.dx) * root) * slip;
  // ContactBond::breaks(fn, |spring|): tension or shear over the strength.
  const auto broke = mand(bonded, mor(-fn1 > splat(b.normal, in.dx), vabs(s) > splat(b.shear, in.dx)));
  const auto holds = mand(bonded, mnot(broke));
  // Not bonded, or just broken: clipped, Coulomb (a bond broken apart: nothing left).
  const D fn2 = select(broke, vmax(fn1, zero), fn1);
  const D limit = splat(k.friction, in.dx) * vmax(fn2 + zero, zero);
  const auto slide = vabs(trial) > limit;
  const D ft_c = vmin(vmax(trial, -limit), limit);
  const auto dry_apart = mand(apart, mnot(bonded));     // {-0, 0}, spring cleared
  const auto broke_apart = mand(broke, apart);          // {0, 0}, spring cleared
  D fn = select(holds, fn1, fn2 - zero);
  D ft = select(holds, trial, ft_c);
  D spring = select(holds, s, select(slide, ft_c, s));
  fn = select(broke_apart, zero, fn);
  ft = select(broke_apart, zero, ft);
  spring = select(broke_apart, zero, spring);
  fn = select(dry_apart, splat(-0.0, in.dx), fn);
  ft = select(dry_apart, zero, ft);
  spring = select(dry_apart, zero, spring);
  return {out_of(in, nx, ny, gap, fn, ft, spring), broke};
}

/// The paper's user-defined bridge (LinearBridge): F_cmax, delta_n, the
/// fraction left at delta_n, whether wetting has started.
struct BridgeLaw {
  double max_force, rupture_distance, rupture_fraction;
  bool active;
};

/// What the bridge law adds to DryOut: the lanes whose bridge formed or
/// ruptured this step (the caller sets their flags and counts).
template <class D, class Mask>
struct BridgeOut {
  DryOut<D> dry;
  Mask formed, ruptured;
};

/// pair_entry with ContactModel<LinearBridge> for an entry in reach, `bridge`
/// its living-bridge flag: LinearBridge::update, then the pipeline, in their
/// order of operations.
template <class D, class Mask>
inline BridgeOut<D, Mask> bridge_contact(const DryIn<D>& in, Mask bridge, const DryConstants& k, const BridgeLaw& b) {
  const D zero = splat(0.0, in.dx);
  const auto [nx, ny, gap, approach, slip] = frame_of(in);
  const D root = in.root;
  const D fmax = splat(b.max_force, in.dx);
  // LinearBridge::update: a living bridge ruptures past delta_n, else pulls
  // with attraction(gap); none forms at touch.
  const auto active = splat(b.active ? 1.0 : 0.0, in.dx) > zero;
  const auto touching = gap <= zero;  // the law's test (false for NaN, as there)
  const auto ruptured = mand(mand(active, bridge), gap > splat(b.rupture_distance, in.dx));
  const auto formed = mand(mand(active, mnot(bridge)), touching);
  const D pull = fmax * (splat(1.0, in.dx) -
                         (splat(1.0 - b.rupture_fraction, in.dx) * gap) / splat(b.rupture_distance, in.dx));
  const D attraction = select(touching, fmax, pull);
  const D living = select(ruptured, zero, attraction);
  const D adhesion = select(active, select(bridge, living, select(formed, fmax, zero)), zero);
  // The pipeline, not bonded.
  const D fn0 = vmax(splat(k.kn, in.dx) * -gap + (splat(k.dash_n, in.dx) * root) * approach, zero);
  const D s = in.shear - splat(k.ks_dt, in.dx) * slip;
  const D trial = s - (splat(k.dash_t, in.dx) * root) * slip;
  const D limit = splat(k.friction, in.dx) * vmax(fn0 + adhesion, zero);
  const auto slide = vabs(trial) > limit;
  const D ft_c = vmin(vmax(trial, -limit), limit);
  const auto apart = gap > zero;  // {-adhesion, 0}, spring cleared
  const D fn = select(apart, -adhesion, fn0 - adhesion);
  const D ft = select(apart, zero, ft_c);
  return {out_of(in, nx, ny, gap, fn, ft, select(apart, zero, select(slide, ft_c, s))), formed, ruptured};
}

}  // namespace wetsilo::lanes
