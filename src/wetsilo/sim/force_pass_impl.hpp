// The force pass's body (force_pass.hpp says what it is): the kernels of one
// pair and one wall entry, the lanes way's chunks, a block, and the pass with
// its threads. A template over the contact model, instantiated by
// sim/laws.cpp for the built-in laws (and by a test for its own law).
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "wetsilo/core/constants.hpp"
#include "wetsilo/sim/force_pass.hpp"
#include "wetsilo/sim/lane_kits.hpp"
#include "wetsilo/sim/lanes.hpp"
#include "wetsilo/sim/simulation_params.hpp"

#ifdef WETSILO_HAVE_OPENMP
#include <omp.h>
#endif
#if defined(__AVX2__)
#include <immintrin.h>  // (through lanes.hpp first: see there)
#endif

namespace wetsilo {
namespace force_detail {
// Internal linkage, as when these lived in one .cpp: GCC then specialises the
// kernels per call site (e.g. its .isra clones of dense_chunk), which its
// inline, external-linkage form did not get (3 % of a jammed trial). Each
// file that includes this one gets its own copy; only sim/laws.cpp and a
// test that adds a law do.
namespace {

inline constexpr double kInvSqrt2 = 0.70710678118654752440;

// This thread's number and the team's size (0 and 1 without OpenMP).
inline int thread_num() {
#ifdef WETSILO_HAVE_OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}
inline int team_size() {
#ifdef WETSILO_HAVE_OPENMP
  return omp_get_num_threads();
#else
  return 1;
#endif
}

// Blocks [0, n) taken from both ends by two threads: the front one ascending
// from 0, the back one descending from n - 1, until they meet. As balanced as
// a dynamic schedule, and each thread takes one contiguous run, which moves
// little from pass to pass. One atomic word holds both ends (front << 32 |
// back), so a block is taken once.
class BlockEnds {
 public:
  explicit BlockEnds(std::size_t n) : ends_(static_cast<std::uint64_t>(n)) {}
  /// Takes the next block from the front or the back; false when none is left.
  bool take(bool front, std::size_t& block) {
    std::uint64_t cur = ends_.load(std::memory_order_relaxed), next = 0;
    do {
      const std::uint64_t lo = cur >> 32, hi = cur & 0xffffffffu;
      if (lo >= hi) return false;
      block = static_cast<std::size_t>(front ? lo : hi - 1);
      next = front ? ((lo + 1) << 32) | hi : (lo << 32) | (hi - 1);
    } while (!ends_.compare_exchange_weak(cur, next, std::memory_order_relaxed));
    return true;
  }
  /// Where they met: the front thread took [0, meet()).
  [[nodiscard]] std::size_t meet() const { return static_cast<std::size_t>(ends_.load() >> 32); }

 private:
  std::atomic<std::uint64_t> ends_;
};

/// Rows per chunk of the screen way.
inline constexpr std::size_t kChunkRows = 64;


// The part of an ascending list of particles that lies in [i0, i1), as
// offsets [first, last) into it.
inline std::pair<std::size_t, std::size_t> rows_within(const std::vector<std::uint32_t>& ids, std::size_t i0,
                                                       std::size_t i1) {
  const auto a = std::lower_bound(ids.begin(), ids.end(), static_cast<std::uint32_t>(i0));
  const auto b = std::lower_bound(a, ids.end(), static_cast<std::uint32_t>(i1));
  return {static_cast<std::size_t>(a - ids.begin()), static_cast<std::size_t>(b - ids.begin())};
}

struct PairResult {
  Vec f;
  double t;
  double fn;  ///< normal force (N, + repulsive)
  bool on;
};

// What pair_entry reads, as plain pointers: a way makes one before its loop
// and the compiler keeps them in registers (through the vectors it reloads
// their data pointers after each entry's stores).
struct PairArrays {
  const Vec* position;
  const Vec* velocity;
  const double* angular_velocity;
  const double* radius;
  const double* mass;
  const double* sqrt_mass;
  const double* liquid;
  const std::uint32_t* partner;
  ContactHistory* history;
  PairArrays(const Particles& p, ContactList& pairs)
      : position(p.position.data()), velocity(p.velocity.data()), angular_velocity(p.angular_velocity.data()),
        radius(p.radius.data()), mass(p.mass.data()), sqrt_mass(p.sqrt_mass.data()), liquid(p.liquid.data()),
        partner(pairs.partner.data()), history(pairs.history.data()) {}
};

/// The force of one pair entry (on the owner i; -f on the partner) and the
/// torque factor t (torque on i is R_i t, on j R_j t). on = false: out of
/// reach, nothing acts. The same code serves the serial and threaded loops.
template <class M>
[[gnu::always_inline]] inline PairResult pair_entry(const PairArrays& p, std::size_t i, std::uint32_t k, const M& pm,
                                                    const LinearSpringDashpot::Dashpots& dp, double pair_reach,
                                                    double dt, ContactEvents& ev, double& max_ov) {
  const Vec xi = p.position[i];
  const double ri = p.radius[i];
  const std::uint32_t j = p.partner[k];
  ContactHistory& h = p.history[k];
  const Vec dx = p.position[j] - xi;
  const double d2 = norm2(dx);
  const double sum_r = ri + p.radius[j];
  const double cut = sum_r + pair_reach;
  if (d2 >= cut * cut && (h.flags & M::live_flags) == 0) {
    h.shear = {};
    return {{}, 0.0, 0.0, false};
  }
  const double d = std::sqrt(d2);
  ContactGeometry geo;
  geo.normal = (1.0 / d) * dx;
  geo.gap = d - sum_r;
  geo.radius_i = ri;
  geo.radius_j = p.radius[j];
  const double mi = p.mass[i], mj = p.mass[j];
  geo.mass_eff = mi * mj / (mi + mj);
  geo.mass_eff_root = mi == mj ? kInvSqrt2 * p.sqrt_mass[i] : std::sqrt(geo.mass_eff);
  // Relative velocity at the contact point: (v_i - v_j) + (w_i R_i + w_j R_j) t,
  // t = perp(n) (core/vec.hpp: cross(w, r) = w perp(r)); the spin term has no
  // part along n.
  const Vec dv = p.velocity[i] - p.velocity[j];
  geo.approach_speed = dot(dv, geo.normal);
  geo.slip = tangential_part(dv, geo.normal) + (p.angular_velocity[i] * ri + p.angular_velocity[j] * p.radius[j]);
  geo.dt = dt;
  if constexpr (M::migrates_liquid) {
    geo.liquid_i = p.liquid[i];
    geo.liquid_j = p.liquid[j];
  }
  const ContactForce cf = pm.force(geo, h, ev, dp);
  // max_ov = max(overlap / smaller radius), dividing only for a new maximum.
  const double rmin = std::min(ri, p.radius[j]);
  if (-geo.gap > max_ov * rmin) max_ov = -geo.gap / rmin;
  // Torque factor: n x (F_t t) = F_t (t = perp(n), |n| = 1).
  return {tangent_vector(cf.tangential, geo.normal) - cf.normal * geo.normal, cf.tangential, cf.normal, true};
}

/// The force of one wall entry on particle i and its torque; on = false when
/// out of reach (or past an open end).
struct WallResult {
  Vec f;
  double torque;
  bool on;
};

template <class M>
[[gnu::always_inline]] inline WallResult wall_entry(const Particles& p, const std::vector<PreparedSegment>& walls,
                                                    ContactList& wl, WallLoads& loads, std::size_t i, std::uint32_t k,
                                                    const M& wm,
                                                    const LinearSpringDashpot::Dashpots& dp, double wall_reach,
                                                    double dt, ContactEvents& ev, double& max_ov) {
  const Vec xi = p.position[i];
  const double ri = p.radius[i];
  const PreparedSegment& w = walls[wl.partner[k]];
  ContactHistory& h = wl.history[k];
  const SegmentClosest2 c = closest_on_segment2(w, xi);
  const double cut = ri + wall_reach;
  if ((c.distance2 >= cut * cut && (h.flags & M::live_flags) == 0) || !std::isfinite(c.distance2) ||
      c.distance2 <= 0.0) {
    h.shear = {};
    loads.normal_force[k] = 0.0;
    loads.force[k] = {};
    return {{}, 0.0, false};
  }
  const double dist = std::sqrt(c.distance2);
  ContactGeometry geo;
  geo.normal = (1.0 / dist) * (c.point - xi);
  geo.gap = dist - ri;
  geo.radius_i = ri;
  geo.radius_j = 0.0;
  geo.mass_eff = p.mass[i];
  geo.mass_eff_root = p.sqrt_mass[i];
  geo.approach_speed = dot(p.velocity[i], geo.normal);  // the wall is at rest
  geo.slip = tangential_part(p.velocity[i], geo.normal) + p.angular_velocity[i] * ri;
  geo.dt = dt;
  if constexpr (M::migrates_liquid) geo.liquid_i = p.liquid[i];
  const ContactForce cf = wm.force(geo, h, ev, dp);
  const Vec f = tangent_vector(cf.tangential, geo.normal) - cf.normal * geo.normal;
  loads.force[k] = f;
  loads.normal_force[k] = cf.normal;
  loads.point[k] = c.point;
  if (-geo.gap > max_ov * ri) max_ov = -geo.gap / ri;
  return {f, ri * cf.tangential, true};
}

/// Models whose pair and wall laws the force pass evaluates several entries at a time (lanes.hpp).
template <class M>
inline constexpr bool kBatchLaw =
    std::is_same_v<M, DryModel> || std::is_same_v<M, BondModel> || std::is_same_v<M, LinearBridgeModel>;
/// Whether this instance of such a model can take the batch way: the lanes
/// make no new bond (ContactBond::bond_new_contacts off, the paper's way).
template <class M>
bool batch_way(const M& m) {
  if constexpr (std::is_same_v<M, BondModel>)
    return !m.cohesion.bond_new_contacts;
  else
    return kBatchLaw<M>;
}

/// The sums of `count` particles ids[0..count) from W records each (slots,
/// W per particle, row after row), each record times (1, 1, r_i, 0) added to
/// (force, torque) in slot order: no branch on the particles' contacts.
template <std::size_t W>
[[gnu::always_inline]] inline void gather_fixed(const std::uint32_t* ids, std::ptrdiff_t count,
                                                const std::uint32_t* slots, const ChunkEntry* cf, Vec* force,
                                                double* torque, const double* radius) {
  for (std::ptrdiff_t n = 0; n < count; ++n, slots += W) {
    const std::size_t i = ids[n];
#if defined(__AVX2__)
    const __m256d mult = _mm256_setr_pd(1.0, 1.0, radius[i], 0.0);
    __m256d acc = _mm256_setr_pd(force[i].x, force[i].y, torque[i], 0.0);
    for (std::size_t m = 0; m < W; ++m) acc = _mm256_add_pd(acc, _mm256_mul_pd(_mm256_load_pd(&cf[slots[m]].fx), mult));
    _mm_storeu_pd(&force[i].x, _mm256_castpd256_pd128(acc));
    torque[i] = _mm_cvtsd_f64(_mm256_extractf128_pd(acc, 1));
#else
    const double ri = radius[i];
    Vec fi = force[i];
    double ti = torque[i];
    for (std::size_t m = 0; m < W; ++m) {
      fi += Vec{cf[slots[m]].fx, cf[slots[m]].fy};
      ti += ri * cf[slots[m]].t;
    }
    force[i] = fi;
    torque[i] = ti;
#endif
  }
}

/// What a law of lanes.hpp changed in one entry's state this step: a bond
/// broken, a bridge formed or ruptured; its flags and the counts follow.
inline void record_events(ContactHistory& h, bool broke, bool formed, bool ruptured, ContactEvents& ev) {
  if (broke) {
    h.clear(ContactHistory::kBonded);
    h.set(ContactHistory::kBondBroken);
    ++ev.bonds_broken;
  }
  if (formed) {
    h.set(ContactHistory::kBridge);
    ++ev.bridges_formed;
  }
  if (ruptured) {
    h.clear(ContactHistory::kBridge);
    ++ev.bridges_ruptured;
  }
}

/// The lanes way's live pair entries (ForcePass): by live index q, the entry
/// of the lists, its row, its partner and its mass root; and, while no
/// radius has changed since the pick, its row's and partner's radii (else
/// nullptr: read by index).
struct LiveEntries {
  const std::uint32_t* entry;
  const std::uint32_t* owner;
  const std::uint32_t* partner;
  const double* root;
  const double* ri = nullptr;
  const double* rj = nullptr;
};

/// The dry law's constants of a pass (lanes.hpp) from the law, the step and
/// its dashpot factors.
inline lanes::DryConstants dry_constants(const LinearSpringDashpot& lin, double dt,
                                         const LinearSpringDashpot::Dashpots& dp) {
  return {lin.normal_stiffness, lin.tangential_stiffness * dt, lin.friction, dp.normal, dp.tangential};
}

/// The constants of M's law beyond the dry ones (lanes.hpp): a bond's
/// strengths, a bridge's law; zeros for the others.
struct CohesionLanes {
  lanes::BondStrengths bond{0.0, 0.0};
  lanes::BridgeLaw bridge{0.0, 1.0, 0.0, false};
  template <class M>
  static CohesionLanes of(const M& model) {
    CohesionLanes c;
    if constexpr (std::is_same_v<M, BondModel>)
      c.bond = {model.cohesion.normal_strength, model.cohesion.shear_strength};
    if constexpr (std::is_same_v<M, LinearBridgeModel>)
      c.bridge = {model.cohesion.max_force, model.cohesion.rupture_distance, model.cohesion.rupture_fraction,
                  model.cohesion.active};
    return c;
  }
};

/// M's law (the dry one, the bond's or the bridge's) on the lanes of in.
/// hit: the lanes in reach, to which those a bond or a living bridge keeps
/// in reach at any distance are added (M::live_flags); a bond broken, a
/// bridge formed or ruptured in a lane of hit is recorded in its history
/// hq(l) and in ev (what the pipeline does).
/// With Wall, only the lanes of `valid` can be in reach (a wall entry
/// past an open end, or with the centre on the wall, is out at any flags).
template <class Kit, bool Wall = false, class M, class Hq>
[[gnu::always_inline]] inline lanes::DryOut<typename Kit::D> law_lanes(const M&, const lanes::DryIn<typename Kit::D>& in,
                                                                       const Hq& hq, typename Kit::Mask& hit,
                                                                       const lanes::DryConstants& kc,
                                                                       const CohesionLanes& co, ContactEvents& ev,
                                                                       typename Kit::Mask valid) {
  constexpr std::uint32_t W = Kit::W;
  constexpr bool kBond = std::is_same_v<M, BondModel>, kBridge = std::is_same_v<M, LinearBridgeModel>;
  // The lanes an intact bond or a living bridge keeps in reach.
  [[maybe_unused]] typename Kit::Mask kept = hit;
  if constexpr (kBond || kBridge) {
    kept = Kit::flag(hq, kBond ? ContactHistory::kBonded : ContactHistory::kBridge);
    hit = lanes::mor(hit, kept);
  }
  if constexpr (Wall) hit = lanes::mand(hit, valid);
  // The law's result not const, so that its dry member is moved out: a
  // const one was copied, and with sixteen lanes the bridge law's copy
  // spilled 58 vectors to the stack (the reason it once ran eight at a time).
  if constexpr (kBond) {
    auto bo = lanes::bond_contact(in, kept, kc, co.bond);
    if (const int broke = Kit::bits(lanes::mand(bo.broke, hit)); broke != 0) [[unlikely]]
      for (std::uint32_t l = 0; l < W; ++l) record_events(hq(l), (broke >> l & 1) != 0, false, false, ev);
    return bo.dry;
  } else if constexpr (kBridge) {
    auto bo = lanes::bridge_contact(in, kept, kc, co.bridge);
    const int formed = Kit::bits(lanes::mand(bo.formed, hit));
    const int ruptured = Kit::bits(lanes::mand(bo.ruptured, hit));
    if ((formed | ruptured) != 0) [[unlikely]]
      for (std::uint32_t l = 0; l < W; ++l)
        record_events(hq(l), false, (formed >> l & 1) != 0, (ruptured >> l & 1) != 0, ev);
    return bo.dry;
  } else {
    return lanes::dry_contact(in, kc);
  }
}

/// M's law (law_lanes) on the live pair entries [k0, k1) (LiveEntries; their
/// histories h[entry[k]]), in order: for an
/// entry in reach (the rows way's test, !(d^2 >= cut^2)) what pair_entry
/// gives, bit for bit, and its spring stored; for one out of reach the spring
/// cleared, as pair_entry does, and a force and torque factor of -0, which
/// leave every sum they join unchanged (x + -0 = x; and x - -0 = x + 0 = x
/// for every sum here, as none is ever -0: they start at +0 or a weight, and
/// a sum of IEEE round-to-nearest is -0 only if both terms are), an overlap of
/// -inf (never the largest). Live entry k's record (fx, fy, t, overlap) goes
/// to cf[2 k + 1] and its partner's, the force negated, to cf[2 k + 2].
/// max_ov becomes the largest of it and the entries' overlap / smaller
/// radius (the rows way's largest, as a maximum of the same quotients).
/// Returns the count in reach.
/// One body for every lane width (lane_kits.hpp), so that the wide loops and
/// the scalar tail run the same operations in the same order (the bits).
template <class M, bool Listed = false>
inline std::size_t dense_chunk(const Particles& p, ContactHistory* h, const LiveEntries& live, std::uint32_t k0,
                               std::uint32_t k1, const M& model, const lanes::DryConstants& kc, ContactEvents& ev,
                               ChunkEntry* const cf, double& max_ov, const std::uint32_t* list = nullptr,
                               std::uint32_t listed = 0) {
  const double reach = model.reach();
  const CohesionLanes co = CohesionLanes::of(model);
  // The buffers through local pointers: a store to `on` (a byte, which may
  // alias anything) would else reload every vector's data pointer.
  const Vec* x = p.position.data();
  const Vec* v = p.velocity.data();
  const double* r = p.radius.data();
  const double* w = p.angular_velocity.data();
  const std::uint32_t* const lk = live.entry;
  const std::uint32_t* const owner = live.owner;
  const std::uint32_t* const partner = live.partner;
  const double* const roots = live.root;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::size_t on = 0;
  // The largest overlap / smaller radius: the largest quotient of the
  // entries in reach (an entry out of reach gives -inf).
  double mo = max_ov;
  // The live entries evaluated: [k0, k1), or (Listed) those of list[0, listed).
  const std::uint32_t count = Listed ? listed : k1 - k0;
  std::uint32_t n = 0;
  // Kit::W entries at a time, the widest kit first (lane_kits.hpp).
  widest_first([&]<class Kit>(Kit) {
    using D = typename Kit::D;
    using Mask = typename Kit::Mask;
    constexpr std::uint32_t W = Kit::W;
    const D reach_w = lanes::splat(reach, D{});
    const D neg0 = lanes::splat(-0.0, D{}), zero = lanes::splat(0.0, D{}), minus_inf = lanes::splat(-kInf, D{});
    D mo_w = minus_inf;
    for (; n + W <= count; n += W) {
      // The entries' live indices (qi(l): list[n + l] or k0 + n + l), rows o
      // and partners j.
      alignas(64) std::uint32_t q[W], o[W], j[W];
      const std::uint32_t kn = k0 + n;
      const auto qi = [&](std::uint32_t l) {  // (default capture: one of q, kn is unused per instance)
        if constexpr (Listed)
          return q[l];
        else
          return kn + l;
      };
      const auto hq = [&](std::uint32_t l) -> ContactHistory& { return h[lk[qi(l)]]; };
      D root;
      if constexpr (Listed) {
        Kit::load_idx(q, list + n);
        for (std::uint32_t l = 0; l < W; ++l) {
          o[l] = owner[q[l]];
          j[l] = partner[q[l]];
        }
        root = Kit::get(roots, q);
      } else {
        Kit::load_idx(o, owner + kn);
        Kit::load_idx(j, partner + kn);
        root = Kit::load(roots + kn);
      }
      D xo, yo, xj, yj, vxo, vyo, vxj, vyj;
      Kit::load_xy(x, o, xo, yo);
      Kit::load_xy(x, j, xj, yj);
      Kit::load_xy(v, o, vxo, vyo);
      Kit::load_xy(v, j, vxj, vyj);
      lanes::DryIn<D> in;
      in.dx = xj - xo;
      in.dy = yj - yo;
      if (!Listed && live.ri != nullptr) {
        in.ri = Kit::load(live.ri + kn);
        in.rj = Kit::load(live.rj + kn);
      } else {
        in.ri = Kit::get(r, o);
        in.rj = Kit::get(r, j);
      }
      in.dvx = vxo - vxj;
      in.dvy = vyo - vyj;
      in.spin = Kit::get(w, o) * in.ri + Kit::get(w, j) * in.rj;
      in.root = root;
      alignas(64) double sh[W];
      for (std::uint32_t l = 0; l < W; ++l) sh[l] = hq(l).shear;
      in.shear = Kit::load(sh);
      const D cut = (in.ri + in.rj) + reach_w;
      Mask hit = Kit::in_reach(in.dx * in.dx + in.dy * in.dy, cut * cut);
      const lanes::DryOut<D> out = law_lanes<Kit>(model, in, hq, hit, kc, co, ev, hit);  // (valid: walls only)
      const D ov = lanes::select(hit, out.overlap, minus_inf);
      Kit::records(cf, qi, lanes::select(hit, out.fx, neg0), lanes::select(hit, out.fy, neg0),
                   lanes::select(hit, out.t, neg0), ov);
      mo_w = Kit::max(mo_w, ov / out.rmin);
      Kit::store(sh, lanes::select(hit, out.shear, zero));
      for (std::uint32_t l = 0; l < W; ++l) hq(l).shear = sh[l];
      on += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(Kit::bits(hit))));
    }
    mo = std::max(mo, Kit::hmax(mo_w));
  });
  max_ov = mo;
  return on;
}


/// The wall entries [k0, k1) of a block (owner[k] their particles, the
/// lists' partner their walls as rows of seg, ForcePass::wall_seg_), as
/// wall_entry has them, bit for bit: for each its record (fx, fy, torque
/// factor, overlap; the torque is R_i times it, as R_i F_t there) at
/// at[k], its loads and its spring; for one out of reach the spring and the
/// loads cleared, the load's point left, and the record of an entry out of
/// reach. max_ov becomes the largest of it and the overlaps / R_i.
template <class M>
inline void wall_chunk(const Particles& p, ContactList& wl, const double* seg, const std::uint32_t* owner,
                       std::uint32_t k0, std::uint32_t k1, const M& model, const lanes::DryConstants& kc,
                       ContactEvents& ev, ChunkEntry* const at, WallLoads& loads, double& max_ov) {
  const Vec* x = p.position.data();
  const Vec* v = p.velocity.data();
  const double* r = p.radius.data();
  const double* w = p.angular_velocity.data();
  const double* sqrt_m = p.sqrt_mass.data();
  const std::uint32_t* const walls = wl.partner.data();
  ContactHistory* const h = wl.history.data();
  const double reach = model.reach();
  const CohesionLanes co = CohesionLanes::of(model);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double mo = max_ov;
  std::uint32_t k = k0;
  widest_first([&]<class Kit>(Kit) {
    using D = typename Kit::D;
    using Mask = typename Kit::Mask;
    constexpr std::uint32_t W = Kit::W;
    const D reach_w = lanes::splat(reach, D{});
    const D neg0 = lanes::splat(-0.0, D{}), zero = lanes::splat(0.0, D{}), one = lanes::splat(1.0, D{});
    const D inf = lanes::splat(kInf, D{}), minus_inf = lanes::splat(-kInf, D{});
    D mo_w = minus_inf;
    for (; k + W <= k1; k += W) {
      alignas(64) std::uint32_t o[W], s[W];
      Kit::load_idx(o, owner + k);
      for (std::uint32_t l = 0; l < W; ++l) s[l] = kWallSegWidth * walls[k + l];
      const auto hq = [&](std::uint32_t l) -> ContactHistory& { return h[k + l]; };
      D px, py, vx, vy;
      Kit::load_xy(x, o, px, py);
      Kit::load_xy(v, o, vx, vy);
      const D ri = Kit::get(r, o);
      // closest_on_segment2: t along the wall, clamped to its ends; past an
      // open end, an infinite distance.
      const D ax = Kit::get(seg + 0, s), ay = Kit::get(seg + 1, s);
      const D abx = Kit::get(seg + 2, s), aby = Kit::get(seg + 3, s);
      const D t = ((px - ax) * abx + (py - ay) * aby) * Kit::get(seg + 4, s);
      const Mask at_a = t <= zero, at_b = lanes::mand(lanes::mnot(at_a), one <= t);
      const Mask past = lanes::mor(lanes::mand(at_a, lanes::mand(zero < Kit::get(seg + 5, s), t < zero)),
                                   lanes::mand(at_b, lanes::mand(zero < Kit::get(seg + 6, s), one < t)));
      const D tc = lanes::select(at_a, zero, lanes::select(at_b, one, t));
      const D cx = ax + tc * abx, cy = ay + tc * aby;
      const D ex = px - cx, ey = py - cy;
      const D d2 = lanes::select(past, inf, ex * ex + ey * ey);
      const D cut = ri + reach_w;
      Mask hit = Kit::in_reach(d2, cut * cut);
      lanes::DryIn<D> in;
      in.dx = cx - px;
      in.dy = cy - py;
      in.ri = ri;
      in.rj = zero;
      in.dvx = vx;  // the wall is at rest
      in.dvy = vy;
      in.spin = Kit::get(w, o) * ri;
      in.root = Kit::get(sqrt_m, o);
      alignas(64) double sh[W];
      for (std::uint32_t l = 0; l < W; ++l) sh[l] = hq(l).shear;
      in.shear = Kit::load(sh);
      const lanes::DryOut<D> out =
          law_lanes<Kit, true>(model, in, hq, hit, kc, co, ev, lanes::mand(d2 < inf, zero < d2));
      const D ov = lanes::select(hit, out.overlap, minus_inf);
      const D fx = lanes::select(hit, out.fx, neg0), fy = lanes::select(hit, out.fy, neg0);
      Kit::rows(at + k, fx, fy, lanes::select(hit, out.t, neg0), ov);
      mo_w = Kit::max(mo_w, ov / ri);
      Kit::store(sh, lanes::select(hit, out.shear, zero));
      alignas(64) double lf[4][W];
      Kit::store(lf[0], fx);
      Kit::store(lf[1], fy);
      Kit::store(lf[2], lanes::select(hit, out.fn, zero));
      Kit::store(lf[3], cx);
      alignas(64) double lcy[W];
      Kit::store(lcy, cy);
      const int on = Kit::bits(hit);
      for (std::uint32_t l = 0; l < W; ++l) {
        hq(l).shear = sh[l];
        if (on >> l & 1) {
          loads.force[k + l] = {lf[0][l], lf[1][l]};
          loads.normal_force[k + l] = lf[2][l];
          loads.point[k + l] = {lf[3][l], lcy[l]};
        } else {
          loads.force[k + l] = {};
          loads.normal_force[k + l] = 0.0;
        }
      }
    }
    mo = std::max(mo, Kit::hmax(mo_w));
  });
  max_ov = mo;
}

/// The screen of the live entries [k0, k1) for dense_chunk<M, true>: the
/// live indices of those in reach (by dense_chunk's test, and those a bond
/// or bridge keeps) written to list in order (list has room for kListPad -
/// 1 more).
/// Returns their count. With cut2 (each entry's cut squared, while the
/// radii are those of the pick) the test reads it, else it computes it as
/// dense_chunk does. Loads, not gathers, and no branch on the geometry, as
/// in the screen way.
template <class M>
inline std::uint32_t screen_live(const Particles& p, const ContactHistory* h, const LiveEntries& live,
                                 std::uint32_t k0, std::uint32_t k1, double reach, const double* cut2,
                                 std::uint32_t* list) {
  const Vec* x = p.position.data();
  const double* r = p.radius.data();
  const std::uint32_t* const lk = live.entry;
  const std::uint32_t* const owner = live.owner;
  const std::uint32_t* const partner = live.partner;
  std::uint32_t n_on = 0;
  std::uint32_t k = k0;
  widest_first([&]<class Kit>(Kit) {
    using D = typename Kit::D;
    constexpr std::uint32_t W = Kit::W;
    const D reach_w = lanes::splat(reach, D{});
    for (; k + W <= k1; k += W) {
      alignas(64) std::uint32_t o[W], j[W];
      Kit::load_idx(o, owner + k);
      Kit::load_idx(j, partner + k);
      D xo, yo, xj, yj;
      Kit::load_xy(x, o, xo, yo);
      Kit::load_xy(x, j, xj, yj);
      const D dx = xj - xo, dy = yj - yo;
      D c2;
      if (cut2 != nullptr) {
        c2 = Kit::load(cut2 + k);
      } else {
        const D cut = (Kit::get(r, o) + Kit::get(r, j)) + reach_w;
        c2 = cut * cut;
      }
      int hit = Kit::bits(Kit::in_reach(dx * dx + dy * dy, c2));
      if constexpr (M::live_flags != 0) {
        for (std::uint32_t l = 0; l < W; ++l) hit |= (h[lk[k + l]].flags & M::live_flags) != 0 ? 1 << l : 0;
      }
      n_on += Kit::append(list + n_on, k, hit);
    }
  });
  return n_on;
}
}  // namespace
}  // namespace force_detail

// The force evaluation, in blocks of ForcePass::block_size() consecutive slots
// (spatially sorted, so a block is a compact region). The pair entries go
// one of two ways (SimulationParams::force_way; automatic: screen_next()):
//   rows   (Screen = false): row by row, an entry out of reach skipped by a
//          branch. Fastest while the lists are small enough for the branch
//          predictor to learn where the rows end and which entries are in
//          reach (up to a few 10^4 entries in a packing that changes little
//          from step to step), and where many entries are in reach (the
//          10^5-disk silo, 39 %). Count: count the entries in reach (for
//          the automatic choice; an increment per entry costs 3 %).
//   screen (Screen = true): in chunks of kChunkRows rows; a first loop over
//          a chunk's entries decides, without a branch on the outcome, which
//          are in reach (clearing the springs and the cross slots of the
//          others) and writes those to a buffer; a second loop evaluates
//          only them. No branch depends on the contacts' geometry, which
//          matters once the predictor cannot learn it and few entries are
//          in reach (the 10^5-disk dense box: 1.3-1.4x the rows way).
// The order of the sums, the same for any number of threads:
//   1. per block: gravity; then the pair entries by ascending k, each added
//      to its owner and, when the partner is in the same block, at once to
//      the partner; the wall entries of a row
//        rows:   right after the row's pair entries,
//        screen: after the pair entries of the row's chunk;
//   2. per particle, the entries of other blocks' rows whose partner it is
//      (stored by their owner's thread), by ascending k.
// The two ways give the same sums in another order for a particle touching a
// wall (the last bits), the same bits for any other. A block is processed by
// one thread and writes only its own particles and its own cross-block
// slots, so the blocks can run in any order or in parallel: the results are
// bit-identical for every thread count. With one block (n <= force_block)
// step 2 is empty and this is the plain serial loop.
// A block's frame (pass_block): its slots, the step and the laws' constants.
// Each way copies it into locals, where the compiler keeps them in registers.
struct ForcePass::BlockFrame {
  std::size_t i0, i1;
  double dt, pair_reach, wall_reach;
  LinearSpringDashpot::Dashpots pdp, wdp;
  std::uint32_t c;  ///< the block's first cross slot
  std::size_t block;  ///< its index
};

template <class M, bool Screen, bool Count>
void ForcePass::pass_block(const M& pm, const M& wm, std::size_t b, bool lanes, const ForceInputs& in, ContactEvents& ev,
                           double& max_ov, std::size_t& in_reach) {
  Particles& p = in.p;
  const std::size_t block = block_size(p.size(), in.params);
  const std::size_t i0 = b * block, i1 = std::min(p.size(), i0 + block);
  if (!in.weights_set) {  // else the kick-drift sweep has set them (same values)
    const Vec g = in.params.gravity;
    for (std::size_t i = i0; i < i1; ++i) {
      p.force[i] = p.mass[i] * g;
      p.torque[i] = 0.0;
    }
  }
  const BlockFrame frame{i0, i1, in.params.dt, pm.reach(), wm.reach(), pm.dry.dashpots(), wm.dry.dashpots(),
                         cross_block_first_[b], b};
  if constexpr (Screen) {
    screen_way<M>(pm, wm, frame, in, ev, max_ov, in_reach);
  } else {
    if constexpr (force_detail::kBatchLaw<M>)
      if (lanes) return lanes_way<M, Count>(pm, wm, frame, in, ev, max_ov, in_reach);
    rows_way<M, Count>(pm, wm, frame, in, ev, max_ov, in_reach);
  }
}

// The arrays a way sums into, as plain pointers held in locals: through the
// vectors (p.force[j], cross_f_[c]) the compiler reloads their data pointers
// after the stores of each entry, which cost the rows way 8-10 % on the
// 1000-disk silo (BM_SiloForces, BM_Step/n:1000).
struct ForcePass::SumArrays {
  Vec* force;
  double* torque;
  const double* radius;
  const std::uint32_t* first;
  const std::uint32_t* partner;
  Vec* cross_f;
  double* cross_t;
};

inline ForcePass::SumArrays ForcePass::sum_arrays(const ForceInputs& in) {
  return {in.p.force.data(), in.p.torque.data(), in.p.radius.data(), in.pairs.first.data(),
          in.pairs.partner.data(), cross_f_.data(), cross_t_.data()};
}

// Row i's wall entries, added to its sums fi, ti (the screen way; the rows
// way has the loop written out, and the lanes way evaluates them in
// wall_chunk).
template <class M>
[[gnu::always_inline]] inline void ForcePass::add_walls(const M& wm, const BlockFrame& frame, const ForceInputs& in,
                                                        ContactEvents& ev, double& max_ov, std::size_t i, Vec& fi,
                                                        double& ti) {
  const ContactList& wl = in.walls;
  for (std::uint32_t k = wl.first[i]; k < wl.first[i + 1]; ++k) {
    const force_detail::WallResult r = force_detail::wall_entry(in.p, in.prepared, in.walls, loads_, i, k, wm,
                                                                frame.wdp, frame.wall_reach, frame.dt, ev, max_ov);
    if (!r.on) continue;
    fi += r.f;
    ti += r.torque;
  }
}

// The rows way: row by row, each entry through pair_entry.
template <class M, bool Count>
void ForcePass::rows_way(const M& pm, const M& wm, const BlockFrame& frame, const ForceInputs& in, ContactEvents& ev,
                      double& max_ov, std::size_t& in_reach) {
  using namespace force_detail;
  Particles& p = in.p;
  ContactList& pairs = in.pairs;
  ContactList& wl = in.walls;
  const std::vector<PreparedSegment>& prepared = in.prepared;
  const std::size_t i0 = frame.i0, i1 = frame.i1;
  const double dt = frame.dt, wall_reach = frame.wall_reach;
  const double pair_reach = frame.pair_reach;
  const LinearSpringDashpot::Dashpots pdp = frame.pdp, wdp = frame.wdp;
  const PairArrays pa(p, pairs);
  std::uint32_t c = frame.c;  // the block's cross slots, in entry order
  const SumArrays a = sum_arrays(in);
  std::size_t on = 0;
  for (std::size_t i = i0; i < i1; ++i) {
    Vec fi = a.force[i];
    double ti = a.torque[i];
    const double ri = a.radius[i];
    for (std::uint32_t k = a.first[i]; k < a.first[i + 1]; ++k) {
      const PairResult r = pair_entry(pa, i, k, pm, pdp, pair_reach, dt, ev, max_ov);
      const std::uint32_t j = a.partner[k];
      const bool other_block = j < i0 || j >= i1;
      if (other_block) {  // the partner's block adds it in step 2
        a.cross_f[c] = r.on ? r.f : Vec{};
        a.cross_t[c] = r.on ? r.t : 0.0;
        ++c;
      }
      if (!r.on) continue;
      if constexpr (Count) ++on;  // costs 3 % on the 1000-disk silo: only where the choice needs it
      fi += r.f;
      ti += ri * r.t;
      if (other_block) continue;
      a.force[j] -= r.f;
      a.torque[j] += a.radius[j] * r.t;
    }
    // The wall entries as add_walls has them, written out: the lambda
    // here cost 3-4 % on the 1000-disk silo.
    for (std::uint32_t k = wl.first[i]; k < wl.first[i + 1]; ++k) {
      const WallResult r = wall_entry(p, prepared, wl, loads_, i, k, wm, wdp, wall_reach, dt, ev, max_ov);
      if (!r.on) continue;
      fi += r.f;
      ti += r.torque;
    }
    a.force[i] = fi;
    a.torque[i] = ti;
  }
  in_reach += on;
}

// The lanes way (a law of lanes.hpp): the block's live entries evaluated
// several at a time in entry order (lane_kits.hpp), those out of reach with
// the spring cleared and a force that changes no sum (dense_chunk), each as
// two records (its force on the owner and on the partner), and its wall
// entries as one record each (wall_chunk); then each particle's sums
// gathered from its records in the order in which the rows way adds them
// (pick_gather), most particles through 2 to 8 fixed slots with no branch
// on their contacts; the same bits. Gathering rather than scattering to the
// partners: BM_SettledSiloForces/lanes:1 1.09x faster; the fixed slots and
// the largest overlap taken in the lanes 1.15x more (docs/performance.md).
template <class M, bool Count>
void ForcePass::lanes_way(const M& pm, const M& wm, const BlockFrame& frame, const ForceInputs& in, ContactEvents& ev,
                      double& max_ov, std::size_t& in_reach) {
  using namespace force_detail;
  Particles& p = in.p;
  ContactList& pairs = in.pairs;
  const std::size_t i0 = frame.i0, i1 = frame.i1;
  const double dt = frame.dt;
  const std::uint32_t c = frame.c;  // the block's first cross slot
  const lanes::DryConstants kc = dry_constants(pm.dry, dt, frame.pdp);
  const SumArrays a = sum_arrays(in);
  std::size_t on = 0;
  // The largest overlap in a local: through the reference (a double, which
  // the force stores may alias) it was loaded and stored at every entry.
  double mo = max_ov;
  // The whole block evaluated, then the sums gathered per particle: each
  // particle's force and torque as the scattered sums had them (the entries
  // of earlier rows whose partner it is, its own row's entries, its walls,
  // then those of later rows, each group by ascending k), with no store to
  // a partner.
  // The block's live entries [k0, k1); the others are out of reach (pick_live).
  const std::uint32_t k0 = live_first_[i0], k1 = live_first_[i1];
  const bool radii_kept = in.radius_changes == live_radius_changes_;
  const LiveEntries live{live_k_.data(),
                         live_owner_.data(),
                         live_partner_.data(),
                         live_root_.data(),
                         radii_kept ? live_ri_.data() : nullptr,
                         radii_kept ? live_rj_.data() : nullptr};
  // The records (ForcePass::records_): live entry q's at 2 q + 1 (its
  // owner's) and 2 q + 2 (its partner's: the force negated); record 0 is an
  // entry out of reach (force and torque factor -0, which change no sum),
  // for the spare fixed slots and the cross slots of entries not live.
  ChunkEntry* const cf = records_.data();
  if (live_screened_) {
    // Few of the live entries in reach (ForcePass::live_screened_): those
    // found first, then only they evaluated. Each entry evaluated in the
    // last pass (or every entry, after a pass that evaluated them all, or a
    // pick) and not now gets the records of an entry out of reach and its
    // spring cleared, as dense_chunk would give it (the others keep theirs:
    // an entry out of reach has no spring, and its records are set so).
    const std::size_t b = frame.block;
    const bool valid = listed_valid_[b] != 0;
    const std::uint32_t* const before = listed_[listed_side_[b]].data() + k0 + kListPad * b;
    const std::uint32_t before_n = listed_count_[b];
    listed_side_[b] ^= 1;
    std::uint32_t* const list = listed_[listed_side_[b]].data() + k0 + kListPad * b;
    const double* const cut2 = radii_kept ? live_cut2_.data() : nullptr;
    const std::uint32_t listed = screen_live<M>(p, pairs.history.data(), live, k0, k1, pm.reach(), cut2, list);
    on += dense_chunk<M, true>(p, pairs.history.data(), live, k0, k1, pm, kc, ev, cf, mo, list, listed);
    ContactHistory* const h = pairs.history.data();
    const std::uint32_t* const lk = live_k_.data();
#if defined(__AVX2__)
    // As two vectors, loaded once (a record built in memory per store
    // stalled each one on its load).
    const __m256d out_owner = _mm256_load_pd(&kOutOfReach.fx);
    const __m256d out_partner = _mm256_load_pd(&kOutOfReachPartner.fx);
    const auto clear = [cf, h, lk, out_owner, out_partner](std::uint32_t q) {
      _mm256_store_pd(&cf[2 * q + 1].fx, out_owner);
      _mm256_store_pd(&cf[2 * q + 2].fx, out_partner);
      h[lk[q]].shear = Tangent{};
    };
#else
    const auto clear = [cf, h, lk](std::uint32_t q) {
      cf[2 * q + 1] = kOutOfReach;
      cf[2 * q + 2] = kOutOfReachPartner;
      h[lk[q]].shear = Tangent{};
    };
#endif
    // The entries of before (or of [k0, k1)) not listed now. Both lists
    // ascend, so a merge finds them; from pass to pass they are mostly the
    // same, so their common runs are skipped eight at a time. (A mark per
    // live entry, stamped for those listed, cost a scatter per entry listed
    // and a random load per entry before.)
    std::uint32_t e = 0;
    const auto clear_unless_listed = [&](std::uint32_t q) {  // q ascending from call to call
      while (e < listed && list[e] < q) ++e;
      if (e < listed && list[e] == q)
        ++e;
      else
        clear(q);
    };
    if (valid) {
      for (std::uint32_t d = 0; d < before_n;) {
        if (d + 8 <= before_n && e + 8 <= listed && std::memcmp(before + d, list + e, 8 * sizeof(std::uint32_t)) == 0) {
          d += 8;
          e += 8;
        } else {
          clear_unless_listed(before[d++]);
        }
      }
    } else {
      for (std::uint32_t q = k0; q < k1; ++q) clear_unless_listed(q);
    }
    listed_count_[b] = listed;
    listed_valid_[b] = 1;
  } else {
    on += dense_chunk(p, pairs.history.data(), live, k0, k1, pm, kc, ev, cf, mo);
    listed_valid_[frame.block] = 0;
  }
  // The block's wall entries, each as one record (wall_chunk).
  if (const std::uint32_t w0 = in.walls.first[i0], w1 = in.walls.first[i1]; w0 < w1) {
    wall_chunk(p, in.walls, wall_seg_.data(), wall_owner_.data(), w0, w1, wm, dry_constants(wm.dry, dt, frame.wdp),
               ev, cf + wall_records_, loads_, mo);
  }
  // The block's cross slots (partner in another block), in slot order. An
  // entry out of reach gives -0 where the other ways store +0: the same
  // sums, as no sum it joins is -0 (dense_chunk).
  for (std::uint32_t s = c, s1 = cross_block_first_[frame.block + 1]; s < s1; ++s) {
    const std::uint32_t q = live_cross_[s];
    const ChunkEntry& ce = cf[q == kNotLive ? 0 : 2 * q + 1];
    a.cross_f[s] = Vec{ce.fx, ce.fy};
    a.cross_t[s] = ce.t;
  }
  // Each particle's force and torque, from its records in the rows way's
  // order (pick_gather): the sums of the scattered code, lane by lane, so the
  // same bits (a record times (1, 1, r_i, 0): times 1 is exact, and
  // r_i t = t r_i; the fourth lane is never read).
  {
    const auto tier = [&]<std::size_t W>(const FixedGather& f) {
      const auto [b0, b1] = rows_within(f.ids, i0, i1);
      gather_fixed<W>(f.ids.data() + b0, static_cast<std::ptrdiff_t>(b1 - b0), f.slots.data() + W * b0, cf, a.force,
                      a.torque, a.radius);
    };
    static_assert(kTiers == 4);
    tier.template operator()<2>(fixed_[0]);
    tier.template operator()<4>(fixed_[1]);
    tier.template operator()<6>(fixed_[2]);
    tier.template operator()<8>(fixed_[3]);
  }
  const auto [rest0, rest1] = rows_within(rest_, i0, i1);
  const std::uint32_t* const sf = slot_first_.data();
  const std::uint32_t* const sl = slot_.data();
  for (std::size_t r = rest0; r < rest1; ++r) {
    const std::size_t i = rest_[r];
    const double ri = a.radius[i];
    Vec fi = a.force[i];
    double ti = a.torque[i];
    for (std::uint32_t s = sf[r]; s < sf[r + 1]; ++s) {
      fi += Vec{cf[sl[s]].fx, cf[sl[s]].fy};
      ti += ri * cf[sl[s]].t;
    }
    a.force[i] = fi;
    a.torque[i] = ti;
  }
  max_ov = mo;
  if constexpr (Count) in_reach += on;
}

// The screen way: per chunk of rows, the entries in reach found without a
// branch on the geometry, then only they evaluated. One function, 177 lines:
// the screen's buffers, counters and cursors stay in registers across its
// AVX2 and scalar parts, which a split would pass through memory.
template <class M>
void ForcePass::screen_way(const M& pm, const M& wm, const BlockFrame& frame, const ForceInputs& in, ContactEvents& ev,
                      double& max_ov, std::size_t& in_reach) {
  using namespace force_detail;
  Particles& p = in.p;
  ContactList& pairs = in.pairs;
  ContactList& wl = in.walls;
  const std::size_t i0 = frame.i0, i1 = frame.i1;
  const double dt = frame.dt;
  const double pair_reach = frame.pair_reach;
  const LinearSpringDashpot::Dashpots pdp = frame.pdp;
  const PairArrays pa(p, pairs);
  std::uint32_t c = frame.c;  // the block's cross slots, in entry order
  // Screen buffers, one per thread, grown to the largest chunk seen: the
  // entries in reach, the owner of each entry of the chunk, and the entries
  // with a partner in another block with their cross slots (rare: a side
  // list, walked beside the entries in reach, both by ascending entry). The
  // AVX2 screen stores four lanes at a time, and each row writes eight
  // owners, so the buffers have room for more. One packed store per four
  // entries, not three (owner and slot beside each entry), keeps the
  // screen's pointers in registers: BM_ContactLoopWays/n:10000/screen:1 went
  // from 0.94x to 1.05x 6e7904e's speed (docs/performance.md).
  static thread_local std::vector<std::uint32_t> on_k, owner_of, cross_k, cross_slot;
  for (std::size_t r0 = i0; r0 < i1; r0 += kChunkRows) {
    const std::size_t r1 = std::min(i1, r0 + kChunkRows);
    const std::uint32_t k0 = pairs.first[r0], k1 = pairs.first[r1];
    const std::size_t m = k1 - k0;
    if (on_k.size() < m + 8) {
      on_k.resize(m + 8);
      owner_of.resize(m + 8);
      cross_k.resize(m + 1);
      cross_slot.resize(m + 1);
    }
    // Local pointers: the stores below cannot then be taken to move them.
    std::uint32_t* const own_of = owner_of.data();
    std::uint32_t* const ok = on_k.data();
    std::uint32_t* const xk = cross_k.data();
    std::uint32_t* const xs = cross_slot.data();
    std::size_t n_x = 0;
    // The owner of each entry without a branch on the row lengths: each row,
    // in order, writes its slot over the eight entries from its first (a
    // shorter row's excess is then written over by the rows after it); a row
    // of more than eight writes the rest one by one.
    for (std::size_t i = r0; i < r1; ++i) {
      const std::uint32_t f = pairs.first[i] - k0, len = pairs.first[i + 1] - pairs.first[i];
      const auto owner = static_cast<std::uint32_t>(i);
#if defined(__AVX2__)
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(own_of + f), _mm256_set1_epi32(static_cast<int>(owner)));
#else
      for (std::uint32_t e = 0; e < 8; ++e) own_of[f + e] = owner;
#endif
      if (len > 8) [[unlikely]]
        for (std::uint32_t e = f + 8; e < f + len; ++e) own_of[e] = owner;
    }
    std::size_t n_on = 0;
    std::uint32_t k = k0;
#if defined(__AVX2__)
    // Four entries at a time, by the same IEEE operations as the scalar
    // screen below (no FMA; + and x commute exactly), so the same entries
    // are found in reach. The rare lanes (a spring to clear, a partner in
    // another block) are handled one by one, in entry order. Loads, not
    // gathers: AVX2's gathers made the screen 1.5-2x slower on this core.
    {
      const Vec* pos = p.position.data();
      const double* rad = p.radius.data();
      const __m256d reach4 = _mm256_set1_pd(pair_reach);
      const __m128i first4 = _mm_set1_epi32(static_cast<int>(i0));
      const __m128i sign4 = _mm_set1_epi32(static_cast<int>(0x80000000u));
      const __m128i width4 = _mm_xor_si128(_mm_set1_epi32(static_cast<int>(i1 - i0)), sign4);
      static_assert(std::is_same_v<Tangent, double>, "the 2D screen reads a scalar spring");
      for (; k + 4 <= k1; k += 4) {
        const __m128i own = _mm_loadu_si128(reinterpret_cast<const __m128i*>(own_of + (k - k0)));
        alignas(16) std::uint32_t o[4], j[4];
        _mm_store_si128(reinterpret_cast<__m128i*>(o), own);
        const __m128i j4 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(pairs.partner.data() + k));
        _mm_store_si128(reinterpret_cast<__m128i*>(j), j4);
        __m256d xj, yj, xo, yo;
        load_xy4(pos, j, xj, yj);
        load_xy4(pos, o, xo, yo);
        const __m256d dx = _mm256_sub_pd(xj, xo), dy = _mm256_sub_pd(yj, yo);
        const __m256d d2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
        const __m256d cut = _mm256_add_pd(_mm256_add_pd(_mm256_setr_pd(rad[o[0]], rad[o[1]], rad[o[2]], rad[o[3]]),
                                                        _mm256_setr_pd(rad[j[0]], rad[j[1]], rad[j[2]], rad[j[3]])),
                                          reach4);
        int hit = _mm256_movemask_pd(_mm256_cmp_pd(d2, _mm256_mul_pd(cut, cut), _CMP_LT_OQ));
        const ContactHistory* h = pairs.history.data() + k;
        if constexpr (M::live_flags != 0) {
          const __m128i flags = _mm_setr_epi32(static_cast<int>(h[0].flags), static_cast<int>(h[1].flags),
                                               static_cast<int>(h[2].flags), static_cast<int>(h[3].flags));
          const __m128i dead = _mm_cmpeq_epi32(_mm_and_si128(flags, _mm_set1_epi32(static_cast<int>(M::live_flags))),
                                               _mm_setzero_si128());
          hit |= ~_mm_movemask_ps(_mm_castsi128_ps(dead)) & 0xf;
        }
        const int sprung = _mm256_movemask_pd(_mm256_cmp_pd(
            _mm256_setr_pd(h[0].shear, h[1].shear, h[2].shear, h[3].shear), _mm256_setzero_pd(), _CMP_NEQ_UQ));
        if (const int opened = ~hit & sprung; opened != 0) [[unlikely]]
          for (std::uint32_t l = 0; l < 4; ++l)
            if (opened >> l & 1) pairs.history[k + l].shear = Tangent{};
        // Partners outside [i0, i1): j - i0 >= i1 - i0 unsigned, by a signed
        // compare with the sign bits flipped.
        const __m128i off = _mm_xor_si128(_mm_sub_epi32(j4, first4), sign4);
        const int other = ~_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpgt_epi32(width4, off))) & 0xf;
        if (other != 0) [[unlikely]]
          for (std::uint32_t l = 0; l < 4; ++l)
            if (other >> l & 1) {  // zero unless evaluated below
              cross_f_[c] = {};
              cross_t_[c] = 0.0;
              xk[n_x] = k + l;
              xs[n_x++] = c++;
            }
        // The lanes in reach, packed to the front and stored.
        n_on += append_hits(ok + n_on, k, hit);
      }
    }
#endif
    for (; k < k1; ++k) {
      const std::uint32_t owner = own_of[k - k0];
      const std::uint32_t j = pairs.partner[k];
      ContactHistory& h = pairs.history[k];
      const Vec dx = p.position[j] - p.position[owner];
      const double cut = p.radius[owner] + p.radius[j] + pair_reach;  // as pair_entry has it
      bool hit = norm2(dx) < cut * cut;
      hit = hit || (h.flags & M::live_flags) != 0;  // folds away for live_flags = 0
      if (!hit & (h.shear != Tangent{})) [[unlikely]]
        h.shear = Tangent{};  // a contact just opened (most entries out of reach are clear already)
      if (j < i0 || j >= i1) [[unlikely]] {  // zero unless evaluated below
        cross_f_[c] = {};
        cross_t_[c] = 0.0;
        xk[n_x] = k;
        xs[n_x++] = c++;
      }
      ok[n_on] = k;
      n_on += hit ? 1 : 0;
    }
    in_reach += n_on;
    xk[n_x] = k1;  // a sentinel past the chunk's entries: the walk below stops there
    std::size_t x = 0;
    for (std::size_t e = 0; e < n_on; ++e) {
      const std::uint32_t sk = ok[e];
      const std::size_t i = own_of[sk - k0];
      // In reach by the same test as the screen's: r.on is true.
      const PairResult r = pair_entry(pa, i, sk, pm, pdp, pair_reach, dt, ev, max_ov);
      p.force[i] += r.f;
      p.torque[i] += p.radius[i] * r.t;
      const std::uint32_t j = pairs.partner[sk];
      if (j < i0 || j >= i1) [[unlikely]] {  // the partner's block adds it in step 2
        while (xk[x] < sk) ++x;               // its slot: the side list is in entry order too
        cross_f_[xs[x]] = r.f;
        cross_t_[xs[x]] = r.t;
        continue;
      }
      p.force[j] -= r.f;
      p.torque[j] += p.radius[j] * r.t;
    }
    if (wl.first[r0] == wl.first[r1]) continue;  // no wall entries in the chunk (most chunks)
    for (std::size_t i = r0; i < r1; ++i) {
      if (wl.first[i] == wl.first[i + 1]) continue;
      Vec fi = p.force[i];
      double ti = p.torque[i];
      add_walls(wm, frame, in, ev, max_ov, i, fi, ti);
      p.force[i] = fi;
      p.torque[i] = ti;
    }
  }
}

template <class M>
ContactEvents ForcePass::run(const ModelSet<M>& models, const ForceInputs& in) {
  using namespace force_detail;
  Particles& p = in.p;
  const ContactList& pairs = in.pairs;
  const SimulationParams& params = in.params;
  const std::size_t n = p.size();
  const std::size_t block = block_size(n, params);
  const std::size_t blocks = (n + block - 1) / block;  // the cross index comes with every list build
  double max_ov = 0.0;
  ContactEvents ev;
  std::size_t in_reach = 0;
  const bool screen = screen_next(params, pairs.size());
  // A law with lanes counts its entries in reach on every pass (lanes_next()).
  const bool count = counts_in_reach(params, pairs.size()) || kBatchLaw<M>;
  bool lanes = false;
  if constexpr (kBatchLaw<M>) {
    lanes = !screen && batch_way(models.particle) && batch_way(models.wall) && lanes_next(params, pairs.size());
    if (lanes && pair_root_.size() != pairs.size()) refresh_pair_roots(p, pairs);
    // A pick that lasted kLiveLong passes ends, for a smaller margin (pick_live).
    if (lanes && live_passes_ >= kLiveLong && live_skin_ > kLiveLeast * params.skin) live_stale_ = true;
    // The entries left out are out of the reach they were picked for: a law
    // of another reach (the wet law once wetting starts) picks them anew.
    if (lanes && models.particle.reach() != live_reach_) live_stale_ = true;
    if (lanes && live_stale_) {
      pick_live(p, in.pairs, in.walls, in.built_at, models.particle.reach(), in.grown, params.skin, block,
                in.radius_changes);
      // The walls are prepared with the lists (a change comes with
      // lists_changed, so with a new pick).
      fill_wall_segments(in.prepared);
    }
    if (lanes) ++live_passes_;
    // Screen the live entries first when fewer than kScreenLive of them
    // were in reach in the last lanes pass (the same bits either way).
    live_screened_ = lanes && static_cast<double>(lanes_in_reach_) < kScreenLive * static_cast<double>(live_k_.size());
  }
  const auto run_block = [&](const M& pm, const M& wm, std::size_t b, ContactEvents& e, double& mo, std::size_t& on) {
    if (screen)
      pass_block<M, true, true>(pm, wm, b, false, in, e, mo, on);
    else if (count)
      pass_block<M, false, true>(pm, wm, b, lanes, in, e, mo, on);
    else
      pass_block<M, false, false>(pm, wm, b, false, in, e, mo, on);
  };
  if (params.threads <= 1 || blocks <= 1) {
    // Local copies: the compiler then knows the stores leave them alone and
    // hoists their derived constants out of the loop.
    const M pm = models.particle;
    const M wm = models.wall;
    // Step 2 for a particle as soon as every entry it receives is there: when
    // all cross entries join neighbouring blocks, those of block b - 1 are
    // complete after block b, and its particles are still in the cache.
    std::size_t r = 0;
    const auto cross_below = [&](std::size_t end) {
      for (; r < cross_receivers_.size() && cross_receivers_[r] < end; ++r) add_cross(p, cross_receivers_[r]);
    };
    for (std::size_t b = 0; b < blocks; ++b) {
      run_block(pm, wm, b, ev, max_ov, in_reach);
      if (cross_adjacent_ && b > 0) cross_below(b * block);
    }
    cross_below(n);
  } else {
    run_threads(models, p, params.threads, blocks, block, run_block, ev, max_ov, in_reach);
  }
  max_overlap_ = max_ov;
  pairs_in_reach_ = screen || counts_in_reach(params, pairs.size()) ? in_reach : 0;
  lanes_in_reach_ = in_reach;
  return ev;
}

// The blocks of a pass on several threads; the same sums as the serial loop.
template <class M, class RunBlock>
void ForcePass::run_threads(const ModelSet<M>& models, Particles& p, int threads, std::size_t blocks,
                            std::size_t block, RunBlock&& run_block, ContactEvents& ev, double& max_ov,
                            std::size_t& in_reach) {
  using namespace force_detail;
  const std::size_t n = p.size();
  const auto nb = static_cast<std::ptrdiff_t>(blocks);
  const auto sn = static_cast<std::ptrdiff_t>(cross_receivers_.size());
  BlockEnds ends(blocks);
  bool two = false;
#pragma omp parallel num_threads(threads) reduction(max : max_ov) reduction(+ : in_reach)
  {
    // One copy of the model per thread: a law may keep a mutable cache (the
    // capillary laws' law-per-radii), which threads must not share.
    const M pm = models.particle;
    const M wm = models.wall;
    ContactEvents local;
    if (team_size() == 2) {
      // From both ends: each thread keeps about the same particles from pass
      // to pass, and the sweeps (for_ranges) give it the same ones, so
      // they stay in its core's caches (with schedule(dynamic, 1) the
      // blocks alternate between the threads, and the sweeps find half
      // their data in the other core's cache). The 10^5-disk silo on two
      // threads (BM_BigSiloThreads): 1.80x one thread against 1.70x, the
      // medians of 16 and 13 runs; faster in 10 of 13 alternating pairs.
      // Step 2 likewise: each thread the receivers among its particles.
      const bool front = thread_num() == 0;
      for (std::size_t b = 0; ends.take(front, b);) run_block(pm, wm, b, local, max_ov, in_reach);
      if (front) two = true;
#pragma omp barrier
      const auto mid = std::partition_point(cross_receivers_.begin(), cross_receivers_.end(),
                                            [m = std::min(n, ends.meet() * block)](std::uint32_t j) { return j < m; });
      for (auto it = front ? cross_receivers_.begin() : mid; it != (front ? mid : cross_receivers_.end()); ++it)
        add_cross(p, *it);
    } else {
#pragma omp for schedule(dynamic, 1)
      for (std::ptrdiff_t b = 0; b < nb; ++b) run_block(pm, wm, static_cast<std::size_t>(b), local, max_ov, in_reach);
#pragma omp for schedule(static)
      for (std::ptrdiff_t e = 0; e < sn; ++e) add_cross(p, cross_receivers_[static_cast<std::size_t>(e)]);
    }
#pragma omp critical(wetsilo_events)
    ev += local;  // integer counts: the order does not matter
  }
  split_block_ = two ? ends.meet() : 0;
}

}  // namespace wetsilo
