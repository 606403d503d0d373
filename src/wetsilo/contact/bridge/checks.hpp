// The argument checks that the bridge models (toroidal.cpp, capillary.cpp)
// share: each names the function, the argument, its value and unit, and
// what is allowed.
#pragma once

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "wetsilo/core/constants.hpp"

namespace wetsilo::bridge_checks {

/// value with 10 significant digits.
inline std::string fmt(double value) {
  std::ostringstream out;
  out.precision(10);
  out << value;
  return out.str();
}

/// Throws std::invalid_argument("WHERE: NAME = VALUE UNIT is out of range; allowed: RANGE").
[[noreturn]] inline void fail(const std::string& where, const std::string& name, double value,
                              const std::string& unit, const std::string& range) {
  throw std::invalid_argument(where + ": " + name + " = " + fmt(value) + unit + " is out of range; allowed: " + range);
}

inline void check_positive(const char* where, const char* name, double value, const char* unit) {
  if (!(value > 0.0) || !std::isfinite(value)) fail(where, name, value, unit, "finite and > 0");
}

inline void check_contact_angle(const char* where, double theta) {
  if (!(theta >= 0.0 && theta < 0.5 * kPi))
    fail(where, "contact_angle", theta, " rad", "[0, pi/2) = [0, " + fmt(0.5 * kPi) + ")");
}

}  // namespace wetsilo::bridge_checks
