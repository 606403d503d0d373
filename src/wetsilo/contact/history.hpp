// Per-contact state kept by the engine between steps, one plain value per
// neighbour-list entry, keyed by the stable ids of the pair (or particle and
// wall). No heap object per contact (docs/architecture.md).
//
// The fields are the union of what the laws need; each law documents which it
// uses. Keeping one layout for all laws keeps the storage flat and lets one
// engine loop serve every law.
#pragma once

#include <cstdint>

#include "wetsilo/core/vec.hpp"

namespace wetsilo {

struct ContactHistory {
  Tangent shear{};             ///< tangential spring force (N), in the tangent plane (core/vec.hpp)
  double liquid_volume = 0.0;  ///< bridge volume (m^3) for volume-carrying laws (and liquid migration)
  std::uint32_t flags = 0;

  static constexpr std::uint32_t kBridge = 1u << 0;      ///< a liquid bridge exists
  static constexpr std::uint32_t kBonded = 1u << 1;      ///< an intact contact bond
  static constexpr std::uint32_t kBondBroken = 1u << 2;  ///< a bond that has broken (stays dry)
  static constexpr std::uint32_t kTouched = 1u << 3;     ///< surfaces have touched since the bridge formed
  /// Liquid migration: set by the law in the step a bridge forms or ruptures,
  /// cleared by the engine once it has moved the liquid (after the force pass).
  static constexpr std::uint32_t kBridgeFormedNow = 1u << 4;
  static constexpr std::uint32_t kBridgeRupturedNow = 1u << 5;

  [[nodiscard]] bool has(std::uint32_t f) const { return (flags & f) != 0; }
  void set(std::uint32_t f) { flags |= f; }
  void clear(std::uint32_t f) { flags &= ~f; }
};

/// Counters a law updates through the engine when a bridge forms or ruptures,
/// or a bond breaks (for timeseries and summaries).
struct ContactEvents {
  std::uint64_t bridges_formed = 0;
  std::uint64_t bridges_ruptured = 0;
  std::uint64_t bonds_broken = 0;
  void operator+=(const ContactEvents& o) {
    bridges_formed += o.bridges_formed;
    bridges_ruptured += o.bridges_ruptured;
    bonds_broken += o.bonds_broken;
  }
};

}  // namespace wetsilo
