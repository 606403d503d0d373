// Reading disks from a state file, to start from a packing made elsewhere
// (e.g. the LAMMPS reference in bench/peers/reference/init).
//
// Formats: a LAMMPS text dump ("ITEM: TIMESTEP" ... "ITEM: ATOMS id x y
// radius vx vy omegaz", columns found by name; id, x, y, radius needed), or
// plain lines "id x y r [vx vy omega]" with '#' comments. Disks are returned
// in id order.
#pragma once

#include <string>
#include <vector>

#include "wetsilo/silo/spec.hpp"

namespace wetsilo {

/// Throws ConfigError naming `key`, the file and the line on any problem.
std::vector<InitialDisk> read_disk_file(const std::string& path, const std::string& key);

}  // namespace wetsilo
