// Small silos for tests: a TOML snippet through the real config path.
#pragma once

#include <string>

#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/config/silo_config.hpp"

namespace wetsilo::testing {

/// A 150-disk silo (W = 5 cm) with outlet xi = D / 2R; `extra` is appended TOML.
inline std::string small_silo_toml(double xi, int seed, const std::string& extra = "") {
  return "seed = " + std::to_string(seed) +
         "\n[silo]\nheight = 0.15\nwidth = 0.05\nhopper_angle_deg = 60.0\noutlet_width = " +
         std::to_string(xi * 2e-3) + "\n[sample]\ncount = 150\nradius_min = 0.001\nradius_max = 0.001\n" + extra;
}

inline SiloSpec spec_from_toml(const std::string& text) {
  ConfigReader r(parse_config_text(text, "test.toml"));
  SiloSpec s = read_silo_spec(r);
  r.finish();
  return s;
}

}  // namespace wetsilo::testing
