// The files of one silo run: timeseries.csv, summary.json (docs/physics.md §5).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "wetsilo/silo/experiment.hpp"
#include "wetsilo/silo/spec.hpp"

namespace wetsilo {

std::string timeseries_csv(const SiloResult& r);
nlohmann::json summary_json(const SiloResult& r, const SiloSpec& spec);

}  // namespace wetsilo
