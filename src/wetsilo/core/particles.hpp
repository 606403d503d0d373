// Particle state as a structure of arrays: one vector per quantity, indexed by
// the particle's current slot. Slots change (removal compacts, spatial sorting
// permutes); `id` is the stable identity that contact histories are keyed by.
#pragma once

#include <cstddef>
#include <cmath>
#include <cstdint>
#include <vector>

#include "wetsilo/core/vec.hpp"

namespace wetsilo {

using ParticleId = std::uint32_t;

struct Particles {
  std::vector<ParticleId> id;
  std::vector<Vec> position;
  std::vector<Vec> velocity;
  std::vector<Vec> force;
  std::vector<Spin> angular_velocity;
  std::vector<Spin> torque;
  std::vector<double> radius;
  std::vector<double> mass;
  std::vector<double> inv_mass;
  std::vector<double> inv_inertia;
  std::vector<double> sqrt_mass;  ///< sqrt(m), for the dashpots
  std::vector<double> liquid;     ///< liquid film volume (m^3); used by liquid migration only

  [[nodiscard]] std::size_t size() const { return id.size(); }
  [[nodiscard]] bool empty() const { return id.empty(); }

  void add(ParticleId pid, Vec pos, double r, double m, double inertia) {
    id.push_back(pid);
    position.push_back(pos);
    velocity.push_back({});
    force.push_back({});
    angular_velocity.push_back({});
    torque.push_back({});
    radius.push_back(r);
    mass.push_back(m);
    inv_mass.push_back(1.0 / m);
    inv_inertia.push_back(1.0 / inertia);
    sqrt_mass.push_back(std::sqrt(m));
    liquid.push_back(0.0);
  }
  /// Bytes held by the arrays (capacity).
  [[nodiscard]] std::size_t memory_bytes() const;

  /// Keeps the particles for which keep[i] is true, in their order. With
  /// threads > 1 the arrays are shared out to threads (each array whole:
  /// the same result).
  void compact(const std::vector<char>& keep, int threads = 1);
  /// Reorders slots: new slot k holds old slot order[k]. Threads as compact.
  void permute(const std::vector<std::size_t>& order, int threads = 1);
};

}  // namespace wetsilo
