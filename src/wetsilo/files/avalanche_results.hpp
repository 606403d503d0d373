// The files of an avalanche run (docs/avalanches.md): avalanches.csv and the
// "avalanches" object of summary.json; the row format is shared with an
// avalanche study's avalanches.csv (study/avalanche_study.cpp), which puts
// condition, xi and trial before it.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "wetsilo/silo/avalanche.hpp"

namespace wetsilo {

/// The columns of one avalanche, as avalanches.csv names them.
inline constexpr std::string_view avalanche_fields_header =
    "index,size,size_kg,start_s,duration_s,time_to_clog_s,arch_size,arch_span_m,unclog_attempts,longest_pause_s";
inline constexpr std::size_t avalanche_field_count = 10;

/// One avalanche's fields, comma-separated, no newline; numbers in shortest
/// round-trip form, so that avalanche_from_fields reads back the same bits.
std::string avalanche_fields(const AvalancheRecord& a);
/// The record from its avalanche_field_count text fields; nullopt if one is not a number of its kind.
std::optional<AvalancheRecord> avalanche_from_fields(const std::vector<std::string_view>& f);

/// One line per avalanche.
std::string avalanches_csv(const AvalancheResult& r);
nlohmann::json avalanches_json(const AvalancheResult& r, const AvalancheSpec& a);

}  // namespace wetsilo
