#include "wetsilo/sim/simulation.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "wetsilo/core/constants.hpp"
#include "wetsilo/neighbor/compressed_rows.hpp"
#include "wetsilo/sim/lanes.hpp"

#ifdef WETSILO_HAVE_OPENMP
#include <omp.h>
#endif
#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace wetsilo {
namespace {
constexpr double kInvSqrt2 = 0.70710678118654752440;

// This thread's number and the team's size (0 and 1 without OpenMP).
int thread_num() {
#ifdef WETSILO_HAVE_OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}
int team_size() {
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
}  // namespace

double contact_period(double mass_eff, double stiffness) { return kPi * std::sqrt(mass_eff / stiffness); }

double stable_time_step(double min_mass, double inertia_factor, const LinearSpringDashpot& pp,
                        const LinearSpringDashpot& pw) {
  // Normal mode of a pair: omega^2 = k_n / m_eff, m_eff = m/2.
  // Tangential mode with rolling: a point on the rim of a disk responds with
  // effective mass m / (1 + m R^2 / I) = m inertia_factor / (1 + inertia_factor).
  const double m_pair = 0.5 * min_mass;
  const double tang = inertia_factor / (1.0 + inertia_factor);
  const double w2 = std::max({pp.normal_stiffness / m_pair, pp.tangential_stiffness / (m_pair * tang),
                              pw.normal_stiffness / min_mass, pw.tangential_stiffness / (min_mass * tang)});
  // Velocity Verlet is stable for dt < 2/omega; halve it for a particle with
  // several contacts at once.
  return 0.5 * 2.0 / std::sqrt(w2);
}

Simulation::Simulation(SimulationParams params, AnyModelSet models) : params_(params), models_(std::move(models)) {
  if (params_.force_block < 1) throw std::invalid_argument("Simulation: force_block must be at least 1");
  if (params_.max_force_blocks < 0)
    throw std::invalid_argument("Simulation: max_force_blocks must be 0 (no limit) or positive");
  std::visit(
      [&](const auto& m) {
        using M = std::decay_t<decltype(m.particle)>;
        if constexpr (M::migrates_liquid) {
          migrating_ = true;
          liquid_per_particle_ = m.particle.cohesion.migration.liquid_per_particle;
        }
      },
      models_);
}

ParticleId Simulation::add_particle(Vec position, double radius, double mass, double inertia_factor) {
  const ParticleId id = next_id_++;
  p_.add(id, position, radius, mass, inertia_factor * mass * radius * radius);
  if (migrating_) {
    p_.liquid.back() = liquid_per_particle_;
    liquid_added_ += liquid_per_particle_;
  }
  built_at_.push_back(position);
  dirty_ = true;
  return id;
}

void Simulation::set_radius(std::size_t slot, double radius) {
  if (!(radius > 0.0) || !std::isfinite(radius))
    throw std::invalid_argument("Simulation::set_radius: the radius must be positive and finite");
  step_grown_ = std::max(step_grown_, radius - p_.radius.at(slot));
  p_.radius[slot] = radius;
}

std::size_t Simulation::add_wall(Segment s) {
  walls_.push_back(std::move(s));
  dirty_ = true;
  return walls_.size() - 1;
}

void Simulation::set_wall_active(std::size_t wall, bool active) {
  if (migrating_ && !active && walls_.at(wall).active && wall_list_.first.size() == p_.size() + 1)
    for (std::size_t i = 0; i < p_.size(); ++i)
      for (std::uint32_t k = wall_list_.first[i]; k < wall_list_.first[i + 1]; ++k) {
        ContactHistory& h = wall_list_.history[k];
        if (wall_list_.partner[k] != wall || !h.has(ContactHistory::kBridge)) continue;
        p_.liquid[i] += h.liquid_volume;  // the wall's bridge ruptures: all back to the particle
        h.liquid_volume = 0.0;
        h.clear(ContactHistory::kBridge);
        ++events_.bridges_ruptured;
      }
  walls_.at(wall).active = active;
  dirty_ = true;
}

void Simulation::start_wetting() {
  wet_ = true;
  std::visit(
      [&](auto& m) {
        m.particle.cohesion.active = true;
        m.wall.cohesion.active = m.wet_walls;
      },
      models_);
  if (!std::holds_alternative<ModelSet<BondModel>>(models_)) return;
  // Bond every pair in contact now (paper 2.1); walls too when asked.
  const auto bond = [](ContactHistory& h) {
    h.clear(ContactHistory::kBondBroken);
    h.set(ContactHistory::kBonded);
  };
  for (std::size_t i = 0; i < p_.size(); ++i)
    for (std::uint32_t k = pairs_.first[i]; k < pairs_.first[i + 1]; ++k) {
      const std::uint32_t j = pairs_.partner[k];
      if (norm(p_.position[j] - p_.position[i]) <= p_.radius[i] + p_.radius[j]) bond(pairs_.history[k]);
    }
  if (std::get<ModelSet<BondModel>>(models_).wet_walls)
    for (std::size_t i = 0; i < p_.size(); ++i)
      for (std::uint32_t k = wall_list_.first[i]; k < wall_list_.first[i + 1]; ++k)
        if (closest_on_segment(walls_[wall_list_.partner[k]], p_.position[i]).distance <= p_.radius[i])
          bond(wall_list_.history[k]);
}

void Simulation::rebuild() {
  search_.set_threads(params_.threads);
  search_.archive(p_, pairs_, wall_list_);
  double rmax = 0.0;
  for (double r : p_.radius) rmax = std::max(rmax, r);
  double pair_reach = 0.0, wall_reach = 0.0;
  std::visit(
      [&](const auto& m) {
        pair_reach = m.particle.reach();
        wall_reach = m.wall.reach();
      },
      models_);
  if (params_.sort_every > 0 && builds_ % static_cast<std::uint64_t>(params_.sort_every) == 0 && !p_.empty()) {
    const auto order = search_.spatial_order(p_, 2.0 * rmax + pair_reach + params_.skin);
    p_.permute(order, particle_threads(p_.size()));
  }
  search_.build(p_, walls_, {params_.skin, pair_reach, wall_reach}, pairs_, wall_list_);
  walls_prepared_.resize(walls_.size());
  for (std::size_t w = 0; w < walls_.size(); ++w) walls_prepared_[w] = prepare(walls_[w]);
  built_at_ = p_.position;
  grown_ = 0.0;
  pair_root_.clear();
  ++builds_;
  dirty_ = false;
  build_cross_index();
}

void Simulation::set_threads(int threads) {
  if (threads < 1) throw std::invalid_argument("Simulation: threads must be at least 1, got " + std::to_string(threads));
  params_.threads = threads;
}

void Simulation::initialize() {
  rebuild();
  compute_forces();
}

void Simulation::check_health() const {
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const Vec& x = p_.position[i];
    const Vec& v = p_.velocity[i];
    if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(v.x) || !std::isfinite(v.y)) {
      std::ostringstream os;
      os << "simulation blew up at t = " << time_ << " s (step " << steps_ << "): particle " << p_.id[i]
         << " has a non-finite position or velocity; reduce time.dt or check the stiffness and damping";
      throw SimulationError(os.str());
    }
  }
}

namespace {

// The half kick and drift of particles [a, b); returns 1 when one of them has
// moved more than half the skin since the last build (or went NaN). With
// Close, the closing half kick of the last step comes first, in the same
// sweep (two additions, as apart: the same bits). Plain arrays that do not
// alias: the compiler vectorises these loops.
//
// Having read a particle's force and torque, the sweep sets them to the
// start of the next force pass's sums (its weight, no torque) while their
// lines are in the cache, and the force pass does not sweep them again: at
// 10^6 disks that pass read them back from memory (see force_block).
template <bool Close>
int kick_drift(std::size_t a, std::size_t b, double half, double dt, double skin_half2, Vec g, Vec* __restrict v,
               double* __restrict w, Vec* __restrict x, Vec* __restrict f, double* __restrict t,
               const double* __restrict m, const double* __restrict inv_m, const double* __restrict inv_i,
               const Vec* __restrict x0) {
  int need = 0;
  for (std::size_t i = a; i < b; ++i) {
    const Vec dv = (half * inv_m[i]) * f[i];
    const double dw = half * inv_i[i] * t[i];
    f[i] = m[i] * g;
    t[i] = 0.0;
    if constexpr (Close) {
      v[i] += dv;
      w[i] += dw;
    }
    v[i] += dv;
    w[i] += dw;
    x[i] += dt * v[i];
    need |= !(norm2(x[i] - x0[i]) <= skin_half2) ? 1 : 0;
  }
  return need;
}

void kick(std::size_t a, std::size_t b, double half, Vec* __restrict v, double* __restrict w,
          const Vec* __restrict f, const double* __restrict t, const double* __restrict inv_m,
          const double* __restrict inv_i) {
  for (std::size_t i = a; i < b; ++i) {
    v[i] += (half * inv_m[i]) * f[i];
    w[i] += half * inv_i[i] * t[i];
  }
}

}  // namespace

// fn(a, b) over [0, n) in one contiguous range per thread; the results are
// or-ed into `flag`.
template <class Fn>
void Simulation::for_ranges(std::size_t n, Fn&& fn, int& flag) const {
  if (particle_threads(n) <= 1) {
    flag |= fn(std::size_t{0}, n);
    return;
  }
  int any = 0;
#pragma omp parallel num_threads(params_.threads) reduction(| : any)
  {
    const auto t = static_cast<std::size_t>(thread_num());
    const auto nt = static_cast<std::size_t>(team_size());
    if (nt == 2 && split_block_ > 0) {  // each thread the particles it took in the force pass
      const std::size_t m = block_start(split_block_);
      any |= t == 0 ? fn(std::size_t{0}, m) : fn(m, n);
    } else {
      any |= fn(n * t / nt, n * (t + 1) / nt);
    }
  }
  flag |= any;
}

std::size_t Simulation::force_block_size() const {
  const auto block = static_cast<std::size_t>(params_.force_block);
  if (params_.max_force_blocks == 0) return block;
  const auto most = static_cast<std::size_t>(params_.max_force_blocks);
  return std::max(block, (p_.size() + most - 1) / most);
}

void Simulation::step() { advance(1, {}); }

void Simulation::advance(std::uint64_t count, const std::function<void()>& after_step) {
  const double dt = params_.dt;
  const double half = 0.5 * dt;
  const auto closing_kick = [&] {
    int unused = 0;
    for_ranges(p_.size(), [&](std::size_t a, std::size_t b) {
      kick(a, b, half, p_.velocity.data(), p_.angular_velocity.data(), p_.force.data(), p_.torque.data(),
           p_.inv_mass.data(), p_.inv_inertia.data());
      return 0;
    }, unused);
  };
  // True while the closing half kick of the last step is still to be given:
  // it goes with the next opening kick, or at the end.
  bool pending = false;
  for (std::uint64_t s = 0; s < count; ++s) {
    // Per-particle updates: independent, so threads change nothing in the
    // result. Each thread takes one contiguous range (the serial loop stays
    // outside OpenMP: an inactive parallel region still costs a library call).
    const std::size_t n = p_.size();
    // Each particle may move (half the skin) - (the radius growth since the
    // build) before a pair or wall out of the lists could touch.
    grown_ += step_grown_;
    step_grown_ = 0.0;
    const double room = 0.5 * params_.skin - grown_;
    const double skin_half2 = room * room;  // = 0.25 skin^2 without growth, bit for bit
    int need = dirty_ || room <= 0.0 ? 1 : 0;
    for_ranges(n, [&](std::size_t a, std::size_t b) {
      return (pending ? kick_drift<true> : kick_drift<false>)(
          a, b, half, dt, skin_half2, params_.gravity, p_.velocity.data(), p_.angular_velocity.data(),
          p_.position.data(), p_.force.data(), p_.torque.data(), p_.mass.data(), p_.inv_mass.data(),
          p_.inv_inertia.data(), built_at_.data());
    }, need);
    pending = false;
    if (need) {
      check_health();
      rebuild();  // the spatial sort moves the weights with their particles
    }
    compute_forces(true);  // the sweep has set the forces to the weights
    pending = true;
    time_ += dt;
    ++steps_;
    if (max_overlap_ > params_.max_overlap_fraction) {
      closing_kick();
      std::ostringstream os;
      os << "simulation stopped at t = " << time_ << " s (step " << steps_ << "): an overlap reached "
         << max_overlap_ << " of a particle radius (limit safety.max_overlap_fraction = "
         << params_.max_overlap_fraction << "); the contact is too soft for the load or the time step too large";
      throw SimulationError(os.str());
    }
    if (after_step && s + 1 < count) {
      try {
        after_step();
      } catch (...) {
        closing_kick();  // the state stays complete
        throw;
      }
    }
  }
  if (pending) closing_kick();
  if (after_step && count > 0) after_step();
}

void Simulation::compute_forces(bool weights_set) {
  std::visit([&](const auto& m) { compute_forces_with(m, weights_set); }, models_);
}

void Simulation::evaluate_forces() {
  if (dirty_) rebuild();
  compute_forces();
}

namespace {

/// The force of one pair entry (on the owner i; -f on the partner) and the
/// torque factor t (torque on i is R_i t, on j R_j t). on = false: out of
/// reach, nothing acts. The same code serves the serial and threaded loops.
constexpr std::uint32_t kSameBlock = ~std::uint32_t{0};
constexpr std::size_t kChunkRows = 64;

#if defined(__AVX2__)
// kPack4[mask]: the 32-bit lanes whose bit is set in mask, moved to the
// front in order (the others follow, unused): a shuffle control per mask.
struct Pack4Table {
  alignas(16) std::int32_t lanes[16][4];
  constexpr Pack4Table() : lanes{} {
    for (int mask = 0; mask < 16; ++mask) {
      int n = 0;
      for (int l = 0; l < 4; ++l)
        if (mask >> l & 1) lanes[mask][n++] = l;
      for (int l = n; l < 4; ++l) lanes[mask][l] = 0;
    }
  }
};
constexpr Pack4Table kPack4Table{};
constexpr const std::int32_t (&kPack4)[16][4] = kPack4Table.lanes;
inline __m128i pack4(__m128i v, __m128i perm) {
  return _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(v), perm));
}
#endif

struct PairResult {
  Vec f;
  double t;
  double fn;  ///< normal force (N, + repulsive)
  bool on;
};

template <class M>
[[gnu::always_inline]] inline PairResult pair_entry(const Particles& p, ContactList& pairs, std::size_t i,
                                                    std::uint32_t k, const M& pm,
                                                    const LinearSpringDashpot::Dashpots& dp, double pair_reach,
                                                    double dt, ContactEvents& ev, double& max_ov) {
  const Vec xi = p.position[i];
  const double ri = p.radius[i];
  const std::uint32_t j = pairs.partner[k];
  ContactHistory& h = pairs.history[k];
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
                                                    ContactList& wl, std::size_t i, std::uint32_t k, const M& wm,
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
    wl.normal_force[k] = 0.0;
    wl.force[k] = {};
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
  wl.force[k] = f;
  wl.normal_force[k] = cf.normal;
  wl.point[k] = c.point;
  if (-geo.gap > max_ov * ri) max_ov = -geo.gap / ri;
  return {f, ri * cf.tangential, true};
}

/// Models whose pair law the force pass evaluates four entries at a time (lanes.hpp).
template <class M>
constexpr bool kBatchLaw =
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

/// One chunk of rows' pair entries, evaluated (dense_chunk), by entry - first.
struct DenseChunk {
  std::vector<double> fx, fy, t, overlap, rmin;
  std::vector<std::uint32_t> owner;
  std::vector<std::uint8_t> on;
  void reserve(std::size_t n) {
    if (fx.size() >= n) return;
    for (auto* v : {&fx, &fy, &t, &overlap, &rmin}) v->resize(n);
    owner.resize(n);
    on.resize(n);
  }
};

/// What a law of lanes.hpp changed in one entry's state this step: a bond
/// broken, a bridge formed or ruptured; its flags and the counts follow.
void record_events(ContactHistory& h, bool broke, bool formed, bool ruptured, ContactEvents& ev) {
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

/// The dry law of every pair entry of rows [r0, r1), in entry order: for an
/// entry in reach (the rows way's test, !(d^2 >= cut^2)) what pair_entry
/// gives, bit for bit, and its spring stored; for one out of reach the spring
/// cleared, as pair_entry does, and a force and torque factor of -0, which
/// leave every sum they join unchanged (x + -0 = x; and x - -0 = x + 0 = x
/// for every sum here, as none is ever -0: they start at +0 or a weight, and
/// a sum of IEEE round-to-nearest is -0 only if both terms are), an overlap of
/// -inf (never the largest). Returns the count in reach.
template <class M>
std::size_t dense_chunk(const Particles& p, ContactList& pairs, const double* roots, std::size_t r0, std::size_t r1,
                        const M& model, const lanes::DryConstants& kc, ContactEvents& ev, DenseChunk& ch) {
  constexpr bool kBond = std::is_same_v<M, BondModel>;
  constexpr bool kBridge = std::is_same_v<M, LinearBridgeModel>;
  const double reach = model.reach();
  lanes::BondStrengths strengths{0.0, 0.0};
  if constexpr (kBond) strengths = {model.cohesion.normal_strength, model.cohesion.shear_strength};
  lanes::BridgeLaw bridge_law{0.0, 1.0, 0.0, false};
  if constexpr (kBridge)
    bridge_law = {model.cohesion.max_force, model.cohesion.rupture_distance, model.cohesion.rupture_fraction,
                  model.cohesion.active};
  const std::uint32_t k0 = pairs.first[r0], k1 = pairs.first[r1];
  ch.reserve(k1 - k0 + 8);
  for (std::size_t i = r0; i < r1; ++i)
    for (std::uint32_t k = pairs.first[i]; k < pairs.first[i + 1]; ++k) ch.owner[k - k0] = static_cast<std::uint32_t>(i);
  const Vec* x = p.position.data();
  const Vec* v = p.velocity.data();
  const double* r = p.radius.data();
  const double* w = p.angular_velocity.data();
  ContactHistory* h = pairs.history.data();
  const std::uint32_t* partner = pairs.partner.data();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::size_t on = 0;
  std::uint32_t k = k0;
#if defined(__AVX2__)
  {
    using lanes::Lanes4;
    // The flag of each of four entries as a lane mask.
    [[maybe_unused]] const auto flag4 = [h](std::uint32_t k4, std::uint32_t flag) {
      const __m128i f4 = _mm_setr_epi32(static_cast<int>(h[k4].flags), static_cast<int>(h[k4 + 1].flags),
                                        static_cast<int>(h[k4 + 2].flags), static_cast<int>(h[k4 + 3].flags));
      const __m128i b4 = _mm_cmpeq_epi32(_mm_and_si128(f4, _mm_set1_epi32(static_cast<int>(flag))),
                                         _mm_set1_epi32(static_cast<int>(flag)));
      return lanes::Mask4{_mm256_castsi256_pd(_mm256_cvtepi32_epi64(b4))};
    };
    // x and y of four Vecs, from their (x, y) pairs.
    const auto load_xy = [](const Vec* a, const std::uint32_t (&q)[4], Lanes4& x4, Lanes4& y4) {
      const __m256d t02 =
          _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(&a[q[0]].x)), _mm_loadu_pd(&a[q[2]].x), 1);
      const __m256d t13 =
          _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(&a[q[1]].x)), _mm_loadu_pd(&a[q[3]].x), 1);
      x4 = {_mm256_unpacklo_pd(t02, t13)};
      y4 = {_mm256_unpackhi_pd(t02, t13)};
    };
    const auto get = [](const double* a, const std::uint32_t (&q)[4]) {
      return Lanes4{_mm256_setr_pd(a[q[0]], a[q[1]], a[q[2]], a[q[3]])};
    };
    const Lanes4 reach4{_mm256_set1_pd(reach)};
    for (; k + 4 <= k1; k += 4) {
      const std::size_t e = k - k0;
      alignas(16) std::uint32_t o[4], j[4];
      _mm_store_si128(reinterpret_cast<__m128i*>(o), _mm_loadu_si128(reinterpret_cast<const __m128i*>(&ch.owner[e])));
      _mm_store_si128(reinterpret_cast<__m128i*>(j), _mm_loadu_si128(reinterpret_cast<const __m128i*>(partner + k)));
      Lanes4 xo, yo, xj, yj, vxo, vyo, vxj, vyj;
      load_xy(x, o, xo, yo);
      load_xy(x, j, xj, yj);
      load_xy(v, o, vxo, vyo);
      load_xy(v, j, vxj, vyj);
      lanes::DryIn<Lanes4> in;
      in.dx = xj - xo;
      in.dy = yj - yo;
      in.ri = get(r, o);
      in.rj = get(r, j);
      in.dvx = vxo - vxj;
      in.dvy = vyo - vyj;
      in.spin = get(w, o) * in.ri + get(w, j) * in.rj;
      in.root = {_mm256_loadu_pd(roots + k)};
      in.shear = {_mm256_setr_pd(h[k].shear, h[k + 1].shear, h[k + 2].shear, h[k + 3].shear)};
      const Lanes4 cut = (in.ri + in.rj) + reach4;
      const Lanes4 d2 = in.dx * in.dx + in.dy * in.dy;
      lanes::Mask4 hit{_mm256_cmp_pd(d2.v, (cut * cut).v, _CMP_NGE_UQ)};
      lanes::DryOut<Lanes4> out;
      if constexpr (kBond) {
        // An intact bond is in reach at any distance (ContactBond::live_flags).
        const lanes::Mask4 bonded = flag4(k, ContactHistory::kBonded);
        hit = mor(hit, bonded);
        const auto bo = lanes::bond_contact(in, bonded, kc, strengths);
        out = bo.dry;
        if (const int broke = _mm256_movemask_pd(mand(bo.broke, hit).m); broke != 0) [[unlikely]]
          for (std::uint32_t l = 0; l < 4; ++l) record_events(h[k + l], (broke >> l & 1) != 0, false, false, ev);
      } else if constexpr (kBridge) {
        // A living bridge is in reach at any distance, to rupture it (LinearBridge::live_flags).
        const lanes::Mask4 bridge = flag4(k, ContactHistory::kBridge);
        hit = mor(hit, bridge);
        const auto bo = lanes::bridge_contact(in, bridge, kc, bridge_law);
        out = bo.dry;
        const int formed = _mm256_movemask_pd(mand(bo.formed, hit).m);
        const int ruptured = _mm256_movemask_pd(mand(bo.ruptured, hit).m);
        if ((formed | ruptured) != 0) [[unlikely]]
          for (std::uint32_t l = 0; l < 4; ++l)
            record_events(h[k + l], false, (formed >> l & 1) != 0, (ruptured >> l & 1) != 0, ev);
      } else {
        out = lanes::dry_contact(in, kc);
      }
      const Lanes4 neg0{_mm256_set1_pd(-0.0)}, zero{_mm256_setzero_pd()};
      _mm256_storeu_pd(&ch.fx[e], select(hit, out.fx, neg0).v);
      _mm256_storeu_pd(&ch.fy[e], select(hit, out.fy, neg0).v);
      _mm256_storeu_pd(&ch.t[e], select(hit, out.t, neg0).v);
      _mm256_storeu_pd(&ch.overlap[e], select(hit, out.overlap, Lanes4{_mm256_set1_pd(-kInf)}).v);
      _mm256_storeu_pd(&ch.rmin[e], out.rmin.v);
      alignas(32) double sh[4];
      _mm256_store_pd(sh, select(hit, out.shear, zero).v);
      const int bits = _mm256_movemask_pd(hit.m);
      for (int l = 0; l < 4; ++l) {
        h[k + static_cast<std::uint32_t>(l)].shear = sh[l];
        ch.on[e + static_cast<std::size_t>(l)] = static_cast<std::uint8_t>(bits >> l & 1);
      }
      on += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(bits)));
    }
  }
#endif
  for (; k < k1; ++k) {
    const std::size_t e = k - k0;
    const std::uint32_t i = ch.owner[e], j = partner[k];
    lanes::DryIn<double> in;
    in.dx = x[j].x - x[i].x;
    in.dy = x[j].y - x[i].y;
    in.ri = r[i];
    in.rj = r[j];
    in.dvx = v[i].x - v[j].x;
    in.dvy = v[i].y - v[j].y;
    in.spin = w[i] * in.ri + w[j] * in.rj;
    in.root = roots[k];
    in.shear = h[k].shear;
    const double cut = (in.ri + in.rj) + reach;
    bool hit = !(in.dx * in.dx + in.dy * in.dy >= cut * cut);
    lanes::DryOut<double> out;
    if constexpr (kBond) {
      const bool bonded = h[k].has(ContactHistory::kBonded);
      hit = hit || bonded;
      const auto bo = lanes::bond_contact(in, bonded, kc, strengths);
      out = bo.dry;
      record_events(h[k], bo.broke && hit, false, false, ev);
    } else if constexpr (kBridge) {
      const bool bridge = h[k].has(ContactHistory::kBridge);
      hit = hit || bridge;
      const auto bo = lanes::bridge_contact(in, bridge, kc, bridge_law);
      out = bo.dry;
      record_events(h[k], false, bo.formed && hit, bo.ruptured && hit, ev);
    } else {
      out = lanes::dry_contact(in, kc);
    }
    ch.fx[e] = hit ? out.fx : -0.0;
    ch.fy[e] = hit ? out.fy : -0.0;
    ch.t[e] = hit ? out.t : -0.0;
    ch.overlap[e] = hit ? out.overlap : -kInf;
    ch.rmin[e] = out.rmin;
    h[k].shear = hit ? out.shear : 0.0;
    ch.on[e] = hit ? 1 : 0;
    on += hit ? 1 : 0;
  }
  return on;
}

}  // namespace

// The force evaluation, in blocks of force_block_size() consecutive slots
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
template <class M, bool Screen, bool Count>
void Simulation::force_block(const M& pm, const M& wm, std::size_t b, bool weights_set, bool lanes,
                             ContactEvents& ev, double& max_ov, std::size_t& in_reach) {
  const std::size_t block = force_block_size();
  const std::size_t i0 = b * block, i1 = std::min(p_.size(), i0 + block);
  const Vec g = params_.gravity;
  const double dt = params_.dt;
  const double pair_reach = pm.reach();
  const double wall_reach = wm.reach();
  const LinearSpringDashpot::Dashpots pdp = pm.dry.dashpots(), wdp = wm.dry.dashpots();
  if (!weights_set)  // else the kick-drift sweep has set them (same values)
    for (std::size_t i = i0; i < i1; ++i) {
      p_.force[i] = p_.mass[i] * g;
      p_.torque[i] = 0.0;
    }
  std::uint32_t c = cross_block_first_[b];  // the block's cross slots, in entry order
  // Row i's wall entries, added to its sums fi, ti.
  const auto add_walls = [&](std::size_t i, Vec& fi, double& ti) {
    for (std::uint32_t k = wall_list_.first[i]; k < wall_list_.first[i + 1]; ++k) {
      const WallResult r = wall_entry(p_, walls_prepared_, wall_list_, i, k, wm, wdp, wall_reach, dt, ev, max_ov);
      if (!r.on) continue;
      fi += r.f;
      ti += r.torque;
    }
  };
  if (!Screen && !lanes) {
    std::size_t on = 0;
    for (std::size_t i = i0; i < i1; ++i) {
      Vec fi = p_.force[i];
      double ti = p_.torque[i];
      const double ri = p_.radius[i];
      for (std::uint32_t k = pairs_.first[i]; k < pairs_.first[i + 1]; ++k) {
        const PairResult r = pair_entry(p_, pairs_, i, k, pm, pdp, pair_reach, dt, ev, max_ov);
        const std::uint32_t j = pairs_.partner[k];
        const bool other_block = j < i0 || j >= i1;
        if (other_block) {  // the partner's block adds it in step 2
          cross_f_[c] = r.on ? r.f : Vec{};
          cross_t_[c] = r.on ? r.t : 0.0;
          ++c;
        }
        if (!r.on) continue;
        if constexpr (Count) ++on;  // costs 3 % on the 1000-disk silo: only where the choice needs it
        fi += r.f;
        ti += ri * r.t;
        if (other_block) continue;
        p_.force[j] -= r.f;
        p_.torque[j] += p_.radius[j] * r.t;
      }
      // The wall entries as add_walls has them, written out: the lambda
      // here cost 3-4 % on the 1000-disk silo.
      for (std::uint32_t k = wall_list_.first[i]; k < wall_list_.first[i + 1]; ++k) {
        const WallResult r = wall_entry(p_, walls_prepared_, wall_list_, i, k, wm, wdp, wall_reach, dt, ev, max_ov);
        if (!r.on) continue;
        fi += r.f;
        ti += r.torque;
      }
      p_.force[i] = fi;
      p_.torque[i] = ti;
    }
    in_reach += on;
    return;
  }
  if constexpr (!Screen && kBatchLaw<M>) {
    // The rows way for a law of lanes.hpp: every entry of a chunk of rows
    // evaluated four at a time in entry order, those out of reach with the
    // spring cleared and a force that changes no sum, then the sums row by
    // row as the rows way has them (see dense_rows_chunk); the same bits.
    static thread_local DenseChunk chunk;
    const LinearSpringDashpot& lin = pm.dry;
    const lanes::DryConstants kc{lin.normal_stiffness, lin.tangential_stiffness * dt, lin.friction, pdp.normal,
                                 pdp.tangential};
    std::size_t on = 0;
    for (std::size_t r0 = i0; r0 < i1; r0 += kChunkRows) {
      const std::size_t r1 = std::min(i1, r0 + kChunkRows);
      on += dense_chunk(p_, pairs_, pair_root_.data(), r0, r1, pm, kc, ev, chunk);
      std::uint32_t k = pairs_.first[r0];
      const std::uint32_t k0 = k;
      for (std::size_t i = r0; i < r1; ++i) {
        Vec fi = p_.force[i];
        double ti = p_.torque[i];
        const double ri = p_.radius[i];
        for (const std::uint32_t end = pairs_.first[i + 1]; k < end; ++k) {
          const std::size_t e = k - k0;
          if (chunk.overlap[e] > max_ov * chunk.rmin[e]) max_ov = chunk.overlap[e] / chunk.rmin[e];
          const Vec f{chunk.fx[e], chunk.fy[e]};
          const double t = chunk.t[e];
          fi += f;
          ti += ri * t;
          const std::uint32_t j = pairs_.partner[k];
          if (j < i0 || j >= i1) [[unlikely]] {  // the partner's block adds it in step 2
            const bool hit = chunk.on[e] != 0;
            cross_f_[c] = hit ? f : Vec{};
            cross_t_[c] = hit ? t : 0.0;
            ++c;
            continue;
          }
          p_.force[j] -= f;
          p_.torque[j] += p_.radius[j] * t;
        }
        add_walls(i, fi, ti);
        p_.force[i] = fi;
        p_.torque[i] = ti;
      }
    }
    if constexpr (Count) in_reach += on;
    return;
  }
  // Screen buffers, one per thread, grown to the largest chunk seen: the
  // entries in reach (index, owner's slot, cross slot or kSameBlock), and the
  // owner of each entry of the chunk. The AVX2 screen stores four lanes at a
  // time, and each row writes eight owners, so the buffers have room for more.
  static thread_local std::vector<std::uint32_t> on_k, on_owner, on_slot, owner_of;
  for (std::size_t r0 = i0; r0 < i1; r0 += kChunkRows) {
    const std::size_t r1 = std::min(i1, r0 + kChunkRows);
    const std::uint32_t k0 = pairs_.first[r0], k1 = pairs_.first[r1];
    const std::size_t m = k1 - k0;
    if (on_k.size() < m + 8) {
      on_k.resize(m + 8);
      on_owner.resize(m + 8);
      on_slot.resize(m + 8);
      owner_of.resize(m + 8);
    }
    // Local pointers: the stores below cannot then be taken to move them.
    std::uint32_t* const own_of = owner_of.data();
    std::uint32_t* const ok = on_k.data();
    std::uint32_t* const oo = on_owner.data();
    std::uint32_t* const os = on_slot.data();
    // The owner of each entry without a branch on the row lengths: each row,
    // in order, writes its slot over the eight entries from its first (a
    // shorter row's excess is then written over by the rows after it); a row
    // of more than eight writes the rest one by one.
    for (std::size_t i = r0; i < r1; ++i) {
      const std::uint32_t f = pairs_.first[i] - k0, len = pairs_.first[i + 1] - pairs_.first[i];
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
      const Vec* pos = p_.position.data();
      const double* rad = p_.radius.data();
      const __m256d reach4 = _mm256_set1_pd(pair_reach);
      const __m128i first4 = _mm_set1_epi32(static_cast<int>(i0));
      const __m128i sign4 = _mm_set1_epi32(static_cast<int>(0x80000000u));
      const __m128i width4 = _mm_xor_si128(_mm_set1_epi32(static_cast<int>(i1 - i0)), sign4);
      const __m128i lane4 = _mm_setr_epi32(0, 1, 2, 3);
      static_assert(std::is_same_v<Tangent, double>, "the 2D screen reads a scalar spring");
      // x and y of four particles, from their (x, y) pairs.
      const auto load_xy = [pos](const std::uint32_t (&q)[4], __m256d& x4, __m256d& y4) {
        const __m256d t02 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(&pos[q[0]].x)),
                                                 _mm_loadu_pd(&pos[q[2]].x), 1);
        const __m256d t13 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(&pos[q[1]].x)),
                                                 _mm_loadu_pd(&pos[q[3]].x), 1);
        x4 = _mm256_unpacklo_pd(t02, t13);
        y4 = _mm256_unpackhi_pd(t02, t13);
      };
      for (; k + 4 <= k1; k += 4) {
        const __m128i own = _mm_loadu_si128(reinterpret_cast<const __m128i*>(own_of + (k - k0)));
        alignas(16) std::uint32_t o[4], j[4];
        _mm_store_si128(reinterpret_cast<__m128i*>(o), own);
        const __m128i j4 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(pairs_.partner.data() + k));
        _mm_store_si128(reinterpret_cast<__m128i*>(j), j4);
        __m256d xj, yj, xo, yo;
        load_xy(j, xj, yj);
        load_xy(o, xo, yo);
        const __m256d dx = _mm256_sub_pd(xj, xo), dy = _mm256_sub_pd(yj, yo);
        const __m256d d2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
        const __m256d cut = _mm256_add_pd(_mm256_add_pd(_mm256_setr_pd(rad[o[0]], rad[o[1]], rad[o[2]], rad[o[3]]),
                                                        _mm256_setr_pd(rad[j[0]], rad[j[1]], rad[j[2]], rad[j[3]])),
                                          reach4);
        int hit = _mm256_movemask_pd(_mm256_cmp_pd(d2, _mm256_mul_pd(cut, cut), _CMP_LT_OQ));
        const ContactHistory* h = pairs_.history.data() + k;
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
            if (opened >> l & 1) pairs_.history[k + l].shear = Tangent{};
        // Partners outside [i0, i1): j - i0 >= i1 - i0 unsigned, by a signed
        // compare with the sign bits flipped.
        const __m128i off = _mm_xor_si128(_mm_sub_epi32(j4, first4), sign4);
        const int other = ~_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpgt_epi32(width4, off))) & 0xf;
        alignas(16) std::uint32_t slot[4] = {kSameBlock, kSameBlock, kSameBlock, kSameBlock};
        if (other != 0) [[unlikely]]
          for (int l = 0; l < 4; ++l)
            if (other >> l & 1) {  // zero unless evaluated below
              cross_f_[c] = {};
              cross_t_[c] = 0.0;
              slot[l] = c++;
            }
        // The lanes in reach, packed to the front and stored.
        const __m128i perm = _mm_load_si128(reinterpret_cast<const __m128i*>(kPack4[hit]));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(ok + n_on),
                         pack4(_mm_add_epi32(_mm_set1_epi32(static_cast<int>(k)), lane4), perm));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(oo + n_on), pack4(own, perm));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(os + n_on),
                         pack4(_mm_load_si128(reinterpret_cast<const __m128i*>(slot)), perm));
        n_on += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(hit)));
      }
    }
#endif
    for (; k < k1; ++k) {
      const std::uint32_t owner = own_of[k - k0];
      const std::uint32_t j = pairs_.partner[k];
      ContactHistory& h = pairs_.history[k];
      const Vec dx = p_.position[j] - p_.position[owner];
      const double cut = p_.radius[owner] + p_.radius[j] + pair_reach;  // as pair_entry has it
      bool hit = norm2(dx) < cut * cut;
      hit = hit || (h.flags & M::live_flags) != 0;  // folds away for live_flags = 0
      if (!hit & (h.shear != Tangent{})) [[unlikely]]
        h.shear = Tangent{};  // a contact just opened (most entries out of reach are clear already)
      std::uint32_t slot = kSameBlock;
      if (j < i0 || j >= i1) [[unlikely]] {  // zero unless evaluated below
        cross_f_[c] = {};
        cross_t_[c] = 0.0;
        slot = c++;
      }
      ok[n_on] = k;
      oo[n_on] = owner;
      os[n_on] = slot;
      n_on += hit ? 1 : 0;
    }
    in_reach += n_on;
    for (std::size_t e = 0; e < n_on; ++e) {
      const std::size_t i = oo[e];
      const std::uint32_t sk = ok[e], slot = os[e];
      // In reach by the same test as the screen's: r.on is true.
      const PairResult r = pair_entry(p_, pairs_, i, sk, pm, pdp, pair_reach, dt, ev, max_ov);
      p_.force[i] += r.f;
      p_.torque[i] += p_.radius[i] * r.t;
      if (slot != kSameBlock) {  // the partner's block adds it in step 2
        cross_f_[slot] = r.f;
        cross_t_[slot] = r.t;
        continue;
      }
      const std::uint32_t j = pairs_.partner[sk];
      p_.force[j] -= r.f;
      p_.torque[j] += p_.radius[j] * r.t;
    }
    if (wall_list_.first[r0] == wall_list_.first[r1]) continue;  // no wall entries in the chunk (most chunks)
    for (std::size_t i = r0; i < r1; ++i) {
      if (wall_list_.first[i] == wall_list_.first[i + 1]) continue;
      Vec fi = p_.force[i];
      double ti = p_.torque[i];
      add_walls(i, fi, ti);
      p_.force[i] = fi;
      p_.torque[i] = ti;
    }
  }
}

template <class M>
void Simulation::compute_forces_with(const ModelSet<M>& models, bool weights_set) {
  const std::size_t n = p_.size();
  const std::size_t block = force_block_size();
  const std::size_t blocks = (n + block - 1) / block;  // the cross index comes with every list build
  double max_ov = 0.0;
  ContactEvents ev;
  std::size_t in_reach = 0;
  const bool screen = screen_next();
  // A law with lanes counts its entries in reach on every pass (lanes_next()).
  const bool count = counts_in_reach() || kBatchLaw<M>;
  bool lanes = false;
  if constexpr (kBatchLaw<M>) {
    lanes = !screen && batch_way(models.particle) && lanes_next();
    if (lanes && pair_root_.size() != pairs_.size()) refresh_pair_roots();
  }
  const auto run_block = [&](const M& pm, const M& wm, std::size_t b, ContactEvents& e, double& mo, std::size_t& on) {
    if (screen)
      force_block<M, true, true>(pm, wm, b, weights_set, false, e, mo, on);
    else if (count)
      force_block<M, false, true>(pm, wm, b, weights_set, lanes, e, mo, on);
    else
      force_block<M, false, false>(pm, wm, b, weights_set, false, e, mo, on);
  };
  if (params_.threads <= 1 || blocks <= 1) {
    // Local copies: the compiler then knows the stores leave them alone and
    // hoists their derived constants out of the loop.
    const M pm = models.particle;
    const M wm = models.wall;
    // Step 2 for a particle as soon as every entry it receives is there: when
    // all cross entries join neighbouring blocks, those of block b - 1 are
    // complete after block b, and its particles are still in the cache.
    std::size_t r = 0;
    const auto cross_below = [&](std::size_t end) {
      for (; r < cross_receivers_.size() && cross_receivers_[r] < end; ++r) add_cross(cross_receivers_[r]);
    };
    for (std::size_t b = 0; b < blocks; ++b) {
      run_block(pm, wm, b, ev, max_ov, in_reach);
      if (cross_adjacent_ && b > 0) cross_below(b * block);
    }
    cross_below(n);
  } else {
    const auto nb = static_cast<std::ptrdiff_t>(blocks);
    const auto sn = static_cast<std::ptrdiff_t>(cross_receivers_.size());
    BlockEnds ends(blocks);
    bool two = false;
#pragma omp parallel num_threads(params_.threads) reduction(max : max_ov) reduction(+ : in_reach)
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
                                              [m = block_start(ends.meet())](std::uint32_t j) { return j < m; });
        for (auto it = front ? cross_receivers_.begin() : mid; it != (front ? mid : cross_receivers_.end()); ++it)
          add_cross(*it);
      } else {
#pragma omp for schedule(dynamic, 1)
        for (std::ptrdiff_t b = 0; b < nb; ++b) run_block(pm, wm, static_cast<std::size_t>(b), local, max_ov, in_reach);
#pragma omp for schedule(static)
        for (std::ptrdiff_t e = 0; e < sn; ++e) add_cross(cross_receivers_[static_cast<std::size_t>(e)]);
      }
#pragma omp critical(wetsilo_events)
      ev += local;  // integer counts: the order does not matter
    }
    split_block_ = two ? ends.meet() : 0;
  }
  max_overlap_ = max_ov;
  pairs_in_reach_ = screen || counts_in_reach() ? in_reach : 0;
  lanes_in_reach_ = in_reach;
  events_ += ev;
  if constexpr (M::migrates_liquid)
    if (ev.bridges_formed + ev.bridges_ruptured > 0) move_liquid(models);
}

// Step 2 of the force evaluation for particle j: the cross-block entries
// whose partner it is, by ascending k (= ascending slot c).
void Simulation::refresh_pair_roots() {
  pair_root_.resize(pairs_.size());
  for (std::size_t i = 0; i + 1 < pairs_.first.size(); ++i)
    for (std::uint32_t k = pairs_.first[i]; k < pairs_.first[i + 1]; ++k) {
      const std::uint32_t j = pairs_.partner[k];
      pair_root_[k] = lanes::pair_mass_root(p_.mass[i], p_.mass[j], p_.sqrt_mass[i]);
    }
}

void Simulation::add_cross(std::size_t j) {
  Vec f = p_.force[j];
  double t = p_.torque[j];
  const double rj = p_.radius[j];
  for (std::uint32_t e = cross_in_first_[j]; e < cross_in_first_[j + 1]; ++e) {
    const std::uint32_t c = cross_in_[e];
    f -= cross_f_[c];
    t += rj * cross_t_[c];
  }
  p_.force[j] = f;
  p_.torque[j] = t;
}

// The cross-block entries of the current lists: slots numbered by ascending
// k (row by row), and per partner the slots it receives, ascending.
void Simulation::build_cross_index() {
  const std::size_t n = p_.size();
  const std::size_t block = force_block_size();
  const std::size_t blocks = n > block ? (n + block - 1) / block : 0;
  // fn(b, i0, i1) for each block [i0, i1) of slots; a block's rows are one
  // run of entries, and an entry is a cross entry when its partner lies
  // outside [i0, i1) (range tests: no division per entry).
  const auto each_block = [&](auto&& fn) {
    for (std::size_t b = 0; b < blocks; ++b) fn(b, b * block, std::min(n, (b + 1) * block));
  };
  // Per block its first slot, and whether every cross entry joins
  // neighbouring blocks (b and b +- 1).
  cross_block_first_.assign(std::max<std::size_t>(blocks, 1) + 1, 0);
  cross_adjacent_ = true;
  each_block([&](std::size_t b, std::size_t i0, std::size_t i1) {
    const std::size_t lo = i0 > block ? i0 - block : 0, hi = std::min(n, i1 + block);
    std::uint32_t count = 0;
    bool adjacent = true;
    for (std::uint32_t k = pairs_.first[i0]; k < pairs_.first[i1]; ++k) {
      const std::uint32_t j = pairs_.partner[k];
      count += j < i0 || j >= i1 ? 1 : 0;
      adjacent = adjacent && j >= lo && j < hi;
    }
    cross_block_first_[b + 1] = count;
    cross_adjacent_ = cross_adjacent_ && adjacent;
  });
  for (std::size_t b = 1; b < cross_block_first_.size(); ++b) cross_block_first_[b] += cross_block_first_[b - 1];
  fill_rows(n, cross_in_first_, cross_in_, [&](auto&& put) {
    std::uint32_t c = 0;
    each_block([&](std::size_t, std::size_t i0, std::size_t i1) {
      for (std::uint32_t k = pairs_.first[i0]; k < pairs_.first[i1]; ++k) {
        const std::uint32_t j = pairs_.partner[k];
        if (j < i0 || j >= i1) put(j, c++);
      }
    });
  });
  cross_receivers_.clear();
  for (std::size_t j = 0; j < n && blocks > 0; ++j)
    if (cross_in_first_[j + 1] != cross_in_first_[j]) cross_receivers_.push_back(static_cast<std::uint32_t>(j));
  cross_f_.resize(cross_in_.size());
  cross_t_.resize(cross_in_.size());
}

// Liquid migration, after the force pass and outside the per-entry kernels
// (they may write nothing but their own entry): the bridges that formed or
// ruptured in this step, visited serially in the serial force loop's order
// (row by row: a particle's pair entries by ascending k, then its wall
// entries), so the films get the same bits for any thread count. Rules in
// contact/laws/liquid_migration.hpp: formations first, from the films as they
// were at the start of the step, scaled down on a particle whose new bridges
// ask for more than its film; then ruptures give their liquid back.
template <class M>
void Simulation::move_liquid(const ModelSet<M>& models) {
  const LiquidMigration& pr = models.particle.cohesion.migration;
  const LiquidMigration& wr = models.wall.cohesion.migration;
  const std::size_t n = p_.size();
  std::vector<double>& film = p_.liquid;
  constexpr std::uint32_t kFormed = ContactHistory::kBridgeFormedNow;
  constexpr std::uint32_t kRuptured = ContactHistory::kBridgeRupturedNow;
  // 1. What the new bridges ask of each film.
  bool formed = false;
  liquid_scale_.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t k = pairs_.first[i]; k < pairs_.first[i + 1]; ++k) {
      if (!pairs_.history[k].has(kFormed)) continue;
      const std::uint32_t j = pairs_.partner[k];
      const LiquidIntake take = pr.pair_intake(film[i], film[j]);
      liquid_scale_[i] += take.from_i;
      liquid_scale_[j] += take.from_j;
      formed = true;
    }
    for (std::uint32_t k = wall_list_.first[i]; k < wall_list_.first[i + 1]; ++k) {
      if (!wall_list_.history[k].has(kFormed)) continue;
      liquid_scale_[i] += wr.wall_intake(film[i]).from_i;
      formed = true;
    }
  }
  if (formed) {
    // 2. Demand -> the factor each request from this film is scaled by.
    for (std::size_t i = 0; i < n; ++i)
      liquid_scale_[i] = liquid_scale_[i] > film[i] ? film[i] / liquid_scale_[i] : 1.0;
    // 3. Take the liquid, the requests computed from the start-of-step films.
    liquid_start_ = film;
    const auto take_from = [&](std::size_t a, double request) {
      const double got = std::min(request * liquid_scale_[a], film[a]);
      film[a] -= got;
      return got;
    };
    for (std::size_t i = 0; i < n; ++i) {
      for (std::uint32_t k = pairs_.first[i]; k < pairs_.first[i + 1]; ++k) {
        ContactHistory& h = pairs_.history[k];
        if (!h.has(kFormed)) continue;
        const std::uint32_t j = pairs_.partner[k];
        const LiquidIntake take = pr.pair_intake(liquid_start_[i], liquid_start_[j]);
        const double a = take_from(i, take.from_i);
        const double b = take_from(j, take.from_j);
        h.liquid_volume = a + b;
        h.clear(kFormed);
      }
      for (std::uint32_t k = wall_list_.first[i]; k < wall_list_.first[i + 1]; ++k) {
        ContactHistory& h = wall_list_.history[k];
        if (!h.has(kFormed)) continue;
        h.liquid_volume = take_from(i, wr.wall_intake(liquid_start_[i]).from_i);
        h.clear(kFormed);
      }
    }
  }
  // 4. Ruptured bridges give their liquid back.
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t k = pairs_.first[i]; k < pairs_.first[i + 1]; ++k) {
      ContactHistory& h = pairs_.history[k];
      if (!h.has(kRuptured)) continue;
      const double v = h.liquid_volume;
      const double back = LiquidMigration::pair_return_to_i(v);
      film[i] += back;
      film[pairs_.partner[k]] += v - back;
      h.liquid_volume = 0.0;
      h.clear(kRuptured);
    }
    for (std::uint32_t k = wall_list_.first[i]; k < wall_list_.first[i + 1]; ++k) {
      ContactHistory& h = wall_list_.history[k];
      if (!h.has(kRuptured)) continue;
      film[i] += h.liquid_volume;
      h.liquid_volume = 0.0;
      h.clear(kRuptured);
    }
  }
}

// Called by remove_if with keep_ set, before the lists are compacted: every
// living bridge of a particle that leaves ruptures (half back to a partner
// that stays, by the pair rule), then the leaving films count as removed.
void Simulation::release_liquid_of_removed() {
  const std::size_t n = p_.size();
  if (pairs_.first.size() == n + 1)
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t k = pairs_.first[i]; k < pairs_.first[i + 1]; ++k) {
        const std::uint32_t j = pairs_.partner[k];
        ContactHistory& h = pairs_.history[k];
        if ((keep_[i] && keep_[j]) || !h.has(ContactHistory::kBridge)) continue;
        const double v = h.liquid_volume;
        const double back = LiquidMigration::pair_return_to_i(v);
        p_.liquid[i] += back;
        p_.liquid[j] += v - back;
        h.liquid_volume = 0.0;
        h.clear(ContactHistory::kBridge);
        ++events_.bridges_ruptured;
      }
  if (wall_list_.first.size() == n + 1)
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t k = wall_list_.first[i]; k < wall_list_.first[i + 1]; ++k) {
        ContactHistory& h = wall_list_.history[k];
        if (keep_[i] || !h.has(ContactHistory::kBridge)) continue;
        p_.liquid[i] += h.liquid_volume;
        h.liquid_volume = 0.0;
        h.clear(ContactHistory::kBridge);
        ++events_.bridges_ruptured;
      }
  for (std::size_t i = 0; i < n; ++i)
    if (!keep_[i]) liquid_removed_ += p_.liquid[i];
}

namespace {

// Drops the rows of the particles that leave and, in the pair list, the
// entries that point to one; renumbers the partners to the new slots. The
// entries that stay keep their order and histories. In place: the write
// position never passes the read position.
void compact_list(ContactList& l, const std::vector<char>& keep, const std::vector<std::uint32_t>& slot,
                  bool pairs) {
  const std::size_t n = keep.size();
  const bool walls = !pairs;  // a wall list also keeps each entry's last force and point
  std::uint32_t out = 0, begin = l.first[0];
  std::size_t row = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t end = l.first[i + 1];
    if (keep[i]) {
      l.first[row++] = out;
      for (std::uint32_t k = begin; k < end; ++k) {
        if (pairs && !keep[l.partner[k]]) continue;
        l.partner[out] = pairs ? slot[l.partner[k]] : l.partner[k];
        l.history[out] = l.history[k];
        if (walls) {
          l.normal_force[out] = l.normal_force[k];
          l.point[out] = l.point[k];
          l.force[out] = l.force[k];
        }
        ++out;
      }
    }
    begin = end;
  }
  l.first[row] = out;
  l.first.resize(row + 1);
  l.partner.resize(out);
  l.history.resize(out);
  if (walls) {
    l.normal_force.resize(out);
    l.point.resize(out);
    l.force.resize(out);
  }
}

}  // namespace

// Called by remove_if with keep_ set. Lists that match the particles are
// compacted and stay valid: every pair within reach + skin of the last
// build's positions is still in them, and built_at_ keeps those positions.
// (Lists that do not match, never built or older than added particles, are
// rebuilt at the next step as before.)
void Simulation::compact_removed() {
  const std::size_t n = p_.size();
  const bool lists_match = pairs_.first.size() == n + 1 && wall_list_.first.size() == n + 1;
  std::vector<std::uint32_t> slot;
  if (lists_match) {
    slot.assign(n, 0);
    std::uint32_t next = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (keep_[i]) slot[i] = next++;
  } else {
    pairs_ = {};
    wall_list_ = {};
    dirty_ = true;
  }
  // Independent parts: with threads, the pair list on one, the rest (wall
  // list, built_at_, particles) on the other; each part alone as serially.
  const auto particles_part = [&] {
    if (lists_match) compact_list(wall_list_, keep_, slot, false);
    std::size_t out = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (keep_[i]) built_at_[out++] = built_at_[i];
    built_at_.resize(out);
    p_.compact(keep_);
  };
  const int nt = std::min(particle_threads(n), 2);
#pragma omp parallel for num_threads(nt) schedule(static, 1) if (nt > 1)
  for (int part = 0; part < 2; ++part) {
    if (part == 0 && lists_match)
      compact_list(pairs_, keep_, slot, true);
    else if (part == 1)
      particles_part();
  }
  if (lists_match) build_cross_index();
  pair_root_.clear();
}

LiquidTotals Simulation::liquid_totals() const {
  LiquidTotals t;
  if (!migrating_) return t;
  for (double v : p_.liquid) t.films += v;
  for (const auto& h : pairs_.history)
    if (h.has(ContactHistory::kBridge)) t.bridges += h.liquid_volume;
  for (const auto& h : wall_list_.history)
    if (h.has(ContactHistory::kBridge)) t.bridges += h.liquid_volume;
  t.removed = liquid_removed_;
  t.added = liquid_added_;
  return t;
}

double Simulation::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i)
    e += 0.5 * p_.mass[i] * norm2(p_.velocity[i]) +
         0.5 * p_.angular_velocity[i] * p_.angular_velocity[i] / p_.inv_inertia[i];
  return e;
}

std::size_t Simulation::memory_bytes() const {
  const auto bytes = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return p_.memory_bytes() + pairs_.memory_bytes() + wall_list_.memory_bytes() + search_.memory_bytes() +
         bytes(built_at_) + bytes(keep_) + bytes(walls_prepared_) + bytes(cross_block_first_) +
         bytes(cross_in_first_) + bytes(cross_in_) + bytes(cross_receivers_) + bytes(cross_f_) + bytes(cross_t_);
}

std::vector<double> Simulation::pair_normal_forces() const {
  std::vector<double> fn(pairs_.size(), 0.0);
  if (pairs_.first.size() != p_.size() + 1) return fn;
  ContactList scratch = pairs_;  // the laws update their history: work on a copy
  std::visit(
      [&](const auto& m) {
        const auto pm = m.particle;
        const double reach = pm.reach();
        const auto dp = pm.dry.dashpots();
        ContactEvents ev;
        double max_ov = 0.0;
        for (std::size_t i = 0; i < p_.size(); ++i)
          for (std::uint32_t k = pairs_.first[i]; k < pairs_.first[i + 1]; ++k)
            fn[k] = pair_entry(p_, scratch, i, k, pm, dp, reach, params_.dt, ev, max_ov).fn;
      },
      models_);
  return fn;
}

std::size_t Simulation::count_pairs_with(std::uint32_t flag) const {
  std::size_t c = 0;
  for (const auto& h : pairs_.history) c += h.has(flag) ? 1 : 0;
  return c;
}

}  // namespace wetsilo
