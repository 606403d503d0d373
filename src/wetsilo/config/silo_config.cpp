#include "wetsilo/config/silo_config.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "wetsilo/contact/law_params.hpp"
#include "wetsilo/contact/models.hpp"
#include "wetsilo/core/constants.hpp"
#include "wetsilo/config/state_file.hpp"
#include "wetsilo/silo/experiment.hpp"
#include "wetsilo/silo/geometry.hpp"
#include "wetsilo/sim/laws.hpp"

namespace wetsilo {
namespace {

std::string num(double v) { return fmt::format("{}", v); }

LinearSpringDashpot read_law(ConfigReader& r, const std::string& prefix, const LinearSpringDashpot& def) {
  LinearSpringDashpot l;
  l.normal_stiffness = r.get_double(prefix + "normal_stiffness", def.normal_stiffness, Range::positive(), "N/m");
  l.tangential_stiffness =
      r.get_double(prefix + "tangential_stiffness", def.tangential_stiffness, Range::non_negative(), "N/m");
  l.normal_damping = r.get_double(prefix + "normal_damping", def.normal_damping, {0.0, 1.0, false, true},
                                  "fraction of critical damping");
  l.tangential_damping = r.get_double(prefix + "tangential_damping", def.tangential_damping, {0.0, 1.0, false, true},
                                      "fraction of critical damping");
  l.friction = r.get_double(prefix + "friction", def.friction, Range::non_negative(), "Coulomb coefficient");
  return l;
}

std::vector<std::string> model_keywords() {
  std::vector<std::string> v;
  for (const LawEntry& e : contact_laws()) v.emplace_back(e.keyword);
  return v;
}

// The contact law's own keys (contact.*), read by the law itself through
// this adapter: the config's checks, defaults and resolved record, and a copy
// of every value read kept in `kept` (ContactSpec::params), from which each
// run makes its engine again with the same values.
class ConfigLawParams final : public LawParams {
 public:
  ConfigLawParams(ConfigReader& r, LawContext context, ParamMap& kept) : r_(r), context_(context), kept_(kept) {
    kept_.set_context(context);
  }
  double number(std::string_view key, std::optional<double> def, Range range, std::string_view unit) override {
    const double v = r_.get_double(full_key(key), def, range, unit);
    keep(key, v);
    return v;
  }
  bool flag(std::string_view key, bool def) override {
    const bool v = r_.get_bool(full_key(key), def);
    keep(key, v);
    return v;
  }
  std::string choice(std::string_view key, const std::vector<std::string>& allowed) override {
    std::string v = r_.get_choice(full_key(key), std::nullopt, allowed);
    keep(key, v);
    return v;
  }
  [[nodiscard]] bool has(std::string_view key) const override { return r_.has(full_key(key)); }
  [[nodiscard]] bool is_text(std::string_view key) const override { return r_.is_string(full_key(key)); }
  void record(std::string_view key, double value) override {
    r_.record(full_key(key), value);
    kept_.record(key, value);
  }
  [[nodiscard]] std::string full_key(std::string_view key) const override { return "contact." + std::string(key); }
  [[noreturn]] void fail(const std::string& message) const override { throw ConfigError("config error: " + message); }
  [[nodiscard]] LawContext context() const override { return context_; }
  [[nodiscard]] bool was_read(std::string_view key) const { return read_.contains(key); }

 private:
  void keep(std::string_view key, ParamMap::Value v) {
    read_.emplace(key);
    kept_.set(key, std::move(v));
  }
  ConfigReader& r_;
  LawContext context_;
  ParamMap& kept_;
  std::set<std::string, std::less<>> read_;
};

// contact.*: the model, the dry laws (particles, walls), the law's own keys,
// and when wetting starts. A key that the chosen model does not use is an
// error, not a silent no-op: one no key list of the law names fails before
// the law reads its keys, one it reads only in some cases (a toroidal
// F_cmax's liquid) after.
void read_contact(ConfigReader& r, const SampleSpec& sa, SiloSpec& s) {
  ContactSpec& c = s.contact;
  c.model = r.get_choice("contact.model", "dry", model_keywords());
  c.particle = read_law(r, "contact.", LinearSpringDashpot{});
  c.wall = read_law(r, "contact.wall.", c.particle);
  const LawEntry& law = *find_law(c.model);
  const auto unused = [&](std::string_view key) {
    throw ConfigError("config error: " + unused_key_message(key, c.model));
  };
  const auto known = [&](std::string_view key) {
    return std::any_of(law.keys.begin(), law.keys.end(), [&](const LawKey& k) { return k.name == key; });
  };
  for (const LawKeyOwner& other : law_key_owners())
    for (const LawKey& k : other.keys)
      if (!known(k.name) && r.has("contact." + std::string(k.name))) unused(k.name);
  c.params = ParamMap{};
  ConfigLawParams params(r, LawContext{sa.radius_min, sa.radius_max}, c.params);
  law.check(params);  // reads and checks the law's keys; the run makes its engine from c
  for (const LawKey& k : law.keys)
    if (!params.was_read(k.name) && r.has("contact." + std::string(k.name))) unused(k.name);
  const auto only_wet = [&](const char* key) {
    if (!law.wet && r.has(key))
      throw ConfigError(fmt::format("config error: {} is set but contact.model = \"{}\" does not use it (only the "
                                    "wet models do)", key, c.model));
    return law.wet;
  };
  if (only_wet("contact.wet_walls")) c.wet_walls = r.get_bool("contact.wet_walls", false);
  if (only_wet("contact.wetting_start"))
    s.wetting_start = r.get_choice("contact.wetting_start", "discharge", {"generation", "discharge"});
  if (only_wet("contact.dry_until_gate")) s.dry_until_gate = r.get_bool("contact.dry_until_gate", false);
}

// silo.*: the silo's dimensions.
void read_geometry(ConfigReader& r, SiloGeometrySpec& g) {
  g.height = r.get_double("silo.height", 0.5, Range::positive(), "m");
  g.width = r.get_double("silo.width", 0.25, Range::positive(), "m");
  g.hopper_angle_deg = r.get_double("silo.hopper_angle_deg", 60.0, {0.0, 90.0, false, true}, "degrees from horizontal");
  g.outlet_width = r.get_double("silo.outlet_width", 0.01, Range::positive(), "m");
  g.thickness = r.get_double("silo.thickness", 1.0, Range::positive(), "m, out of plane");

}

// sample.source = "file": the disks of a file, which must lie inside the silo.
void read_sample_file(ConfigReader& r, SampleSpec& sa) {
  for (const char* k : {"sample.count", "sample.radius_min", "sample.radius_max", "sample.generation_packing",
                        "sample.generation_gap", "sample.generation", "sample.expansion_porosity",
                        "sample.expansion_time"})
    if (r.has(k))
      throw ConfigError(fmt::format("config error: {} is set but sample.source = \"file\" takes the disks from "
                                    "sample.file",
                                    k));
  sa.file = r.get_string("sample.file", std::nullopt, "path of a LAMMPS dump or an 'id x y r' file");
  sa.file_settled = r.get_bool("sample.file_settled", true);
  sa.initial = read_disk_file(sa.file, "sample.file");
  sa.count = sa.initial.size();
  sa.radius_min = sa.radius_max = sa.initial.front().radius;
  for (const auto& d : sa.initial) {
    sa.radius_min = std::min(sa.radius_min, d.radius);
    sa.radius_max = std::max(sa.radius_max, d.radius);
  }
}

// sample.source = "random": count, radii, and how the sample is generated.
void read_random_sample(ConfigReader& r, SampleSpec& sa) {
  sa.count = static_cast<std::size_t>(r.get_int("sample.count", 1000, Range::closed(1, 1e8)));
  sa.radius_min = r.get_double("sample.radius_min", 1e-3, Range::positive(), "m");
  sa.radius_max = r.get_double("sample.radius_max", sa.radius_min, Range::positive(), "m");
  sa.generation_packing = r.get_double("sample.generation_packing", 0.35, {0.0, 0.5, true, false},
                                       "area fraction (RSA jams near 0.547)");
  sa.generation_gap =
      r.get_double("sample.generation_gap", 0.05, Range::closed(0.0, 1.0), "fraction of radius_min");
  sa.generation = r.get_choice("sample.generation", "fall", {"fall", "expansion"});
  if (sa.generation == "expansion") {
    sa.expansion_porosity = r.get_double("sample.expansion_porosity", 0.20, {0.0, 0.5, false, true},
                                         "porosity of the placement region at the drawn radii");
    sa.expansion_time = r.get_double("sample.expansion_time", 0.15, Range::positive(), "s");
  } else {
    for (const char* k : {"sample.expansion_porosity", "sample.expansion_time"})
      if (r.has(k))
        throw ConfigError(fmt::format("config error: {} is set but sample.generation = \"{}\" (it applies to "
                                      "sample.generation = \"expansion\")",
                                      k, sa.generation));
  }
}

// sample.*: the disks and their material.
void read_sample(ConfigReader& r, const SiloGeometrySpec& g, SampleSpec& sa) {
  sa.source = r.get_choice("sample.source", "random", {"random", "file"});
  if (sa.source == "file")
    read_sample_file(r, sa);
  else
    read_random_sample(r, sa);
  if (sa.source == "file") {
    const SiloGeometry geo(g);
    for (std::size_t k = 0; k < sa.initial.size(); ++k)
      if (geo.clearance(sa.initial[k].position) <= 0.0)
        throw ConfigError(fmt::format("config error: sample.file = \"{}\": disk {} at ({}, {}) m is outside the silo",
                                      sa.file, k + 1, num(sa.initial[k].position.x), num(sa.initial[k].position.y)));
  }
  sa.density = r.get_double("sample.density", 2000.0, Range::positive(), "kg/m^3");
  sa.mass_model = r.get_choice("sample.mass_model", "disk", {"disk", "sphere"});
}

// The silo must hold the sample: an outlet of at least a diameter, a hopper
// that fits.
void check_silo_fits_sample(const SiloGeometrySpec& g, const SampleSpec& sa) {
  if (sa.radius_max < sa.radius_min)
    ConfigReader::fail("sample.radius_max", num(sa.radius_max),
                       fmt::format("a value >= sample.radius_min = {} m", num(sa.radius_min)));
  if (g.outlet_width < 2.0 * sa.radius_max)
    ConfigReader::fail("silo.outlet_width", num(g.outlet_width),
                       fmt::format("at least one particle diameter, 2 x sample.radius_max = {} m", num(2 * sa.radius_max)));
  if (g.outlet_width >= g.width)
    ConfigReader::fail("silo.outlet_width", num(g.outlet_width),
                       fmt::format("a value < silo.width = {} m", num(g.width)));
  if (g.width < 4.0 * sa.radius_max)
    ConfigReader::fail("silo.width", num(g.width),
                       fmt::format("at least two particle diameters, 4 x sample.radius_max = {} m", num(4 * sa.radius_max)));
  {
    const SiloGeometry geo(g);
    if (geo.hopper_height >= g.height)
      ConfigReader::fail("silo.hopper_angle_deg", num(g.hopper_angle_deg),
                         fmt::format("an angle whose hopper fits below silo.height = {} m (this one is {:.4g} m tall)",
                                     num(g.height), geo.hopper_height));
  }

}

// physics.gravity and time.*: the time step, by default a fraction of the
// contact period of the lightest pair, never above the stability limit.
void read_time_step(ConfigReader& r, SiloSpec& s) {
  const auto& g = s.geometry;
  const auto& sa = s.sample;
  s.gravity = r.get_double("physics.gravity", 9.8, Range::non_negative(), "m/s^2");

  // Time step: default dt_fraction of the contact period of the lightest pair.
  const double m_min = particle_mass(sa, g.thickness, sa.radius_min);
  const double m_max = particle_mass(sa, g.thickness, sa.radius_max);
  // Extreme radii or densities can under- or overflow the mass (found by the
  // config fuzzer: radius 1e-200 m gave mass 0 and a zero time step).
  if (!(std::isfinite(m_min) && m_min > 0.0))
    ConfigReader::fail("sample.radius_min", num(sa.radius_min),
                       fmt::format("a radius whose particle mass is > 0 (with sample.density = {} kg/m^3 and "
                                   "silo.thickness = {} m it is {:.3g} kg)",
                                   num(sa.density), num(g.thickness), m_min));
  if (!(std::isfinite(m_max) && m_max > 0.0))
    ConfigReader::fail("sample.radius_max", num(sa.radius_max),
                       fmt::format("a radius whose particle mass is finite (with sample.density = {} kg/m^3 and "
                                   "silo.thickness = {} m it is {:.3g} kg)",
                                   num(sa.density), num(g.thickness), m_max));
  const double tc = contact_period(0.5 * m_min, s.contact.particle.normal_stiffness);
  const double dt_max = stable_time_step(m_min, inertia_factor(sa), s.contact.particle, s.contact.wall);
  if (!(std::isfinite(tc) && tc > 0.0 && std::isfinite(dt_max) && dt_max > 0.0))
    ConfigReader::fail("contact.normal_stiffness", num(s.contact.particle.normal_stiffness),
                       fmt::format("stiffnesses and masses that give a finite, positive time step (contact period "
                                   "{:.4g} s, stability limit {:.4g} s)",
                                   tc, dt_max));
  if (r.has("time.dt")) {
    s.dt = r.get_double("time.dt", std::nullopt, Range::positive(), "s");
    if (s.dt > dt_max)
      ConfigReader::fail("time.dt", num(s.dt),
                         fmt::format("a step <= {:.4g} s, the stability limit of the explicit integrator for these "
                                     "stiffnesses and masses (contact period {:.4g} s)",
                                     dt_max, tc));
  } else {
    const double f = r.get_double("time.dt_fraction", 0.02, {0.0, 1.0, true, false}, "of the contact period");
    s.dt = f * tc;
    if (!(s.dt > 0.0))
      ConfigReader::fail("time.dt_fraction", num(f),
                         fmt::format("a fraction that gives a time step > 0 s (contact period {:.4g} s)", tc));
    if (s.dt > dt_max)
      ConfigReader::fail("time.dt_fraction", num(f),
                         fmt::format("a fraction <= {:.4g} (the stability limit {:.4g} s over the contact period "
                                     "{:.4g} s)",
                                     dt_max / tc, dt_max, tc));
    r.record("time.dt", s.dt);
  }
}

// neighbor.*, parallel.*, safety.*, settle.*, discharge.*, jam.*: the stages.
void read_stages(ConfigReader& r, SiloSpec& s) {
  const auto& sa = s.sample;
  s.skin = r.get_double("neighbor.skin", 0.5 * sa.radius_max, Range::positive(), "m");
  s.sort_every = static_cast<int>(r.get_int("neighbor.sort_every", 25, Range::closed(0, 1e6)));
  // Not physics: any value gives bit-identical results (tests/physics/test_threads.cpp).
  s.threads = static_cast<int>(r.get_int("parallel.threads", 1, Range::closed(1, 256)));
  s.max_overlap_fraction =
      r.get_double("safety.max_overlap_fraction", 0.25, {0.0, 1.0, true, false}, "of the smaller radius");

  auto& st = s.settle;
  st.min_time = r.get_double("settle.min_time", 0.2, Range::non_negative(), "s");
  st.max_time = r.get_double("settle.max_time", 2.0, Range::positive(), "s");
  st.ke_per_particle = r.get_double("settle.ke_per_particle", 1e-10, Range::positive(), "J");
  st.fill_end_ke_ratio = r.get_double("settle.fill_end_ke_ratio", 0.01, {0.0, 1.0, true, true}, "of the peak");
  if (sa.generation == "expansion" && sa.expansion_time >= st.max_time)
    ConfigReader::fail("sample.expansion_time", num(sa.expansion_time),
                       fmt::format("a time < settle.max_time = {} s (the gate must not open while the disks grow)",
                                   num(st.max_time)));
  if (st.max_time < st.min_time)
    ConfigReader::fail("settle.max_time", num(st.max_time),
                       fmt::format("a value >= settle.min_time = {} s", num(st.min_time)));

  s.discharge.max_time = r.get_double("discharge.max_time", 20.0, Range::positive(), "s");
  s.discharge.removal_depth = r.get_double("discharge.removal_depth", 0.03, Range::positive(), "m below the outlet");
  s.jam.quiet_time = r.get_double("jam.quiet_time", 0.5, Range::positive(), "s");
  s.jam.ke_per_particle = r.get_double("jam.ke_per_particle", 1e-6, Range::positive(), "J");

}

// probes.* and output.interval.
void read_probes_and_output(ConfigReader& r, SiloSpec& s) {
  const auto& g = s.geometry;
  const auto& sa = s.sample;
  auto& p = s.probes;
  p.count = static_cast<std::size_t>(r.get_int("probes.count", 10, Range::closed(1, 1000)));
  p.range = r.get_choice("probes.range", "fill", {"fill", "wall", "custom"});
  p.bin_width = r.get_double("probes.bin_width", 0.5 * sa.radius_min, Range::positive(), "m");
  if (p.range == "custom") {
    const double len = SiloGeometry(g).right_wall_length();
    p.start = r.get_double("probes.start", std::nullopt, Range::closed(0.0, len), "m of arc length from the outlet edge");
    p.end = r.get_double("probes.end", std::nullopt, Range::closed(0.0, len), "m of arc length from the outlet edge");
    if (p.end <= p.start)
      ConfigReader::fail("probes.end", num(p.end), fmt::format("a value > probes.start = {} m", num(p.start)));
  }
  s.output_interval = r.get_double("output.interval", 2e-3, Range::positive(), "s between timeseries rows");
  if (s.output_interval < s.dt)
    ConfigReader::fail("output.interval", num(s.output_interval),
                       fmt::format("a value >= the time step {:.4g} s", s.dt));
}

}  // namespace

SiloSpec read_silo_spec(ConfigReader& r) {
  SiloSpec s;
  s.seed = static_cast<std::uint64_t>(r.get_int("seed", 1, Range::non_negative()));
  read_geometry(r, s.geometry);
  read_sample(r, s.geometry, s.sample);
  check_silo_fits_sample(s.geometry, s.sample);
  read_contact(r, s.sample, s);
  read_time_step(r, s);
  read_stages(r, s);
  read_probes_and_output(r, s);
  if (s.dry_until_gate)
    if (const std::string why = dry_until_gate_refusal(s); !why.empty())
      throw ConfigError("config error: contact.dry_until_gate = true cannot hold: " + why);
  return s;
}

}  // namespace wetsilo
