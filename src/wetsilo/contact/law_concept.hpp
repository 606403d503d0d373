// What a cohesion law provides (docs/architecture.md, "Adding a cohesion law"). The
// engine's registry (sim/laws.cpp) accepts any type that satisfies it; a law
// names itself, lists and reads its own parameters, and gives the pipeline
// (contact/pipeline.hpp) its reach, its per-contact update and its failure.
#pragma once

#include <concepts>
#include <cstdint>
#include <span>
#include <string_view>

#include "wetsilo/contact/geometry.hpp"
#include "wetsilo/contact/history.hpp"
#include "wetsilo/contact/law_params.hpp"
#include "wetsilo/contact/laws/cohesion.hpp"

namespace wetsilo {

template <class L>
concept CohesionLaw = std::copy_constructible<L> &&
                      requires(L& law, const L& c, LawParams& p, const ContactGeometry& g, ContactHistory& h,
                               ContactEvents& ev) {
                        { L::keyword } -> std::convertible_to<std::string_view>;     // contact.model = "..."
                        { L::description } -> std::convertible_to<std::string_view>; // one line, with its source
                        { L::wet } -> std::convertible_to<bool>;  // acts only once wetting starts
                        { std::span<const LawKey>(L::keys) };      // the contact.* keys it may read
                        { L::read(p) } -> std::same_as<L>;         // reads and checks them
                        { c.reach(1.0) } -> std::same_as<double>;  // largest gap it acts at (k_n given)
                        { c.update(g, h, ev) } -> std::same_as<Cohesion>;
                        { c.breaks(0.0, 0.0, h, ev) } -> std::same_as<bool>;
                        law.active = true;  // wetting switches it on
                      };

/// Optional traits, with the defaults a law that does not state them gets.
template <class L>
constexpr bool bonds_at_wetting_v = [] {
  if constexpr (requires { L::bonds_at_wetting; })
    return bool{L::bonds_at_wetting};
  else
    return false;
}();
/// True when the law is the dry law, bit for bit, until wetting starts:
/// while `active` is false its update() returns {} and sets no flag, and no
/// flag it reads can exist, as only wetting makes them. The engine then
/// evaluates the dry law before wetting (sim/law_engine_impl.hpp), at the dry
/// law's cost. A law that does not say: false (its own law throughout).
template <class L>
constexpr bool dry_until_wet_v = [] {
  if constexpr (requires { L::dry_until_wet; })
    return bool{L::dry_until_wet};
  else
    return false;
}();
/// True when the law, once wetting has started, is the dry law bit for bit
/// while no history holds one of its live_flags and it makes none
/// (makes_flags() false): a bond law whose bonds have all broken and that
/// bonds no new contacts. The engine then evaluates the dry law
/// (sim/law_engine_impl.hpp, Simulation's cohesion_spent()). A law that
/// does not say: false.
template <class L>
constexpr bool dry_when_unflagged_v = [] {
  if constexpr (requires { L::dry_when_unflagged; })
    return bool{L::dry_when_unflagged};
  else
    return false;
}();
template <class L>
constexpr std::uint32_t drawn_flag_v = [] {
  if constexpr (requires { L::drawn_flag; })
    return std::uint32_t{L::drawn_flag};
  else
    return std::uint32_t{0};
}();
template <class L>
constexpr std::string_view drawn_name_v = [] {
  if constexpr (requires { L::drawn_name; })
    return std::string_view{L::drawn_name};
  else
    return std::string_view{};
}();

}  // namespace wetsilo
