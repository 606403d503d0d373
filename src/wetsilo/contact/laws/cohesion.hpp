// What a cohesion law tells the contact pipeline for one contact and step.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "wetsilo/contact/law_params.hpp"

namespace wetsilo {

struct Cohesion {
  double adhesion = 0.0;  ///< attractive force (N, >= 0) subtracted from the normal force
  bool bonded = false;    ///< an intact bond: tension allowed, no sliding, spring kept when apart
};

/// Dry contact: no cohesion at all.
struct NoCohesion {
  static constexpr std::string_view keyword = "dry";
  static constexpr std::string_view description = "linear spring-dashpot with Coulomb friction (docs/physics.md §2)";
  static constexpr bool wet = false;  ///< no cohesion: nothing to switch on when wetting starts
  static constexpr std::array<LawKey, 0> keys{};
  static NoCohesion read(LawParams&) { return {}; }
  static constexpr std::uint32_t live_flags = 0;  ///< contact/pipeline.hpp: nothing survives a separation
  bool active = false;  ///< unused; present so that every law can be switched on uniformly
  [[nodiscard]] double reach(double /*normal_stiffness*/) const { return 0.0; }
  template <class G, class H, class E>
  Cohesion update(const G&, H&, E&) const {
    return {};
  }
  template <class H, class E>
  bool breaks(double, double, H&, E&) const {
    return false;
  }
};

}  // namespace wetsilo
