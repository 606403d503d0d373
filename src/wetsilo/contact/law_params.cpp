#include "wetsilo/contact/law_params.hpp"

#include <stdexcept>

#include <fmt/format.h>

namespace wetsilo {

ParamMap& ParamMap::set(std::string_view key, Value v) {
  values_.insert_or_assign(std::string(key), std::move(v));
  return *this;
}

std::vector<std::string> ParamMap::unread() const {
  std::vector<std::string> keys;
  for (const auto& [k, v] : values_)
    if (!read_.contains(k)) keys.push_back(k);
  return keys;
}

const ParamMap::Value* ParamMap::find(std::string_view key) {
  read_.emplace(key);
  const auto it = values_.find(key);
  return it == values_.end() ? nullptr : &it->second;
}

void ParamMap::fail(const std::string& message) const { throw std::invalid_argument("contact law: " + message); }

double ParamMap::number(std::string_view key, std::optional<double> def, Range range, std::string_view unit) {
  const std::string u = unit.empty() ? "" : fmt::format(" ({})", unit);
  const Value* v = find(key);
  if (!v) {
    if (def) return *def;
    fail(fmt::format("{} is missing: expected {}{}", full_key(key), range.describe(), u));
  }
  const double* d = std::get_if<double>(v);
  if (!d) fail(fmt::format("{} is not a number: expected {}{}", full_key(key), range.describe(), u));
  if (!range.contains(*d)) fail(fmt::format("{} = {}: expected {}{}", full_key(key), format_number(*d), range.describe(), u));
  return *d;
}

bool ParamMap::flag(std::string_view key, bool def) {
  const Value* v = find(key);
  if (!v) return def;
  const bool* b = std::get_if<bool>(v);
  if (!b) fail(fmt::format("{} is not a boolean", full_key(key)));
  return *b;
}

std::string ParamMap::choice(std::string_view key, const std::vector<std::string>& allowed) {
  const Value* v = find(key);
  const std::string* s = v ? std::get_if<std::string>(v) : nullptr;
  for (const auto& a : allowed)
    if (s && *s == a) return *s;
  fail(fmt::format("{}: expected one of \"{}\"", full_key(key), fmt::join(allowed, "\" | \"")));
}

double ParamMap::number_or(std::string_view key, double def) const {
  if (const auto it = values_.find(key); it != values_.end())
    if (const double* d = std::get_if<double>(&it->second)) return *d;
  if (const auto it = derived_.find(std::string(key) + "_derived"); it != derived_.end()) return it->second;
  return def;
}

bool ParamMap::has(std::string_view key) const { return values_.contains(key); }

bool ParamMap::is_text(std::string_view key) const {
  const auto it = values_.find(key);
  return it != values_.end() && std::holds_alternative<std::string>(it->second);
}

std::string key_owners(std::string_view key, std::span<const LawKeyOwner> laws) {
  std::vector<std::string> who;
  for (const LawKeyOwner& l : laws)
    for (const LawKey& k : l.keys)
      if (k.name == key) who.push_back(k.when.empty() ? std::string(l.law) : fmt::format("{} {}", l.law, k.when));
  return fmt::format("{}", fmt::join(who, ", "));
}

}  // namespace wetsilo
