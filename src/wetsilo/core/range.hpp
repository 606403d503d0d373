// An allowed range of a numeric parameter, and how an error message names it.
// Shared by the config reader (config/config_reader.hpp) and the contact laws'
// own parameter reading (contact/law_params.hpp).
#pragma once

#include <optional>
#include <string>

namespace wetsilo {

struct Range {
  std::optional<double> min;
  std::optional<double> max;
  bool min_open = false;  ///< min itself is not allowed
  bool max_open = false;
  static Range positive() { return {0.0, std::nullopt, true, false}; }
  static Range non_negative() { return {0.0, std::nullopt, false, false}; }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Range any() { return {}; }
  [[nodiscard]] bool contains(double v) const;
  /// "a value > 0", "a value in [0, 1]", ... (for "expected ..." messages).
  [[nodiscard]] std::string describe() const;
};

/// A number as the messages print it (shortest round-trip form).
std::string format_number(double v);

}  // namespace wetsilo
