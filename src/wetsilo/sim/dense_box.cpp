#include "wetsilo/sim/dense_box.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "wetsilo/core/constants.hpp"
#include "wetsilo/core/rng.hpp"

namespace wetsilo {

Simulation make_dense_box(const DenseBoxSpec& spec) {
  const double r = spec.radius;
  const double pitch = 1.99 * r * (1.0 + spec.spread);
  const std::size_t side = spec.columns > 0
                               ? spec.columns
                               : static_cast<std::size_t>(std::ceil(std::sqrt(static_cast<double>(spec.count))));
  const double rmin = r * (1.0 - spec.spread);
  const double density = 2000.0, thickness = 2.0 * r;
  const double mmin = density * kPi * rmin * rmin * thickness;
  SimulationParams p;
  p.dt = contact_period(0.5 * mmin, spec.contact.particle.normal_stiffness) / 50.0;
  p.skin = 0.5 * r;
  p.threads = spec.threads;
  p.force_block = spec.force_block;
  p.max_force_blocks = spec.max_force_blocks;
  p.force_way = spec.force_way;
  p.screen_entries = spec.screen_entries;
  p.screen_max_in_reach = spec.screen_max_in_reach;
  Simulation sim(p, make_law(spec.contact));
  Rng rng(spec.seed);
  std::vector<std::size_t> site(spec.count);
  for (std::size_t k = 0; k < spec.count; ++k) site[k] = k;
  if (spec.shuffle_ids)
    for (std::size_t k = spec.count; k > 1; --k)
      std::swap(site[k - 1], site[static_cast<std::size_t>(rng.uniform(0.0, static_cast<double>(k))) % k]);
  for (std::size_t q = 0; q < spec.count; ++q) {
    const std::size_t k = site[q];
    const double x = (static_cast<double>(k % side) + 0.5) * pitch;
    const double ri = rng.uniform(rmin, r * (1.0 + spec.spread));
    // A single row sits on the floor with a small overlap.
    const double y = spec.columns >= spec.count ? 0.99 * ri : (static_cast<double>(k / side) + 0.5) * pitch;
    const ParticleId id = sim.add_particle({x, y}, ri, density * kPi * ri * ri * thickness, 0.5);
    const double a = rng.uniform(0.0, 2.0 * kPi), s = spec.speed * std::sqrt(rng.uniform());
    sim.particles().velocity[id] = {s * std::cos(a), s * std::sin(a)};
  }
  const double w = static_cast<double>(side) * pitch;
  const double h = static_cast<double>((spec.count + side - 1) / side) * pitch;
  const std::size_t nf = std::max<std::size_t>(spec.floor_segments, 1);
  for (std::size_t s = 0; s < nf; ++s)
    sim.add_wall({{w * static_cast<double>(s) / static_cast<double>(nf), 0.0},
                  {w * static_cast<double>(s + 1) / static_cast<double>(nf), 0.0}, true, true, true, "floor"});
  sim.add_wall({{0.0, 0.0}, {0.0, 2.0 * h}, true, true, true, "left"});
  sim.add_wall({{w, 0.0}, {w, 2.0 * h}, true, true, true, "right"});
  sim.add_wall({{0.0, 2.0 * h}, {w, 2.0 * h}, true, true, true, "lid"});
  return sim;
}

}  // namespace wetsilo
