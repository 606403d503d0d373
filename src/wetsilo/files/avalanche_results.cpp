#include "wetsilo/files/avalanche_results.hpp"

#include <fmt/format.h>

#include "wetsilo/core/text.hpp"

namespace wetsilo {

std::string avalanche_fields(const AvalancheRecord& a) {
  return fmt::format("{},{},{},{},{},{},{},{},{},{}", a.index, a.size, a.mass, a.start, a.duration, a.time_to_clog,
                     a.arch_size, a.arch_span, a.unclog_attempts, a.longest_pause);
}

std::optional<AvalancheRecord> avalanche_from_fields(const std::vector<std::string_view>& f) {
  AvalancheRecord a;
  if (f.size() != avalanche_field_count) return std::nullopt;
  if (!(parse_number(f[0], a.index) && parse_number(f[1], a.size) && parse_number(f[2], a.mass) && parse_number(f[3], a.start) &&
        parse_number(f[4], a.duration) && parse_number(f[5], a.time_to_clog) && parse_number(f[6], a.arch_size) &&
        parse_number(f[7], a.arch_span) && parse_number(f[8], a.unclog_attempts) &&
        parse_number(f[9], a.longest_pause)))
    return std::nullopt;
  return a;
}

std::string avalanches_csv(const AvalancheResult& r) {
  std::string s(avalanche_fields_header);
  s += '\n';
  for (const AvalancheRecord& a : r.avalanches) s += avalanche_fields(a) + '\n';
  return s;
}

nlohmann::json avalanches_json(const AvalancheResult& r, const AvalancheSpec& a) {
  const AvalancheStats& st = r.stats;
  const auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  nlohmann::json j;
  j["count"] = st.count;
  j["used_in_statistics"] = st.used;  // the first avalanche starts from the settled packing: left out
  j["mean_size"] = opt(st.mean_size);
  j["mean_size_stderr"] = opt(st.mean_size_stderr);
  j["clog_probability"] = opt(st.clog_probability);
  j["ended_by"] = r.ended_by;
  j["unclog"] = a.unclog;
  j["failed_unclogs"] = r.failed_unclogs;
  j["reinserted"] = r.reinserted;
  j["unfinished_size"] = r.unfinished_size;
  j["unfinished_mass_kg"] = r.unfinished_mass;
  j["particles_min"] = r.particles_min;
  j["particles_max"] = r.particles_max;
  // Side by side: a flowing avalanche must never pause for the quiet time
  // (docs/avalanches.md section 1); the first avalanche is included.
  j["longest_pause_s"] = longest_pause(r.avalanches);
  j["quiet_time_s"] = r.quiet_time;
  if (st.fit) {
    j["exponential_fit"] = {{"min_size", st.fit->min},
                            {"n", st.fit->n},
                            {"rate", st.fit->rate},
                            {"ks_statistic", st.fit->ks_statistic},
                            {"ks_p_value", st.fit->ks_p_value}};
  } else {
    j["exponential_fit"] = nullptr;
  }
  return j;
}

}  // namespace wetsilo
