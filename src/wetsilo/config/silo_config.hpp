// The silo experiment's config keys: reads, validates and resolves them into
// a SiloSpec (docs/physics.md §7: every error names the key, the value and what is allowed).
#pragma once

#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/silo/spec.hpp"

namespace wetsilo {

/// Reads every silo key from `r` (recording defaults in r.resolved()).
/// Does not call r.finish(), so callers can read more keys (e.g. a study's).
SiloSpec read_silo_spec(ConfigReader& r);

}  // namespace wetsilo
