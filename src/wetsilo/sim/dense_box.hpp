// A dense 2D packing of n disks in a closed box: the standard system of the
// benchmarks and of the thread-determinism test. Disks (radius R(1 +- spread),
// density 2000 kg/m^3, disc thickness 2R_mean) sit on a square lattice of
// pitch 1.99 R_max, so that the largest neighbours overlap slightly, with random
// velocities of up to `speed` m/s, inside four walls.
#pragma once

#include <cstddef>
#include <cstdint>

#include "wetsilo/contact/models.hpp"
#include "wetsilo/sim/simulation.hpp"

namespace wetsilo {

struct DenseBoxSpec {
  std::size_t count = 1000;
  double radius = 1e-3;  ///< mean radius (m)
  double spread = 0.2;   ///< radii uniform in R (1 - spread, 1 + spread)
  double speed = 0.2;    ///< initial velocities uniform in a disk of this radius (m/s)
  std::uint64_t seed = 1;
  int threads = 1;
  int force_block = 4096;  ///< SimulationParams::force_block
  int max_force_blocks = SimulationParams{}.max_force_blocks;  ///< SimulationParams::max_force_blocks
  ForceWay force_way = ForceWay::automatic;                           ///< SimulationParams::force_way
  std::size_t screen_entries = SimulationParams{}.screen_entries;      ///< SimulationParams::screen_entries
  double screen_max_in_reach = SimulationParams{}.screen_max_in_reach;  ///< SimulationParams::screen_max_in_reach
  /// Fill the lattice sites in a random order, so that particle ids (and so
  /// which particle of a pair owns its entry) have nothing to do with where
  /// the particles are: list entries then point to lower and higher slots.
  bool shuffle_ids = false;
  /// Floor made of this many segments (the wall kernel's load); >= 1.
  std::size_t floor_segments = 1;
  /// Disks per lattice row; 0: a square block. count = columns gives one
  /// row resting on the floor, every disk touching it.
  std::size_t columns = 0;
  ContactSpec contact;  ///< model "dry" by default
};

/// Builds the box; the time step is 1/50 of the contact period of the
/// smallest pair. The simulation is not initialised.
Simulation make_dense_box(const DenseBoxSpec& spec);

}  // namespace wetsilo
