// Per-trial seeds (docs/physics.md §6): derived from (base seed, condition, xi, trial)
// alone, so any single trial can be re-run by itself and gives the same run,
// whatever the order, job count or rank count of the study that first ran it.
//
// Stability contract (tests/unit/test_study_seeds.cpp holds a table):
//   h    = fnv1a_64(condition_name)                      (bytes of the name)
//   q    = llround(xi * 1e9) as a two's-complement uint64 (xi fixed to 1e-9,
//          so 2.9999999999 and 3.0 computed two ways give the same seed, and
//          -0.0 == 0.0; the product xi*1e9 is one correctly rounded IEEE
//          operation, identical on every conforming platform)
//   seed = mix_seed(mix_seed(mix_seed(base_seed, h), q), trial)
// Only integer arithmetic after the single rounding: no dependence on the
// compiler, the standard library or the CPU.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace wetsilo {

/// FNV-1a, 64 bit (offset basis 0xcbf29ce484222325, prime 0x100000001b3).
constexpr std::uint64_t fnv1a_64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : bytes) {
    h ^= static_cast<std::uint64_t>(static_cast<unsigned char>(c));
    h *= 0x100000001b3ULL;
  }
  return h;
}

/// xi in units of 1e-9, as above. Throws std::invalid_argument for a
/// non-finite xi or |xi| >= 9e9 (outside the int64 range after scaling).
std::uint64_t quantize_xi(double xi);

std::uint64_t derive_trial_seed(std::uint64_t base_seed, std::string_view condition_name, double xi, std::size_t trial);

}  // namespace wetsilo
