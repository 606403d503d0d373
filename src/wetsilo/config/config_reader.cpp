#include "wetsilo/config/config_reader.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <fmt/format.h>

namespace wetsilo {
namespace {

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::array: return "an array";
    case toml::node_type::table: return "a table";
    default: return "a date/time";
  }
}

void collect_leaves(const toml::table& t, const std::string& prefix, std::vector<std::string>& out) {
  for (const auto& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const toml::table* sub = v.as_table())
      collect_leaves(*sub, key, out);
    else
      out.push_back(key);
  }
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

std::vector<std::string> split_key(std::string_view key) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t dot = key.find('.', start);
    parts.emplace_back(key.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  return parts;
}

const toml::node* find_path(const toml::table& root, std::string_view key) {
  const toml::node* n = &root;
  for (const auto& part : split_key(key)) {
    const toml::table* t = n->as_table();
    if (!t) return nullptr;
    n = t->get(part);
    if (!n) return nullptr;
  }
  return n;
}

toml::table* parent_table(toml::table& root, const std::vector<std::string>& parts, std::string* blocked) {
  toml::table* t = &root;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    toml::node* n = t->get(parts[i]);
    if (!n) n = t->insert(parts[i], toml::table{}).first->second.as_table();
    if (!n->is_table()) {
      if (blocked) *blocked = parts[i];
      return nullptr;
    }
    t = n->as_table();
  }
  return t;
}

std::string node_text(const toml::node& n) {
  std::ostringstream os;
  n.visit([&](const auto& v) {
    if constexpr (toml::is_string<decltype(v)>)
      os << '"' << v.get() << '"';
    else if constexpr (toml::is_number<decltype(v)> || toml::is_boolean<decltype(v)>)
      os << v;
    else if constexpr (toml::is_array<decltype(v)>)
      os << toml::toml_formatter{v};
    else if constexpr (toml::is_table<decltype(v)>)
      os << "{...}";
    else
      os << v;
  });
  return os.str();
}

toml::table parse_config_file(const std::string& path) {
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    if (!e.source().path) throw ConfigError(fmt::format("config error: cannot read '{}': {}", path, e.description()));
    throw ConfigError(fmt::format("config error: {}:{}:{}: {}", path, where.line, where.column, e.description()));
  }
}

toml::table parse_config_text(std::string_view text, std::string_view source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw ConfigError(fmt::format("config error: {}:{}:{}: {}", source, where.line, where.column, e.description()));
  }
}

void apply_override(toml::table& root, std::string_view assignment) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0)
    throw ConfigError(fmt::format("--set expects key=value (e.g. silo.outlet_width=0.01), got '{}'", assignment));
  std::string key(assignment.substr(0, eq));
  key.erase(std::remove_if(key.begin(), key.end(), [](char c) { return c == ' '; }), key.end());
  const std::string value(assignment.substr(eq + 1));
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"v", value}};  // a bare word: a string
  }
  const auto parts = split_key(key);
  std::string blocked;
  toml::table* t = parent_table(root, parts, &blocked);
  if (!t) throw ConfigError(fmt::format("--set {}: '{}' is a value, not a table", key, blocked));
  t->insert_or_assign(parts.back(), std::move(*parsed.get("v")));
}

ConfigReader::ConfigReader(toml::table root) : root_(std::move(root)) {}

const toml::node* ConfigReader::find(std::string_view key) const { return find_path(root_, key); }

bool ConfigReader::has(std::string_view key) const { return find(key) != nullptr; }

bool ConfigReader::is_string(std::string_view key) const {
  const toml::node* n = find(key);
  return n != nullptr && n->is_string();
}

void ConfigReader::mark(std::string_view key) { used_.emplace_back(key); }

void ConfigReader::put(std::string_view key, toml::node&& value) {
  const auto parts = split_key(key);
  toml::table* t = parent_table(resolved_, parts, nullptr);
  value.visit([&](auto&& v) { t->insert_or_assign(parts.back(), std::move(v)); });
}

void ConfigReader::fail(std::string_view key, std::string_view value, std::string_view allowed) {
  throw ConfigError(fmt::format("config error: {} = {}: expected {}", key, value, allowed));
}

double ConfigReader::get_double(std::string_view key, std::optional<double> def, Range range, std::string_view unit) {
  mark(key);
  const std::string u = unit.empty() ? "" : fmt::format(" ({})", unit);
  double v = 0.0;
  if (const toml::node* n = find(key)) {
    if (auto d = n->value_exact<double>())
      v = *d;
    else if (auto i = n->value_exact<std::int64_t>())
      v = static_cast<double>(*i);
    else
      fail(key, node_text(*n), fmt::format("a number{}, not {}", u, type_name(*n)));
    if (!range.contains(v)) fail(key, node_text(*n), range.describe() + u);
  } else if (def) {
    v = *def;
  } else {
    throw ConfigError(fmt::format("config error: {} is missing: expected {}{}", key, range.describe(), u));
  }
  put(key, toml::value<double>(v));
  return v;
}

std::int64_t ConfigReader::get_int(std::string_view key, std::optional<std::int64_t> def, Range range) {
  mark(key);
  std::int64_t v = 0;
  if (const toml::node* n = find(key)) {
    if (auto i = n->value_exact<std::int64_t>())
      v = *i;
    else
      fail(key, node_text(*n), fmt::format("an integer, not {}", type_name(*n)));
    if (!range.contains(static_cast<double>(v))) fail(key, node_text(*n), "an integer: " + range.describe());
  } else if (def) {
    v = *def;
  } else {
    throw ConfigError(fmt::format("config error: {} is missing: expected an integer: {}", key, range.describe()));
  }
  put(key, toml::value<std::int64_t>(v));
  return v;
}

bool ConfigReader::get_bool(std::string_view key, std::optional<bool> def) {
  mark(key);
  bool v = false;
  if (const toml::node* n = find(key)) {
    if (auto b = n->value_exact<bool>())
      v = *b;
    else
      fail(key, node_text(*n), fmt::format("true or false, not {}", type_name(*n)));
  } else if (def) {
    v = *def;
  } else {
    throw ConfigError(fmt::format("config error: {} is missing: expected true or false", key));
  }
  put(key, toml::value<bool>(v));
  return v;
}

std::string ConfigReader::get_choice(std::string_view key, std::optional<std::string> def,
                                     const std::vector<std::string>& allowed) {
  mark(key);
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : " | ") + ('"' + a + '"');
  std::string v;
  if (const toml::node* n = find(key)) {
    if (auto s = n->value_exact<std::string>())
      v = *s;
    else
      fail(key, node_text(*n), "one of " + list + ", not " + type_name(*n));
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end()) fail(key, node_text(*n), "one of " + list);
  } else if (def) {
    v = *def;
  } else {
    throw ConfigError(fmt::format("config error: {} is missing: expected one of {}", key, list));
  }
  put(key, toml::value<std::string>(v));
  return v;
}

std::string ConfigReader::get_string(std::string_view key, std::optional<std::string> def, std::string_view what) {
  mark(key);
  std::string v;
  if (const toml::node* n = find(key)) {
    if (auto s = n->value_exact<std::string>())
      v = *s;
    else
      fail(key, node_text(*n), fmt::format("a string ({}), not {}", what, type_name(*n)));
  } else if (def) {
    v = *def;
  } else {
    throw ConfigError(fmt::format("config error: {} is missing: expected a string ({})", key, what));
  }
  put(key, toml::value<std::string>(v));
  return v;
}

std::vector<double> ConfigReader::get_double_list(std::string_view key, std::optional<std::vector<double>> def,
                                                  Range range, std::string_view unit) {
  mark(key);
  const std::string u = unit.empty() ? "" : fmt::format(" ({})", unit);
  std::vector<double> out;
  if (const toml::node* n = find(key)) {
    const toml::array* a = n->as_array();
    if (!a) fail(key, node_text(*n), fmt::format("an array of numbers{}, not {}", u, type_name(*n)));
    for (const auto& e : *a) {
      double v = 0.0;
      if (auto d = e.value_exact<double>())
        v = *d;
      else if (auto i = e.value_exact<std::int64_t>())
        v = static_cast<double>(*i);
      else
        fail(key, node_text(*n), fmt::format("an array of numbers{}; element {} is {}", u, node_text(e), type_name(e)));
      if (!range.contains(v))
        fail(key, node_text(*n), fmt::format("every element {}{}; {} is not", range.describe(), u, format_number(v)));
      out.push_back(v);
    }
  } else if (def) {
    out = *def;
  } else {
    throw ConfigError(fmt::format("config error: {} is missing: expected an array of numbers{}", key, u));
  }
  toml::array arr;
  for (double v : out) arr.push_back(v);
  put(key, std::move(arr));
  return out;
}

void ConfigReader::record(std::string_view key, double value) { put(key, toml::value<double>(value)); }
void ConfigReader::record(std::string_view key, std::string_view value) {
  put(key, toml::value<std::string>(std::string(value)));
}

void ConfigReader::finish() const {
  std::vector<std::string> present;
  collect_leaves(root_, "", present);
  for (const auto& key : present) {
    if (std::find(used_.begin(), used_.end(), key) != used_.end()) continue;
    std::string best;
    std::size_t best_d = 4;
    for (const auto& u : used_) {
      const std::size_t d = edit_distance(key, u);
      if (d < best_d) {
        best_d = d;
        best = u;
      }
    }
    const std::string hint = best.empty() ? "" : fmt::format(" (did you mean '{}'?)", best);
    const toml::node* n = find(key);
    throw ConfigError(fmt::format("config error: unknown key '{}' = {}{}", key, n ? node_text(*n) : "", hint));
  }
}

}  // namespace wetsilo
