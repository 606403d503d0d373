// How a contact law reads its own parameters (docs/architecture.md §3, "Adding a cohesion
// law"). A law's file names its keys and reads them through LawParams, which
// knows nothing of TOML: the config reader implements it over the config's
// `contact.*` keys (config/silo_config.cpp), ParamMap over a plain map (tests,
// programs, and the values a config read keeps for the run). Every error a
// law raises through it names the key, the value and what is allowed.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "wetsilo/core/range.hpp"

namespace wetsilo {

/// One parameter key a law may read, and when it does (empty: always).
struct LawKey {
  std::string_view name;
  std::string_view when;  ///< e.g. "with max_bridge_force = \"toroidal\""
};

/// What a law may need to know of the sample to check or derive its values.
struct LawContext {
  double radius_min = 0.0;  ///< m; 0: unknown (the checks that need it are skipped)
  double radius_max = 0.0;
  [[nodiscard]] bool known() const { return radius_max > 0.0; }
};

class LawParams {
 public:
  virtual ~LawParams() = default;
  /// A number in `range` (its unit for the messages); def when absent, an
  /// error naming the key when absent without one.
  virtual double number(std::string_view key, std::optional<double> def, Range range, std::string_view unit) = 0;
  virtual bool flag(std::string_view key, bool def) = 0;
  /// A text value that must be one of `allowed`.
  virtual std::string choice(std::string_view key, const std::vector<std::string>& allowed) = 0;
  [[nodiscard]] virtual bool has(std::string_view key) const = 0;
  /// The key is present and holds text (e.g. max_bridge_force = "toroidal").
  [[nodiscard]] virtual bool is_text(std::string_view key) const = 0;
  /// Records a value the law derived (kept with the run's resolved config).
  virtual void record(std::string_view key, double value) = 0;
  /// The key as a user writes it ("contact.max_bridge_force").
  [[nodiscard]] virtual std::string full_key(std::string_view key) const = 0;
  /// Throws the reader's error for `message` (which names the key and value).
  [[noreturn]] virtual void fail(const std::string& message) const = 0;
  [[nodiscard]] virtual LawContext context() const = 0;
};

/// LawParams over a map of values. Also the form in which a run keeps the
/// values a config gave its law (ContactSpec::params): they are read again,
/// with the same checks, whenever a simulation is made from the spec.
class ParamMap final : public LawParams {
 public:
  using Value = std::variant<double, bool, std::string>;
  ParamMap& set(std::string_view key, Value v);
  void set_context(LawContext c) { context_ = c; }
  [[nodiscard]] const std::map<std::string, Value, std::less<>>& values() const { return values_; }
  /// The keys set that no read has asked for (an unused key is an error).
  [[nodiscard]] std::vector<std::string> unread() const;
  void forget_reads() { read_.clear(); }

  double number(std::string_view key, std::optional<double> def, Range range, std::string_view unit) override;
  bool flag(std::string_view key, bool def) override;
  std::string choice(std::string_view key, const std::vector<std::string>& allowed) override;
  [[nodiscard]] bool has(std::string_view key) const override;
  [[nodiscard]] bool is_text(std::string_view key) const override;
  /// Kept apart from the values (not a key a law reads).
  void record(std::string_view key, double value) override { derived_.insert_or_assign(std::string(key), value); }
  /// The number `key` holds, else the one a law derived for it (recorded as
  /// KEY_derived, e.g. a toroidal F_cmax), else def.
  [[nodiscard]] double number_or(std::string_view key, double def) const;
  [[nodiscard]] std::string full_key(std::string_view key) const override { return "contact." + std::string(key); }
  [[noreturn]] void fail(const std::string& message) const override;
  [[nodiscard]] LawContext context() const override { return context_; }

  friend bool operator==(const ParamMap& a, const ParamMap& b) { return a.values_ == b.values_; }

 private:
  const Value* find(std::string_view key);
  std::map<std::string, Value, std::less<>> values_;
  std::set<std::string, std::less<>> read_;
  std::map<std::string, double, std::less<>> derived_;
  LawContext context_;
};

/// "only bond, bridge_linear (with ...) do": the laws whose keys name `key`.
struct LawKeyOwner {
  std::string_view law;
  std::span<const LawKey> keys;
};
std::string key_owners(std::string_view key, std::span<const LawKeyOwner> laws);

}  // namespace wetsilo
