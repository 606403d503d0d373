#include "wetsilo/config/avalanche_config.hpp"

#include <fmt/format.h>

namespace wetsilo {

std::optional<AvalancheSpec> read_avalanche_spec(ConfigReader& r, SiloSpec& spec) {
  if (!r.has("avalanche")) return std::nullopt;
  AvalancheSpec a;
  a.count = static_cast<std::size_t>(r.get_int("avalanche.count", 30, Range::closed(1, 1e6)));
  a.max_time = r.get_double("avalanche.max_time", 120.0, Range::positive(), "s after the gate opens");
  if (r.has("discharge.max_time"))
    ConfigReader::fail("discharge.max_time", format_number(spec.discharge.max_time),
                       "no value with [avalanche] (the run lasts avalanche.max_time)");
  if (!(a.max_time > spec.jam.quiet_time))
    ConfigReader::fail("avalanche.max_time", format_number(a.max_time),
                       fmt::format("a value > jam.quiet_time = {} s (a clog is seen only after it)",
                                   format_number(spec.jam.quiet_time)));
  spec.discharge.max_time = a.max_time;
  r.record("discharge.max_time", a.max_time);
  // Why "kick" is the default: docs/avalanches.md, "Breaking the arch".
  a.unclog = r.get_choice("avalanche.unclog", "kick", {"kick", "remove_lowest"});
  if (a.unclog == "kick") {
    a.kick_speed = r.get_double("avalanche.kick_speed", 0.3, {0.0, 10.0, true, false}, "m/s");
    a.kick_radius = r.get_double("avalanche.kick_radius", 4.0 * spec.sample.radius_max,
                                 Range::closed(0.0, 0.5 * spec.geometry.width), "m from an arch particle's centre");
  } else {
    for (const char* key : {"avalanche.kick_speed", "avalanche.kick_radius"})
      if (r.has(key))
        throw ConfigError(fmt::format("config error: {} is set but avalanche.unclog = \"{}\" does not use it "
                                      "(only avalanche.unclog = \"kick\")",
                                      key, a.unclog));
  }
  a.fit_min_size = static_cast<std::size_t>(r.get_int("avalanche.fit_min_size", 0, Range::closed(0, 1e9)));
  return a;
}

}  // namespace wetsilo
