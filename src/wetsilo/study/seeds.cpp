#include "wetsilo/study/seeds.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "wetsilo/core/rng.hpp"

namespace wetsilo {

std::uint64_t quantize_xi(double xi) {
  if (!std::isfinite(xi) || std::fabs(xi) >= 9e9) {
    throw std::invalid_argument(fmt::format("xi = {} cannot seed a trial: it must be finite and |xi| < 9e9", xi));
  }
  const long long q = std::llround(xi * 1e9);
  return static_cast<std::uint64_t>(q);
}

std::uint64_t derive_trial_seed(std::uint64_t base_seed, std::string_view condition_name, double xi,
                                std::size_t trial) {
  std::uint64_t s = mix_seed(base_seed, fnv1a_64(condition_name));
  s = mix_seed(s, quantize_xi(xi));
  return mix_seed(s, static_cast<std::uint64_t>(trial));
}

}  // namespace wetsilo
