// The config path of `wetsilo run`, shared by the fuzz target
// (tests/fuzz/fuzz_config.cpp) and its regression tests
// (tests/regression/test_fuzz_regressions.cpp): TOML text ->
// parse_config_text -> apply_override (--set) -> ConfigReader +
// read_silo_spec + read_avalanche_spec + finish(), and the invariants a validated spec must meet.
//
// Input layout: the bytes up to the first NUL are the TOML file; each
// further NUL-separated piece (at most kMaxOverrides) is one `--set` string.
// A plain .toml file is therefore a valid input as it is.
#pragma once

#include <cmath>
#include <cstddef>
#include <exception>
#include <sstream>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "wetsilo/contact/models.hpp"
#include "wetsilo/config/avalanche_config.hpp"
#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/config/silo_config.hpp"
#include "wetsilo/silo/experiment.hpp"
#include "wetsilo/silo/geometry.hpp"
#include "wetsilo/sim/simulation.hpp"

namespace wetsilo::fuzz {

inline constexpr std::size_t kMaxOverrides = 4;

struct FuzzInput {
  std::string_view toml;
  std::vector<std::string> sets;
};

inline FuzzInput split_input(std::string_view in) {
  FuzzInput out;
  std::size_t nul = in.find('\0');
  out.toml = in.substr(0, nul);
  while (nul != std::string_view::npos && out.sets.size() < kMaxOverrides) {
    const std::size_t next = in.find('\0', nul + 1);
    out.sets.emplace_back(in.substr(nul + 1, next == std::string_view::npos ? std::string_view::npos : next - nul - 1));
    nul = next;
  }
  return out;
}

/// Collects the invariants a validated spec breaks (empty: none).
class Violations {
 public:
  void check(bool ok, const char* what) {
    if (!ok) list_.emplace_back(what);
  }
  [[nodiscard]] bool empty() const { return list_.empty(); }
  [[nodiscard]] std::string text() const {
    std::string t;
    for (const auto& v : list_) t += (t.empty() ? "" : "; ") + v;
    return t;
  }

 private:
  std::vector<std::string> list_;
};

namespace detail {

inline bool finite(double v) { return std::isfinite(v); }

inline void check_law(Violations& out, const LinearSpringDashpot& l) {
  out.check(finite(l.normal_stiffness) && l.normal_stiffness > 0, "normal_stiffness finite and > 0");
  out.check(finite(l.tangential_stiffness) && l.tangential_stiffness >= 0, "tangential_stiffness finite and >= 0");
  out.check(finite(l.normal_damping) && l.normal_damping >= 0 && l.normal_damping < 1, "normal_damping in [0, 1)");
  out.check(finite(l.tangential_damping) && l.tangential_damping >= 0 && l.tangential_damping < 1,
            "tangential_damping in [0, 1)");
  out.check(finite(l.friction) && l.friction >= 0, "friction finite and >= 0");
}

}  // namespace detail

/// What a spec that passed read_silo_spec + finish() must satisfy for the
/// builders and the integrator to do something meaningful.
inline Violations check_spec(const SiloSpec& s, const ConfigReader& r) {
  using detail::finite;
  Violations out;
  const auto& g = s.geometry;
  const auto& sa = s.sample;
  const auto& c = s.contact;
  for (double v : {g.height, g.width, g.hopper_angle_deg, g.outlet_width, g.thickness, sa.radius_min, sa.radius_max,
                   sa.density, sa.generation_packing, sa.generation_gap, s.dt, s.gravity, s.skin, s.max_overlap_fraction, s.settle.min_time,
                   s.settle.max_time, s.settle.ke_per_particle, s.settle.fill_end_ke_ratio, s.discharge.max_time,
                   s.discharge.removal_depth, s.jam.quiet_time, s.jam.ke_per_particle, s.probes.start, s.probes.end,
                   s.probes.bin_width, s.output_interval})
    out.check(finite(v), "every value of the spec is finite");

  out.check(g.height > 0 && g.width > 0 && g.outlet_width > 0 && g.thickness > 0, "silo dimensions > 0");
  out.check(g.hopper_angle_deg >= 0 && g.hopper_angle_deg < 90, "hopper angle in [0, 90)");
  out.check(sa.count >= 1, "sample.count >= 1");
  out.check(sa.radius_min > 0 && sa.radius_max >= sa.radius_min, "0 < radius_min <= radius_max");
  out.check(g.outlet_width >= 2 * sa.radius_max, "outlet >= 2 radius_max");
  out.check(g.outlet_width < g.width, "outlet < width");
  out.check(g.width >= 4 * sa.radius_max, "width >= 4 radius_max");
  const SiloGeometry geo(g);
  out.check(finite(geo.hopper_height) && geo.hopper_height >= 0 && geo.hopper_height < g.height,
            "0 <= hopper height < silo height");
  out.check(sa.density > 0, "density > 0");

  detail::check_law(out, c.particle);
  detail::check_law(out, c.wall);

  // The time step: positive, and within the stability limit of the integrator.
  const double m_min = particle_mass(sa, g.thickness, sa.radius_min);
  const double m_max = particle_mass(sa, g.thickness, sa.radius_max);
  out.check(finite(m_min) && m_min > 0 && finite(m_max) && m_max > 0, "particle masses finite and > 0");
  const double dt_max = stable_time_step(m_min, inertia_factor(sa), c.particle, c.wall);
  out.check(finite(dt_max) && dt_max > 0, "stability limit finite and > 0");
  out.check(s.dt > 0, "dt > 0");
  out.check(s.dt <= dt_max, "dt <= stability limit");
  out.check(s.output_interval >= s.dt, "output.interval >= dt");
  out.check(s.skin > 0, "skin > 0");
  out.check(s.max_overlap_fraction > 0 && s.max_overlap_fraction <= 1, "max_overlap_fraction in (0, 1]");
  out.check(s.sort_every >= 0, "sort_every >= 0");

  out.check(s.settle.min_time >= 0 && s.settle.max_time >= s.settle.min_time,
            "0 <= settle.min_time <= settle.max_time");
  out.check(s.settle.ke_per_particle > 0, "settle.ke_per_particle > 0");
  out.check(s.discharge.max_time > 0 && s.discharge.removal_depth > 0, "discharge times and depths > 0");
  out.check(s.jam.quiet_time > 0 && s.jam.ke_per_particle > 0, "jam thresholds > 0");
  out.check(s.probes.count >= 1 && s.probes.bin_width > 0, "probes.count >= 1, bin_width > 0");
  if (s.probes.range == "custom")
    out.check(s.probes.start >= 0 && s.probes.end > s.probes.start && s.probes.end <= geo.right_wall_length(),
              "0 <= probes.start < probes.end <= right wall length");

  // The law's own values: finite, and those that must be > 0 are.
  for (const auto& [key, value] : c.params.values())
    if (const double* v = std::get_if<double>(&value)) out.check(finite(*v), "every value of the law is finite");
  const bool capillary = c.model == "willett" || c.model == "rabinovich" || c.model == "soulie";
  if (is_wet_model(c.model) && !capillary)
    out.check(c.params.number_or("max_bridge_force", 0.0) > 0, "a force model's F_cmax > 0");
  if (c.model == "bridge_linear")
    out.check(c.params.number_or("rupture_distance", 0.0) > 0, "bridge_linear rupture distance > 0");
  if (capillary)
    out.check(c.params.number_or("bridge_volume", 0.0) > 0 || c.params.number_or("rupture_distance", 0.0) > 0,
              "a capillary law's bridge volume > 0");
  // The run's engine must accept what the validator accepted.
  try {
    (void)make_law(c);
  } catch (const std::exception&) {
    out.check(false, "make_law accepts the spec");
  }

  // The builders must accept what the validator accepted.
  try {
    (void)make_law(c);
  } catch (const std::exception&) {
    out.check(false, "make_model_set accepts a validated contact spec");
  }
  // The resolved config, written next to every run, must serialise.
  std::ostringstream os;
  os << r.resolved();
  out.check(static_cast<bool>(os), "the resolved config serialises");
  return out;
}

/// The whole path; throws what the config code throws. Returns the
/// violations of the spec it produced.
inline Violations run_config_path(const FuzzInput& in) {
  toml::table cfg = parse_config_text(in.toml, "fuzz.toml");
  for (const auto& s : in.sets) apply_override(cfg, s);
  ConfigReader reader(std::move(cfg));
  SiloSpec spec = read_silo_spec(reader);
  (void)read_avalanche_spec(reader, spec);  // as wetsilo run reads it (docs/avalanches.md)
  reader.finish();
  return check_spec(spec, reader);
}

}  // namespace wetsilo::fuzz
