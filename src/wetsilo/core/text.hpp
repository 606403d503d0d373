// Reading the CSV files wetsilo writes: fields split at a separator, numbers
// read back with std::from_chars (the exact inverse of fmt's shortest
// round-trip "{}", so a file read back gives the same bits).
#pragma once

#include <charconv>
#include <string_view>
#include <system_error>
#include <vector>

namespace wetsilo {

/// The whole of `s` as a number of type T; false for an empty field, trailing text or a value out of range.
template <typename T>
bool parse_number(std::string_view s, T& out) {
  if (s.empty()) return false;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc{} && p == s.data() + s.size();
}

/// Splits a line at each `sep` (an empty field stays).
inline std::vector<std::string_view> split_fields(std::string_view s, char sep = ',') {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t i = s.find(sep, start);
    out.push_back(s.substr(start, i == std::string_view::npos ? std::string_view::npos : i - start));
    if (i == std::string_view::npos) return out;
    start = i + 1;
  }
}

}  // namespace wetsilo
