#include "wetsilo/core/range.hpp"

#include <cmath>

#include <fmt/format.h>

namespace wetsilo {

std::string format_number(double v) { return fmt::format("{}", v); }

bool Range::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (min && (min_open ? v <= *min : v < *min)) return false;
  if (max && (max_open ? v >= *max : v > *max)) return false;
  return true;
}

std::string Range::describe() const {
  if (min && max)
    return fmt::format("a value in {}{}, {}{}", min_open ? "(" : "[", format_number(*min), format_number(*max),
                       max_open ? ")" : "]");
  if (min) return fmt::format("a value {} {}", min_open ? ">" : ">=", format_number(*min));
  if (max) return fmt::format("a value {} {}", max_open ? "<" : "<=", format_number(*max));
  return "a finite number";
}

}  // namespace wetsilo
