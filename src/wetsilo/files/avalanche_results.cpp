#include "wetsilo/files/avalanche_results.hpp"

#include <fmt/format.h>

namespace wetsilo {

std::string avalanches_csv(const AvalancheResult& r) {
  std::string s =
      "index,size,size_kg,start_s,duration_s,time_to_clog_s,arch_size,arch_span_m,unclog_attempts\n";
  for (const AvalancheRecord& a : r.avalanches)
    s += fmt::format("{},{},{},{},{},{},{},{},{}\n", a.index, a.size, a.mass, a.start, a.duration, a.time_to_clog,
                     a.arch_size, a.arch_span, a.unclog_attempts);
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
