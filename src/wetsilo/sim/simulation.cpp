#include "wetsilo/sim/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "wetsilo/core/constants.hpp"

namespace wetsilo {
namespace {
constexpr double kInvSqrt2 = 0.70710678118654752440;
}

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

Simulation::Simulation(SimulationParams params, AnyModelSet models) : params_(params), models_(std::move(models)) {}

ParticleId Simulation::add_particle(Vec position, double radius, double mass, double inertia_factor) {
  const ParticleId id = next_id_++;
  p_.add(id, position, radius, mass, inertia_factor * mass * radius * radius);
  built_at_.push_back(position);
  dirty_ = true;
  return id;
}

std::size_t Simulation::add_wall(Segment s) {
  walls_.push_back(std::move(s));
  dirty_ = true;
  return walls_.size() - 1;
}

void Simulation::set_wall_active(std::size_t wall, bool active) {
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
  if (!archived_) search_.archive(p_, pairs_, wall_list_);
  archived_ = false;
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
    p_.permute(order);
  }
  search_.build(p_, walls_, {params_.skin, pair_reach, wall_reach}, pairs_, wall_list_);
  built_at_ = p_.position;
  ++builds_;
  dirty_ = false;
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

void Simulation::step() {
  const double dt = params_.dt;
  const double half = 0.5 * dt;
  const double skin_half2 = 0.25 * params_.skin * params_.skin;
  bool need = dirty_;
  const std::size_t n = p_.size();
  for (std::size_t i = 0; i < n; ++i) {
    p_.velocity[i] += (half * p_.inv_mass[i]) * p_.force[i];
    p_.angular_velocity[i] += half * p_.inv_inertia[i] * p_.torque[i];
    p_.position[i] += dt * p_.velocity[i];
    // Written so that a NaN displacement also triggers a rebuild (and the check).
    if (!(norm2(p_.position[i] - built_at_[i]) <= skin_half2)) need = true;
  }
  if (need) {
    check_health();
    rebuild();
  }
  compute_forces();
  for (std::size_t i = 0; i < p_.size(); ++i) {
    p_.velocity[i] += (half * p_.inv_mass[i]) * p_.force[i];
    p_.angular_velocity[i] += half * p_.inv_inertia[i] * p_.torque[i];
  }
  time_ += dt;
  ++steps_;
  if (max_overlap_ > params_.max_overlap_fraction) {
    std::ostringstream os;
    os << "simulation stopped at t = " << time_ << " s (step " << steps_ << "): an overlap reached "
       << max_overlap_ << " of a particle radius (limit safety.max_overlap_fraction = "
       << params_.max_overlap_fraction << "); the contact is too soft for the load or the time step too large";
    throw SimulationError(os.str());
  }
}

void Simulation::compute_forces() {
  std::visit([&](const auto& m) { compute_forces_with(m); }, models_);
}

template <class M>
void Simulation::compute_forces_with(const ModelSet<M>& models) {
  const std::size_t n = p_.size();
  const Vec g = params_.gravity;
  for (std::size_t i = 0; i < n; ++i) {
    p_.force[i] = p_.mass[i] * g;
    p_.torque[i] = 0.0;
  }
  const double dt = params_.dt;
  // Local copies: the compiler then knows the stores below leave them alone
  // and hoists their derived constants out of the loop.
  const M pm = models.particle;
  const M wm = models.wall;
  const double pair_reach = pm.reach();
  const double wall_reach = wm.reach();
  double max_ov = 0.0;
  ContactEvents ev;

  for (std::size_t i = 0; i < n; ++i) {
    const Vec xi = p_.position[i];
    const double ri = p_.radius[i];
    for (std::uint32_t k = pairs_.first[i]; k < pairs_.first[i + 1]; ++k) {
      const std::uint32_t j = pairs_.partner[k];
      ContactHistory& h = pairs_.history[k];
      const Vec dx = p_.position[j] - xi;
      const double d2 = norm2(dx);
      const double sum_r = ri + p_.radius[j];
      const double cut = sum_r + pair_reach;
      if (d2 >= cut * cut && h.flags == 0) {
        h.shear = {};
        pairs_.normal_force[k] = 0.0;
        continue;
      }
      const double d = std::sqrt(d2);
      ContactGeometry geo;
      geo.normal = dx / d;
      geo.gap = d - sum_r;
      geo.radius_i = ri;
      geo.radius_j = p_.radius[j];
      const double mi = p_.mass[i], mj = p_.mass[j];
      geo.mass_eff = mi * mj / (mi + mj);
      geo.mass_eff_root = mi == mj ? kInvSqrt2 * p_.sqrt_mass[i] : std::sqrt(geo.mass_eff);
      geo.velocity = (p_.velocity[i] + cross(p_.angular_velocity[i], ri * geo.normal)) -
                     (p_.velocity[j] + cross(p_.angular_velocity[j], -p_.radius[j] * geo.normal));
      geo.dt = dt;
      const ContactForce cf = pm.force(geo, h, ev);
      const Vec f = cf.tangential - cf.normal * geo.normal;  // on i
      p_.force[i] += f;
      p_.force[j] -= f;
      const double t = cross(geo.normal, cf.tangential);
      p_.torque[i] += ri * t;
      p_.torque[j] += p_.radius[j] * t;
      pairs_.normal_force[k] = cf.normal;
      max_ov = std::max(max_ov, -geo.gap / std::min(ri, p_.radius[j]));
    }
    for (std::uint32_t k = wall_list_.first[i]; k < wall_list_.first[i + 1]; ++k) {
      const Segment& w = walls_[wall_list_.partner[k]];
      ContactHistory& h = wall_list_.history[k];
      const SegmentClosest2 c = closest_on_segment2(w, xi);
      const double cut = ri + wall_reach;
      if ((c.distance2 >= cut * cut && h.flags == 0) || !std::isfinite(c.distance2) || c.distance2 <= 0.0) {
        h.shear = {};
        wall_list_.normal_force[k] = 0.0;
        wall_list_.force[k] = {};
        continue;
      }
      const double dist = std::sqrt(c.distance2);
      ContactGeometry geo;
      geo.normal = (c.point - xi) / dist;
      geo.gap = dist - ri;
      geo.radius_i = ri;
      geo.radius_j = 0.0;
      geo.mass_eff = p_.mass[i];
      geo.mass_eff_root = p_.sqrt_mass[i];
      geo.velocity = p_.velocity[i] + cross(p_.angular_velocity[i], ri * geo.normal);
      geo.dt = dt;
      const ContactForce cf = wm.force(geo, h, ev);
      const Vec f = cf.tangential - cf.normal * geo.normal;
      p_.force[i] += f;
      p_.torque[i] += ri * cross(geo.normal, cf.tangential);
      wall_list_.force[k] = f;
      wall_list_.normal_force[k] = cf.normal;
      wall_list_.point[k] = c.point;
      max_ov = std::max(max_ov, -geo.gap / ri);
    }
  }
  max_overlap_ = max_ov;
  events_ += ev;
}

double Simulation::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i)
    e += 0.5 * p_.mass[i] * norm2(p_.velocity[i]) +
         0.5 * p_.angular_velocity[i] * p_.angular_velocity[i] / p_.inv_inertia[i];
  return e;
}

std::size_t Simulation::count_pairs_with(std::uint32_t flag) const {
  std::size_t c = 0;
  for (const auto& h : pairs_.history) c += h.has(flag) ? 1 : 0;
  return c;
}

}  // namespace wetsilo
