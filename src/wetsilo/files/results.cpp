#include "wetsilo/files/results.hpp"

#include <fmt/format.h>

namespace wetsilo {

std::string timeseries_csv(const SiloResult& r) {
  std::string out = "time_s,phase,particles_in_silo,discharged_mass_kg,kinetic_energy_j";
  const std::size_t np = r.probes.size();
  for (std::size_t k = 0; k < np; ++k) out += fmt::format(",p{}_pa", k + 1);
  out += ",bridges,bonds,bridges_formed,bridges_ruptured,bonds_broken";
  out += r.liquid_migration ? ",liquid_films_m3,liquid_bridges_m3\n" : "\n";
  for (const TimeseriesRow& row : r.rows) {
    out += fmt::format("{:.6f},{},{},{},{}", row.time, phase_name(row.phase), row.particles_in_silo,
                       row.discharged_mass, row.kinetic_energy);
    for (std::size_t k = 0; k < np; ++k) out += fmt::format(",{}", k < row.pressure.size() ? row.pressure[k] : 0.0);
    out += fmt::format(",{},{},{},{},{}", row.bridges, row.bonds, row.bridges_formed, row.bridges_ruptured,
                       row.bonds_broken);
    out += r.liquid_migration ? fmt::format(",{},{}\n", row.liquid_films, row.liquid_bridges) : "\n";
  }
  return out;
}

nlohmann::json summary_json(const SiloResult& r, const SiloSpec& spec) {
  using nlohmann::json;
  json j;
  j["outcome"] = r.outcome;
  j["seed"] = spec.seed;
  j["contact_model"] = spec.contact.model;
  j["particles"] = r.particles;
  j["mean_radius_m"] = r.mean_radius;
  j["xi"] = r.xi;
  j["outlet_width_m"] = spec.geometry.outlet_width;
  j["dt_s"] = r.dt;
  j["fill_end_time_s"] = r.fill_end_time;
  j["gate_open_time_s"] = r.gate_open_time;
  j["settled"] = r.settled;
  j["settled_ke_per_particle_j"] = r.settled_ke_per_particle;
  j["fill_height_m"] = r.fill_height;
  j["settled_porosity"] = r.settled_porosity;
  j["particles_discharged"] = r.discharged;
  j["discharged_mass_kg"] = r.discharged_mass;
  j["discharge_time_s"] = r.discharge_time;
  j["discharge_time_definition"] = "from the gate opening to the removal of the last particle, discharge.removal_depth below the outlet";
  j["silo_empty_time_s"] = r.empty_time ? json(*r.empty_time) : json(nullptr);
  j["flow_rate_kg_per_s"] = r.flow_rate ? json(*r.flow_rate) : json(nullptr);
  j["flow_rate_window"] = "least-squares slope of discharged mass vs time between 20% and 80% of the discharged mass";
  j["arch_size"] = r.arch.particles.size();
  j["arch_particle_ids"] = r.arch.particles;
  json probes = json::array();
  for (std::size_t k = 0; k < r.probes.size(); ++k) {
    const ProbeSummary& p = r.probes[k];
    probes.push_back({{"probe", k + 1},
                      {"arc_start_m", p.start},
                      {"arc_end_m", p.end},
                      {"x_m", p.point.x},
                      {"y_m", p.point.y},
                      {"peak_pa", p.peak},
                      {"peak_time_s", p.peak_time},
                      {"peak_phase", phase_name(p.peak_phase)}});
  }
  j["probes"] = probes;
  j["bridges"] = {{"alive_at_end", r.bridges_end},
                  {"formed", r.events.bridges_formed},
                  {"ruptured", r.events.bridges_ruptured}};
  j["bonds"] = {{"intact_at_end", r.bonds_end}, {"broken", r.events.bonds_broken}};
  if (r.liquid_migration) {
    const LiquidTotals& l = r.liquid;
    j["liquid"] = {{"films_m3", l.films},
                   {"bridges_m3", l.bridges},
                   {"removed_m3", l.removed},
                   {"added_m3", l.added},
                   {"imbalance_relative", l.added > 0.0 ? (l.total() - l.added) / l.added : 0.0}};
  }
  j["steps"] = r.steps;
  j["list_builds"] = r.list_builds;
  j["particle_steps"] = r.particle_steps;
  j["wall_time_s"] = r.wall_seconds;
  j["particle_steps_per_s"] = r.particle_steps_per_s;
  const auto cost = [](const PhaseCost& c) {
    return nlohmann::json{{"cpu_s", c.cpu_s},
                          {"simulated_s", c.simulated_s},
                          {"particle_steps", c.particle_steps},
                          {"particle_steps_per_cpu_s", c.cpu_s > 0.0 ? c.particle_steps / c.cpu_s : 0.0}};
  };
  j["cost_by_phase"] = {{"filling", cost(r.costs.filling)},
                        {"settling", cost(r.costs.settling)},
                        {"discharge", cost(r.costs.discharge)},
                        {"after_last_exit", cost(r.costs.after_last_exit)},
                        {"outputs_cpu_s", r.costs.outputs_cpu_s},
                        {"definition", "CPU seconds of the experiment's thread, simulated seconds and particle-steps "
                                       "of each stretch: filling, settling, discharge (gate opening to the last exit), "
                                       "after the last exit (a jam's quiet window); what the run's pictures, frames, "
                                       "checkpoints and progress lines took is in none of them but in outputs_cpu_s; "
                                       "a resumed run counts only its own process"}};
  return j;
}

}  // namespace wetsilo
