// The files of an avalanche run (docs/avalanches.md): avalanches.csv and the
// "avalanches" object of summary.json.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "wetsilo/silo/avalanche.hpp"

namespace wetsilo {

/// One line per avalanche; numbers in shortest round-trip form.
std::string avalanches_csv(const AvalancheResult& r);
nlohmann::json avalanches_json(const AvalancheResult& r, const AvalancheSpec& a);

}  // namespace wetsilo
