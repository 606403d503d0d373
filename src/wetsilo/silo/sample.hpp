// Sample generation (SPEC section 4): N disks with radii uniform in
// [radius_min, radius_max] (equal bounds: monodisperse), placed at random
// without overlap in the silo interior above the gate, filling from the
// bottom a region tall enough to hold them at `generation_packing` area
// fraction. Random sequential addition reaches ~0.547 at most, so the loose
// fraction must stay well below (default 0.35, as the LAMMPS reference).
// The region grows when placement stalls.
#pragma once

#include <vector>

#include "wetsilo/core/rng.hpp"
#include "wetsilo/core/vec.hpp"
#include "wetsilo/silo/geometry.hpp"
#include "wetsilo/silo/spec.hpp"

namespace wetsilo {

struct Disk {
  Vec position;
  double radius;
};

/// Throws std::runtime_error if the disks cannot be placed below the silo top.
std::vector<Disk> generate_sample(const SiloGeometry& silo, const SampleSpec& spec, Rng& rng);

}  // namespace wetsilo
