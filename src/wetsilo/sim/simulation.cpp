#include "wetsilo/sim/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "wetsilo/core/constants.hpp"

#ifdef WETSILO_HAVE_OPENMP
#include <omp.h>
#endif

namespace wetsilo {
namespace {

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


Simulation::Simulation(SimulationParams params, LawHandle law) : params_(params), law_(std::move(law)) {
  if (!law_) throw std::invalid_argument("Simulation: no contact law");
  if (params_.force_block < 1) throw std::invalid_argument("Simulation: force_block must be at least 1");
  if (params_.max_force_blocks < 0)
    throw std::invalid_argument("Simulation: max_force_blocks must be 0 (no limit) or positive");
  if (const LiquidMigration* rules = law_->migration().first) liquid_.configure(true, rules->liquid_per_particle);
}

ParticleId Simulation::add_particle(Vec position, double radius, double mass, double inertia_factor) {
  const ParticleId id = next_id_++;
  p_.add(id, position, radius, mass, inertia_factor * mass * radius * radius);
  liquid_.film_new_particle(p_);
  built_at_.push_back(position);
  dirty_ = true;
  return id;
}

void Simulation::set_radius(std::size_t slot, double radius) {
  if (!(radius > 0.0) || !std::isfinite(radius))
    throw std::invalid_argument("Simulation::set_radius: the radius must be positive and finite");
  step_grown_ = std::max(step_grown_, radius - p_.radius.at(slot));
  p_.radius[slot] = radius;
  ++radius_changes_;
}

void Simulation::set_radii(const std::vector<double>& radius) {
  if (radius.size() != p_.size())
    throw std::invalid_argument("Simulation::set_radii: " + std::to_string(radius.size()) + " radii for " +
                                std::to_string(p_.size()) + " particles");
  double grown = step_grown_;
  bool valid = true;
  for (std::size_t i = 0; i < radius.size(); ++i) {
    valid = valid && radius[i] > 0.0 && std::isfinite(radius[i]);
    grown = std::max(grown, radius[i] - p_.radius[i]);
  }
  if (!valid) throw std::invalid_argument("Simulation::set_radii: every radius must be positive and finite");
  step_grown_ = grown;
  std::copy(radius.begin(), radius.end(), p_.radius.begin());
  ++radius_changes_;
}

std::size_t Simulation::add_wall(Segment s) {
  walls_.push_back(std::move(s));
  dirty_ = true;
  return walls_.size() - 1;
}


void Simulation::set_wall_active(std::size_t wall, bool active) {
  if (!active && walls_.at(wall).active) liquid_.release_wall(wall, p_, wall_list_, events_);
  walls_.at(wall).active = active;
  dirty_ = true;
}

void Simulation::set_law(LawHandle law) {
  if (!law) throw std::invalid_argument("Simulation::set_law: no contact law");
  if (wet_) throw std::logic_error("Simulation::set_law: wetting has started");
  if (law_->migration().first || law->migration().first)
    throw std::logic_error("Simulation::set_law: a law that moves liquid cannot be swapped (its films come with the particles)");
  law_ = std::move(law);
  law_->set_wet(false);
  spent_ = false;
  dirty_ = true;  // the next step builds the lists for the new law's reach
  force_.lists_changed();
}

void Simulation::start_wetting() {
  wet_ = true;
  law_->set_wet(true);
  if (!law_->bonds_at_wetting()) return update_spent();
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
  if (law_->wet_walls())
    for (std::size_t i = 0; i < p_.size(); ++i)
      for (std::uint32_t k = wall_list_.first[i]; k < wall_list_.first[i + 1]; ++k)
        if (closest_on_segment(walls_[wall_list_.partner[k]], p_.position[i]).distance <= p_.radius[i])
          bond(wall_list_.history[k]);
  update_spent();
}

void Simulation::rebuild() {
  search_.set_threads(params_.threads);
  search_.archive(p_, pairs_, wall_list_);
  // A spent law runs as the dry law (cohesion_spent), and its lists are the
  // dry law's: a bond law's reach (the stretch of an intact bond) is gone
  // with its bonds.
  const double pair_reach = spent_ ? law_->spent_pair_reach() : law_->pair_reach();
  const double wall_reach = spent_ ? law_->spent_wall_reach() : law_->wall_reach();
  if (params_.sort_every > 0 && builds_ % static_cast<std::uint64_t>(params_.sort_every) == 0 && !p_.empty()) {
    const double rmax = *std::max_element(p_.radius.begin(), p_.radius.end());
    const auto order = search_.spatial_order(p_, 2.0 * rmax + pair_reach + params_.skin);
    p_.permute(order, particle_threads(p_.size()));
  }
  search_.build(p_, walls_, {params_.skin, pair_reach, wall_reach}, pairs_, wall_list_);
  force_.wall_loads().reset(wall_list_.size());
  walls_prepared_.resize(walls_.size());
  for (std::size_t w = 0; w < walls_.size(); ++w) walls_prepared_[w] = prepare(walls_[w]);
  built_at_ = p_.position;
  grown_ = 0.0;
  force_.lists_changed();
  ++builds_;
  dirty_ = false;
  force_.index(pairs_, p_.size(), params_);
  if (!spent_) update_spent();  // the discharged particles took their bonds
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
// 10^6 disks that pass read them back from memory (see ForcePass::pass_block).
//
// Check says what the sweep tests (ForcePass::LiveBounds):
//   kBuild:  bit 1 as above;
//   kFilter: bit 2 when a particle is not within the filter's distance of
//            where the force pass's live entries were picked (then the
//            caller runs both exact tests, check_bounds);
//   kBoth:   bit 1 as above, bit 2 when a particle left the bounds of the
//            live entries (xl, allow; grown: the radius growth since they
//            were picked).
enum class Check { kBuild, kFilter, kBoth };

// Whether a particle at x has left the bound of the live entries picked at
// xl: allow less the growth since (no room left: never inside).
inline bool outside_live_bound(Vec x, Vec xl, double allow, double grown) {
  const double room = std::max(allow - grown, 0.0);
  return !(norm2(x - xl) < room * room);
}

template <bool Close, Check C>
int kick_drift(std::size_t a, std::size_t b, double half, double dt, double skin_half2, Vec g, Vec* __restrict v,
               double* __restrict w, Vec* __restrict x, Vec* __restrict f, double* __restrict t,
               const double* __restrict m, const double* __restrict inv_m, const double* __restrict inv_i,
               const Vec* __restrict x0, const Vec* __restrict xl, const double* __restrict bound, double grown) {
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
    if constexpr (C == Check::kFilter) {
      need |= !(norm2(x[i] - xl[i]) < bound[i]) ? 2 : 0;
    } else {
      need |= !(norm2(x[i] - x0[i]) <= skin_half2) ? 1 : 0;
      if constexpr (C == Check::kBoth) need |= outside_live_bound(x[i], xl[i], bound[i], grown) ? 2 : 0;
    }
  }
  return need;
}

// The exact tests of kick_drift<., Check::kBoth> for particles [a, b), after a sweep.
int check_bounds(std::size_t a, std::size_t b, double skin_half2, const Vec* x, const Vec* x0, const Vec* xl,
                 const double* allow, double grown) {
  int need = 0;
  for (std::size_t i = a; i < b; ++i) {
    need |= !(norm2(x[i] - x0[i]) <= skin_half2) ? 1 : 0;
    need |= outside_live_bound(x[i], xl[i], allow[i], grown) ? 2 : 0;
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
    if (nt == 2 && force_.split() > 0) {  // each thread the particles it took in the force pass
      const std::size_t m = block_start(force_.split());
      any |= t == 0 ? fn(std::size_t{0}, m) : fn(m, n);
    } else {
      any |= fn(n * t / nt, n * (t + 1) / nt);
    }
  }
  flag |= any;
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
    // The force pass's live entries: while the growth is that of their
    // pick, one test per particle (the filter) and the exact ones only when
    // it fails.
    const ForcePass::LiveBounds live = force_.live_bounds(n);
    const double moved = grown_ - live.grown;
    const bool filter = live.at && moved == 0.0;
    for_ranges(n, [&](std::size_t a, std::size_t b) {
      using enum Check;
      const auto sweep = filter    ? (pending ? kick_drift<true, kFilter> : kick_drift<false, kFilter>)
                         : live.at ? (pending ? kick_drift<true, kBoth> : kick_drift<false, kBoth>)
                                   : (pending ? kick_drift<true, kBuild> : kick_drift<false, kBuild>);
      return sweep(a, b, half, dt, skin_half2, params_.gravity, p_.velocity.data(), p_.angular_velocity.data(),
                   p_.position.data(), p_.force.data(), p_.torque.data(), p_.mass.data(), p_.inv_mass.data(),
                   p_.inv_inertia.data(), built_at_.data(), live.at, filter ? live.filter : live.allow, moved);
    }, need);
    pending = false;
    if (filter && (need & 2)) {
      need &= 1;  // dirty_
      for_ranges(n, [&](std::size_t a, std::size_t b) {
        return check_bounds(a, b, skin_half2, p_.position.data(), built_at_.data(), live.at, live.allow, moved);
      }, need);
    }
    if (need & 2) force_.positions_moved();
    need &= 1;
    if (need) {
      check_health();
      rebuild();  // the spatial sort moves the weights with their particles
    }
    compute_forces(true);  // the sweep has set the forces to the weights
    pending = true;
    time_ += dt;
    ++steps_;
    if (force_.max_overlap() > params_.max_overlap_fraction) {
      closing_kick();
      std::ostringstream os;
      os << "simulation stopped at t = " << time_ << " s (step " << steps_ << "): an overlap reached "
         << force_.max_overlap() << " of a particle radius (limit safety.max_overlap_fraction = "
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
  const ContactEvents ev =
      law_->compute_forces(force_, ForceInputs{p_, pairs_, wall_list_, walls_prepared_, params_, weights_set, grown_,
                                               built_at_.data(), radius_changes_, spent_});
  events_ += ev;
  if (ev.bonds_broken > 0 && !spent_) update_spent();
  if (liquid_.migrating() && ev.bridges_formed + ev.bridges_ruptured > 0) {
    const auto [pair_rules, wall_rules] = law_->migration();
    liquid_.move(*pair_rules, *wall_rules, p_, pairs_, wall_list_);
  }
}

void Simulation::evaluate_forces() {
  if (dirty_) rebuild();
  // The positions may have been set since the last step: the live entries
  // of the force pass are checked as advance() checks them.
  const ForcePass::LiveBounds live = force_.live_bounds(p_.size());
  if (live.at && (check_bounds(0, p_.size(), std::numeric_limits<double>::infinity(), p_.position.data(),
                               built_at_.data(), live.at, live.allow, grown_ - live.grown) &
                  2) != 0)
    force_.positions_moved();
  compute_forces();
}

LiquidTotals Simulation::liquid_totals() const { return liquid_.totals(p_, pairs_, wall_list_); }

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
         bytes(built_at_) + bytes(keep_) + bytes(walls_prepared_) + force_.memory_bytes();
}

std::vector<double> Simulation::pair_normal_forces() const { return law_->pair_normal_forces(p_, pairs_, params_.dt); }

void Simulation::update_spent() {
  const std::uint32_t flags = law_->spent_without();
  spent_ = false;
  if (!wet_ || flags == 0 || !params_.dry_when_spent) return;
  const auto holds = [flags](const std::vector<ContactHistory>& hs) {
    return std::any_of(hs.begin(), hs.end(), [flags](const ContactHistory& h) { return (h.flags & flags) != 0; });
  };
  spent_ = !holds(pairs_.history) && !holds(wall_list_.history) && !holds(search_.archive_pairs().history) &&
           !holds(search_.archive_walls().history);
}

std::size_t Simulation::count_pairs_with(std::uint32_t flag) const {
  std::size_t c = 0;
  for (const auto& h : pairs_.history) c += h.has(flag) ? 1 : 0;
  return c;
}

}  // namespace wetsilo
