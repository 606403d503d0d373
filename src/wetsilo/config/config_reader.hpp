// Typed, validated access to a TOML config (docs/architecture.md).
//
// Every value is read through one of the get_* calls, which names its key,
// its default, its allowed range and its unit. Reading marks the key used
// and records the value (default or given) in the resolved table that each
// run writes next to its results. finish() rejects every key that nothing
// read, so a typo never silently falls back to a default.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "wetsilo/core/range.hpp"

namespace wetsilo {

/// A configuration error: the message names the key, the value and what is allowed.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses a TOML file; a syntax error becomes a ConfigError with file:line:col.
toml::table parse_config_file(const std::string& path);
/// Parses TOML text (for tests and --set).
toml::table parse_config_text(std::string_view text, std::string_view source);
/// Applies one `--set key=value` override (value in TOML syntax; a bare word
/// is taken as a string).
void apply_override(toml::table& root, std::string_view assignment);

/// "a.b.c" -> {"a", "b", "c"}.
std::vector<std::string> split_key(std::string_view key);
/// The node at dotted `key` under `root`, or nullptr.
const toml::node* find_path(const toml::table& root, std::string_view key);
/// The table that holds the last part of `parts`, creating tables on the way;
/// nullptr when a value stands where a table is needed (its name in *blocked).
toml::table* parent_table(toml::table& root, const std::vector<std::string>& parts, std::string* blocked);

class ConfigReader {
 public:
  explicit ConfigReader(toml::table root);

  double get_double(std::string_view key, std::optional<double> def, Range range, std::string_view unit);
  std::int64_t get_int(std::string_view key, std::optional<std::int64_t> def, Range range);
  bool get_bool(std::string_view key, std::optional<bool> def);
  std::string get_choice(std::string_view key, std::optional<std::string> def,
                         const std::vector<std::string>& allowed);
  std::string get_string(std::string_view key, std::optional<std::string> def, std::string_view what);
  std::vector<double> get_double_list(std::string_view key, std::optional<std::vector<double>> def, Range range,
                                      std::string_view unit);
  [[nodiscard]] bool has(std::string_view key) const;
  /// True when the key is present and holds a string.
  [[nodiscard]] bool is_string(std::string_view key) const;
  /// Records a value derived from others (e.g. the time step) in the resolved config.
  void record(std::string_view key, double value);
  void record(std::string_view key, std::string_view value);

  /// Throws for every key present in the file that no get_* call read.
  void finish() const;
  [[nodiscard]] const toml::table& resolved() const { return resolved_; }

  [[noreturn]] static void fail(std::string_view key, std::string_view value, std::string_view allowed);

 private:
  const toml::node* find(std::string_view key) const;
  void mark(std::string_view key);
  void put(std::string_view key, toml::node&& value);

  toml::table root_;
  toml::table resolved_;
  std::vector<std::string> used_;
};

/// The text of a TOML node as it would appear in a file (for messages).
std::string node_text(const toml::node& n);

}  // namespace wetsilo
