// The [avalanche] table of a silo config (docs/avalanches.md): read and
// checked against the silo keys, every error naming the key, the value and
// what is allowed.
#pragma once

#include <optional>

#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/silo/avalanche.hpp"
#include "wetsilo/silo/spec.hpp"

namespace wetsilo {

/// The avalanche keys, or nullopt when the config has no [avalanche] table.
/// Call after read_silo_spec(r): the checks use the silo's values, and
/// spec.discharge.max_time becomes avalanche.max_time.
std::optional<AvalancheSpec> read_avalanche_spec(ConfigReader& r, SiloSpec& spec);

}  // namespace wetsilo
