#include "wetsilo/silo/sample.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "wetsilo/core/constants.hpp"

namespace wetsilo {

double expansion_scale(const SampleSpec& spec) {
  if (spec.generation != "expansion") return 1.0;
  return std::sqrt(spec.generation_packing / (1.0 - spec.expansion_porosity));
}

std::vector<Disk> generate_sample(const SiloGeometry& silo, const SampleSpec& spec, Rng& rng) {
  std::vector<double> radii(spec.count);
  double area = 0.0;
  for (double& r : radii) {
    r = spec.radius_min == spec.radius_max ? spec.radius_min : rng.uniform(spec.radius_min, spec.radius_max);
    area += kPi * r * r;
  }
  // Placement radii: scale * r (1 for fall: the same operations as before).
  const double scale = expansion_scale(spec);
  const double gap = spec.generation_gap * spec.radius_min;
  double top = silo.height_for_area(area * (scale * scale) / spec.generation_packing);

  // Uniform grid for overlap checks; cell >= largest diameter + gap.
  const double cell = 2.0 * spec.radius_max + gap;
  const double x0 = -0.5 * silo.width;
  const auto nx = static_cast<long>(std::ceil(silo.width / cell)) + 1;
  const auto ny = static_cast<long>(std::ceil(silo.height / cell)) + 1;
  std::vector<std::vector<std::uint32_t>> grid(static_cast<std::size_t>(nx * ny));
  const auto cell_of = [&](Vec p) {
    const long cx = std::clamp(static_cast<long>((p.x - x0) / cell), 0L, nx - 1);
    const long cy = std::clamp(static_cast<long>(p.y / cell), 0L, ny - 1);
    return std::pair{cx, cy};
  };

  std::vector<Disk> disks;
  disks.reserve(spec.count);
  constexpr int kTriesBeforeGrowing = 20000;
  for (const double drawn : radii) {
    const double r = drawn * scale;
    int tries = 0;
    for (;;) {
      if (++tries > kTriesBeforeGrowing) {
        tries = 0;
        if (top < silo.height) {
          top = std::min(silo.height, top * 1.05 + cell);
          continue;
        }
        throw std::runtime_error(fmt::format(
            "sample generation: {} disks (area {:.4g} m^2) do not fit in the silo at the loose packing {} "
            "(interior area {:.4g} m^2); lower sample.count or sample.radius_max, or raise silo.height",
            spec.count, area, spec.generation_packing, silo.area_below(silo.height)));
      }
      const Vec p{rng.uniform(-0.5 * silo.width, 0.5 * silo.width), rng.uniform(0.0, top)};
      if (p.y + r > top) continue;
      if (silo.clearance(p) < r + gap) continue;
      const auto [cx, cy] = cell_of(p);
      bool free = true;
      for (long oy = std::max(cy - 1, 0L); free && oy <= std::min(cy + 1, ny - 1); ++oy)
        for (long ox = std::max(cx - 1, 0L); free && ox <= std::min(cx + 1, nx - 1); ++ox)
          for (std::uint32_t k : grid[static_cast<std::size_t>(oy * nx + ox)]) {
            const double lim = r + disks[k].radius * scale + gap;
            if (norm2(disks[k].position - p) < lim * lim) {
              free = false;
              break;
            }
          }
      if (!free) continue;
      grid[static_cast<std::size_t>(cy * nx + cx)].push_back(static_cast<std::uint32_t>(disks.size()));
      disks.push_back({p, drawn});
      break;
    }
  }
  return disks;
}

}  // namespace wetsilo
