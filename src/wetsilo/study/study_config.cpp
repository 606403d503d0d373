#include "wetsilo/study/study_config.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "wetsilo/config/avalanche_config.hpp"
#include "wetsilo/config/config_reader.hpp"
#include "wetsilo/config/silo_config.hpp"
#include "wetsilo/pictures/run_pictures.hpp"
#include "wetsilo/silo/experiment.hpp"
#include "wetsilo/sim/laws.hpp"
#include "wetsilo/study/statistics.hpp"

namespace wetsilo {
namespace {

/// root[a][b][c] = value for key "a.b.c", creating tables on the way.
void set_path(toml::table& root, std::string_view key, const toml::node& value, std::string_view where) {
  const auto parts = split_key(key);
  std::string blocked;
  toml::table* t = parent_table(root, parts, &blocked);
  if (!t)
    throw ConfigError(fmt::format("config error: {}: cannot set '{}': '{}' is a value, not a table", where, key,
                                  blocked));
  value.visit([&](const auto& v) { t->insert_or_assign(parts.back(), v); });
}

/// `set` tables may nest or use quoted dotted keys; both flatten to "a.b.c".
void flatten(const toml::table& t, const std::string& prefix, toml::table& out, std::string_view where) {
  for (const auto& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const toml::table* sub = v.as_table()) {
      flatten(*sub, key, out, where);
      continue;
    }
    if (key == "seed")
      throw ConfigError(fmt::format(
          "config error: {}: set.seed: a condition cannot set the seed: each trial's seed is derived from the "
          "top-level seed, the condition name, xi and the trial index",
          where));
    if (key == "silo.outlet_width")
      throw ConfigError(fmt::format("config error: {}: set.silo.outlet_width: a study sets the outlet from xi "
                                    "(D = xi x 2 R_ave); give study.xi instead",
                                    where));
    if (key.rfind("study.", 0) == 0 || key == "study")
      throw ConfigError(fmt::format("config error: {}: set.{}: a condition cannot change the study", where, key));
    if (out.contains(key))
      throw ConfigError(fmt::format("config error: {}: '{}' is set twice", where, key));
    out.insert(key, v);
  }
}

void check_name(const std::string& name, std::string_view where) {
  const bool bad = name.empty() || name.find_first_of(",\"\r\n/ ") != std::string::npos;
  if (bad)
    throw ConfigError(fmt::format("config error: {}: name = \"{}\": expected a non-empty name without spaces, "
                                  "commas, quotes or '/' (it is a CSV field and part of CONDITION/XI_INDEX/TRIAL)",
                                  where, name));
}

std::string table_name(const toml::table& t) {
  if (const auto* n = t.get("name"); n && n->is_string()) return **n->as_string();
  return {};
}

/// name, set, and (conditions only) xi.
struct RawCondition {
  std::string name;
  toml::table set;
  std::optional<toml::array> xi;
};

RawCondition read_raw(const toml::node& node, const std::string& where, bool allow_xi) {
  const toml::table* t = node.as_table();
  if (!t) throw ConfigError(fmt::format("config error: {}: expected a table with name and set", where));
  RawCondition c;
  const std::string here = table_name(*t).empty() ? where : fmt::format("{} (\"{}\")", where, table_name(*t));
  for (const auto& [k, v] : *t) {
    const std::string key(k.str());
    if (key == "name") {
      if (!v.is_string())
        throw ConfigError(fmt::format("config error: {}.name = {}: expected a string", where, node_text(v)));
      c.name = **v.as_string();
    } else if (key == "set") {
      if (!v.is_table())
        throw ConfigError(fmt::format("config error: {}.set = {}: expected a table of key = value overrides, "
                                      "e.g. set = {{ \"contact.model\" = \"bond\" }}",
                                      here, node_text(v)));
      flatten(*v.as_table(), "", c.set, here);
    } else if (key == "xi" && allow_xi) {
      if (!v.is_array())
        throw ConfigError(fmt::format("config error: {}.xi = {}: expected an array of numbers", here, node_text(v)));
      c.xi = *v.as_array();
    } else {
      throw ConfigError(fmt::format("config error: {}: unknown key '{}' = {} (expected name, set{})", here, key,
                                    node_text(v), allow_xi ? ", xi" : ""));
    }
  }
  if (c.name.empty()) throw ConfigError(fmt::format("config error: {}: name is missing", where));
  check_name(c.name, here);
  return c;
}

std::vector<double> read_xi_list(const toml::array& a, const std::string& key) {
  std::vector<double> xi;
  for (const auto& e : a) {
    std::optional<double> v;
    if (auto d = e.value_exact<double>())
      v = *d;
    else if (auto i = e.value_exact<std::int64_t>())
      v = static_cast<double>(*i);
    if (!v || !(*v > 0.0) || !std::isfinite(*v))
      throw ConfigError(fmt::format("config error: {} = {}: expected positive numbers; {} is not", key,
                                    node_text(toml::array(a)), node_text(e)));
    xi.push_back(*v);
  }
  if (xi.empty())
    throw ConfigError(
        fmt::format("config error: {} = []: expected at least one xi = D / (2 R_ave), e.g. [3.0, 4.0, 5.0]", key));
  for (std::size_t i = 0; i < xi.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (std::fabs(xi[i] - xi[j]) < 1e-9)
        throw ConfigError(fmt::format("config error: {}: xi = {} is listed twice", key, xi[i]));
  return xi;
}

double radius_of(const toml::table& t, std::string_view key, double def) {
  const toml::node* n = find_path(t, key);
  if (!n) return def;
  if (auto v = n->value<double>()) return *v;
  return def;  // read_silo_spec reports the wrong type
}

/// The [study] table, taken out of `root` (which is left as the base silo config).
toml::table take_study_table(toml::table& root, const std::string& source) {
  toml::node* study_node = root.get("study");
  if (!study_node || !study_node->is_table())
    throw ConfigError(fmt::format("config error: {} has no [study] table: a study config is a silo config plus a "
                                  "[study] table with xi, trials and conditions (see examples/paper/study-quick.toml)",
                                  source));
  toml::table study = *study_node->as_table();
  root.erase("study");
  return study;
}

/// study.KEY, an array of tables ([[study.KEY]]); nullptr when absent.
const toml::array* array_of_tables(const toml::table& study, std::string_view key) {
  const toml::node* n = study.get(key);
  if (!n) return nullptr;
  if (!n->is_array())
    throw ConfigError(fmt::format("config error: study.{0}: expected an array of tables ([[study.{0}]])", key));
  return n->as_array();
}

/// [[study.conditions]]: one condition each, in file order.
void read_listed_conditions(const toml::table& study, std::vector<RawCondition>& raw) {
  const toml::array* a = array_of_tables(study, "conditions");
  if (!a) return;
  for (std::size_t i = 0; i < a->size(); ++i)
    raw.push_back(read_raw(*a->get(i), fmt::format("study.conditions[{}]", i), true));
}

/// Every partial condition of the axes before `axis` combined with each of its
/// levels: names joined with '-', `set`s merged (a key set twice is an error).
std::vector<RawCondition> combine_with_axis(const std::vector<RawCondition>& grid, const toml::node& axis_node,
                                            const std::string& where) {
  const toml::table* axis = axis_node.as_table();
  if (!axis) throw ConfigError(fmt::format("config error: {}: expected a table with name and levels", where));
  for (const auto& [k, v] : *axis)
    if (k.str() != "name" && k.str() != "levels")
      throw ConfigError(
          fmt::format("config error: {}: unknown key '{}' = {} (expected name, levels)", where, k.str(), node_text(v)));
  const toml::node* lv = axis->get("levels");
  if (!lv || !lv->is_array() || lv->as_array()->empty())
    throw ConfigError(
        fmt::format("config error: {}.levels: expected at least one level ([[study.axes.levels]] name, set)", where));
  std::vector<RawCondition> next;
  for (const auto& partial : grid) {
    const toml::array& levels = *lv->as_array();
    for (std::size_t j = 0; j < levels.size(); ++j) {
      RawCondition level = read_raw(*levels.get(j), fmt::format("{}.levels[{}]", where, j), false);
      RawCondition c = partial;
      c.name = c.name.empty() ? level.name : c.name + "-" + level.name;
      for (const auto& [k, v] : level.set) {
        if (c.set.contains(k.str()))
          throw ConfigError(fmt::format("config error: {}: level \"{}\" sets '{}', which an earlier axis sets too",
                                        where, level.name, k.str()));
        c.set.insert(k, v);
      }
      next.push_back(std::move(c));
    }
  }
  return next;
}

/// [[study.axes]]: one condition per combination of one level of each axis,
/// the first axis varying slowest.
void read_axes(const toml::table& study, std::vector<RawCondition>& raw) {
  const toml::array* a = array_of_tables(study, "axes");
  if (!a) return;
  std::vector<RawCondition> grid{RawCondition{}};
  for (std::size_t i = 0; i < a->size(); ++i) grid = combine_with_axis(grid, *a->get(i), fmt::format("study.axes[{}]", i));
  if (!a->empty())
    for (auto& c : grid) raw.push_back(std::move(c));
}

/// study.trials, study.title, study.notes and study.xi (returned: the grid of
/// the conditions without their own); any other key of [study] is an error.
std::optional<std::vector<double>> read_study_keys(toml::table study, StudyConfig& st) {
  study.erase("conditions");
  study.erase("axes");
  ConfigReader r(toml::table{{"study", std::move(study)}});
  st.trials = static_cast<std::size_t>(r.get_int("study.trials", 100, Range::closed(1, 1e7)));
  std::optional<std::vector<double>> grid_xi;
  if (r.has("study.xi")) {
    grid_xi = r.get_double_list("study.xi", std::nullopt, Range::positive(), "D / 2 R_ave");
    toml::array a;
    for (double x : *grid_xi) a.push_back(x);
    grid_xi = read_xi_list(a, "study.xi");
  }
  st.title = r.get_string("study.title", std::filesystem::path(st.source).stem().string(), "plot and report title");
  st.notes = r.get_string("study.notes", "", "text copied into report.md");
  st.compare_jamming = r.get_string("study.compare_jamming", "", "a jamming study's jamming.csv");
  st.paired = r.get_choice("study.samples", "fresh", {"fresh", "paired"}) == "paired";
  st.share_discharges = r.get_bool("study.share_discharges", true);
  r.finish();
  return grid_xi;
}

/// A condition's name, overrides, xi list and R_ave; its spec is read later
/// (check_every_condition_at_every_xi), once every condition is known.
StudyCondition make_condition(RawCondition raw, const std::optional<std::vector<double>>& grid_xi,
                              const toml::table& base) {
  StudyCondition c;
  c.name = std::move(raw.name);
  c.set = std::move(raw.set);
  if (raw.xi)
    c.xi = read_xi_list(*raw.xi, fmt::format("study.conditions[\"{}\"].xi", c.name));
  else if (grid_xi)
    c.xi = *grid_xi;
  else
    throw ConfigError(fmt::format("config error: study.xi is missing: expected the list of xi = D / (2 R_ave) for "
                                  "condition \"{}\", e.g. xi = [3.0, 4.0, 5.0]",
                                  c.name));
  toml::table t = base;
  for (const auto& [k, v] : c.set) set_path(t, k.str(), v, fmt::format("condition \"{}\"", c.name));
  const double rmin = radius_of(t, "sample.radius_min", 1e-3);
  const double rmax = radius_of(t, "sample.radius_max", rmin);
  c.mean_radius = 0.5 * (rmin + rmax);
  // The outlet is xi x 2 R_ave: say what is wrong with the radii before the
  // silo reports a bad outlet width that no one wrote.
  if (!(rmin > 0.0) || !(rmax >= rmin) || !std::isfinite(rmax))
    throw ConfigError(fmt::format("condition \"{}\": config error: sample.radius_min = {}, sample.radius_max = {}: "
                                  "expected 0 < radius_min <= radius_max (m); the outlet is xi x (radius_min + "
                                  "radius_max)",
                                  c.name, rmin, rmax));
  return c;
}

/// What read_silo_spec made of one condition at one xi, with the base seed.
struct ConditionRead {
  SiloSpec spec;
  std::optional<AvalancheSpec> avalanche;
  toml::table resolved;  ///< the reader's resolved config (defaults filled in)
};

ConditionRead read_condition_at(const StudyConfig& st, std::size_t condition, double xi) {
  toml::table t = trial_table(st, condition, xi, 0);
  t.erase("seed");  // validate the base seed itself
  if (const toml::node* s = st.base.get("seed")) set_path(t, "seed", *s, "study");
  ConfigReader cr(std::move(t));
  ConditionRead out;
  out.spec = read_silo_spec(cr);
  out.avalanche = read_avalanche_spec(cr, out.spec);
  // The picture keys of [output] are checked here like every other key, but
  // only `wetsilo run --trial` draws them: a study draws none.
  (void)io::read_picture_options(cr);
  cr.finish();
  out.resolved = cr.resolved();
  return out;
}

/// Conditions are paired in the report on their resolved configs (defaults
/// filled in), not on the text of their overrides: a condition that sets
/// contact.model = "dry" has the same law as one that leaves the default.
/// size_key: the resolved [sample]; model_key: the resolved [contact] without
/// what is derived from the radii.
void set_pairing_keys(StudyCondition& c, const toml::table& resolved) {
  std::ostringstream size_key, model_key;
  if (const toml::table* sample = resolved["sample"].as_table()) size_key << *sample;
  if (const toml::table* contact = resolved["contact"].as_table()) {
    toml::table law = *contact;
    law.erase("max_bridge_force_derived");
    model_key << law;
  }
  c.size_key = size_key.str();
  c.model_key = model_key.str();
}

/// Every condition at every xi through the silo's own validation, before any
/// trial runs. read_silo_spec is read at each xi, not once per condition,
/// because it alone knows which of its checks involve the outlet width (the
/// width against the particles and the silo, the hopper's height, a custom
/// probe range), and a bad xi must stop the study with that key's own message.
/// The spec kept is the one at xi[0]; a trial's spec is that value with its
/// outlet and seed set (trial_silo_spec), which is what read_silo_spec gives at
/// the trial's xi: nothing else it reads depends on the outlet width.
void check_every_condition_at_every_xi(StudyConfig& st) {
  bool first = true;
  for (std::size_t i = 0; i < st.conditions.size(); ++i) {
    auto& c = st.conditions[i];
    for (const double xi : c.xi) {
      ConditionRead read;
      try {
        read = read_condition_at(st, i, xi);
      } catch (const ConfigError& e) {
        throw ConfigError(fmt::format("condition \"{}\" at xi = {}: {}", c.name, xi, e.what()));
      }
      if (read.spec.sample.source == "file")
        throw ConfigError(fmt::format("config error: condition \"{}\": sample.source = \"file\": a study needs a fresh "
                                      "random sample for every trial (sample.source = \"random\")",
                                      c.name));
      if (first) st.base_seed = read.spec.seed;
      first = false;
      if (xi == c.xi.front()) {
        c.spec = std::move(read.spec);
        c.avalanche = read.avalanche;
        set_pairing_keys(c, read.resolved);
      }
    }
  }
  st.avalanches = st.conditions.front().avalanche.has_value();
  for (const auto& c : st.conditions)
    if (c.avalanche.has_value() != st.avalanches) {
      const std::string& with = st.avalanches ? st.conditions.front().name : c.name;
      const std::string& without = st.avalanches ? c.name : st.conditions.front().name;
      throw ConfigError(fmt::format("config error: condition \"{}\" has an [avalanche] table and condition \"{}\" "
                                    "has none: a study runs avalanche trials for every condition or for none (put "
                                    "[avalanche] in the base config)",
                                    with, without));
    }
}

/// study.compare_jamming: only in an avalanche study, and a jamming.csv that reads.
void check_compare_jamming(const StudyConfig& st) {
  if (st.compare_jamming.empty()) return;
  if (!st.avalanches)
    ConfigReader::fail("study.compare_jamming", fmt::format("\"{}\"", st.compare_jamming),
                       "no value in a jamming study (it sets an avalanche study's J(N) beside a jamming study's P_J; "
                       "this study has no [avalanche] table)");
  try {
    (void)read_jamming_csv(st.compare_jamming);
  } catch (const std::runtime_error& e) {
    ConfigReader::fail("study.compare_jamming", fmt::format("\"{}\"", st.compare_jamming),
                       fmt::format("the jamming.csv of a wetsilo study ({})", e.what()));
  }
}

/// The seed as the config's `seed` key holds it (a TOML integer, int64).
std::uint64_t config_seed(std::uint64_t seed) {
  return seed & static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
}

}  // namespace

StudyConfig read_study_config(toml::table root, std::string source) {
  StudyConfig st;
  st.source = std::move(source);
  toml::table study = take_study_table(root, st.source);
  st.base = std::move(root);

  std::vector<RawCondition> raw;
  read_listed_conditions(study, raw);
  read_axes(study, raw);
  const std::optional<std::vector<double>> grid_xi = read_study_keys(std::move(study), st);

  if (raw.empty())
    throw ConfigError("config error: study: no conditions: give [[study.conditions]] (name, set) or [[study.axes]]");
  std::map<std::string, std::size_t> seen;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (!seen.emplace(raw[i].name, i).second)
      throw ConfigError(fmt::format("config error: study: two conditions are named \"{}\"", raw[i].name));
    st.conditions.push_back(make_condition(std::move(raw[i]), grid_xi, st.base));
  }
  check_every_condition_at_every_xi(st);
  check_compare_jamming(st);
  if (st.paired && st.avalanches)
    ConfigReader::fail("study.samples", "\"paired\"",
                       "\"fresh\" in an avalanche study (its trials discharge the same sample again and again; "
                       "paired samples are for jamming studies)");
  if (st.paired)
    for (StudyCondition& c : st.conditions)
      c.spec.dry_until_gate = c.dry_until_gate =
          is_wet_model(c.spec.contact.model) && dry_until_gate_refusal(c.spec).empty();
  return st;
}

double outlet_width(const StudyCondition& condition, double xi) { return xi * 2.0 * condition.mean_radius; }

toml::table trial_table(const StudyConfig& study, std::size_t condition, double xi, std::uint64_t seed) {
  const StudyCondition& c = study.conditions.at(condition);
  toml::table t = study.base;
  for (const auto& [k, v] : c.set) set_path(t, k.str(), v, fmt::format("condition \"{}\"", c.name));
  set_path(t, "silo.outlet_width", toml::value<double>(outlet_width(c, xi)), "study");
  if (c.dry_until_gate) set_path(t, "contact.dry_until_gate", toml::value<bool>(true), "study.samples = \"paired\"");
  t.insert_or_assign("seed", static_cast<std::int64_t>(config_seed(seed)));
  return t;
}

std::size_t sample_leader(const StudyConfig& study, std::size_t condition, double xi) {
  if (!study.paired) return condition;
  const SiloSpec key = sample_key(trial_silo_spec(study, condition, xi, 0));
  for (std::size_t c = 0; c < condition; ++c) {
    const auto& other = study.conditions[c].xi;
    if (std::find(other.begin(), other.end(), xi) == other.end()) continue;
    if (sample_key(trial_silo_spec(study, c, xi, 0)) == key) return c;
  }
  return condition;
}

SiloSpec trial_silo_spec(const StudyConfig& study, std::size_t condition, double xi, std::uint64_t seed) {
  const StudyCondition& c = study.conditions.at(condition);
  // Only the xi that read_study_config checked the silo at.
  if (std::find(c.xi.begin(), c.xi.end(), xi) == c.xi.end())
    throw std::invalid_argument(
        fmt::format("trial_silo_spec: condition \"{}\" has no xi = {} (its xi were checked, no other)", c.name, xi));
  SiloSpec spec = c.spec;
  spec.geometry.outlet_width = outlet_width(c, xi);
  spec.seed = config_seed(seed);
  return spec;
}

std::string format_trial_ref(std::string_view condition, std::size_t xi_index, std::size_t trial) {
  return fmt::format("{}/{}/{}", condition, xi_index, trial);
}

TrialRef parse_trial_ref(std::string_view text) {
  const auto bad = [&]() -> ConfigError {
    return ConfigError(fmt::format("--trial {}: expected CONDITION/XI_INDEX/TRIAL, e.g. mono-dry/2/17 (the xi index "
                                   "counts from 0 in the condition's xi list, the trial from 0)",
                                   text));
  };
  const std::size_t a = text.rfind('/');
  if (a == std::string_view::npos || a == 0) throw bad();
  const std::size_t b = text.rfind('/', a - 1);
  if (b == std::string_view::npos || b == 0) throw bad();
  TrialRef ref;
  ref.condition = std::string(text.substr(0, b));
  const auto num = [&](std::string_view s, std::size_t& out) {
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    if (s.empty() || ec != std::errc{} || p != s.data() + s.size()) throw bad();
  };
  num(text.substr(b + 1, a - b - 1), ref.xi_index);
  num(text.substr(a + 1), ref.trial);
  return ref;
}

}  // namespace wetsilo
