// Sample generation (docs/physics.md §4): N disks with radii uniform in
// [radius_min, radius_max] (equal bounds: monodisperse), placed at random
// without overlap in the silo interior above the gate, filling from the
// bottom a region tall enough to hold them at `generation_packing` area
// fraction. Random sequential addition reaches ~0.547 at most, so the loose
// fraction must stay well below (default 0.35, as the LAMMPS reference).
// The region grows when placement stalls.
//
// generation = "expansion" (PFC's radius expansion, the paper's way): the
// region is the one the full-size disks fill at expansion_porosity, and the
// disks are placed in it at radii scaled by expansion_scale() (so that they
// fill it at generation_packing); the experiment then grows them in place
// (silo/experiment.cpp) and the overlaps relax: no fall from a loose cloud.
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

/// The radii of the placement over the drawn radii: 1 for fall,
/// sqrt(generation_packing / (1 - expansion_porosity)) for expansion.
double expansion_scale(const SampleSpec& spec);

/// The disks with their drawn (full) radii, placed without overlap at
/// expansion_scale() times those radii. Throws std::runtime_error if they
/// cannot be placed below the silo top.
std::vector<Disk> generate_sample(const SiloGeometry& silo, const SampleSpec& spec, Rng& rng);

}  // namespace wetsilo
