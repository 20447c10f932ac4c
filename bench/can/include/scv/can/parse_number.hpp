#pragma once
// A whole string as a double (std::stod with the rest of the string checked): the CAN tools' and
// the servo's option values. nullopt when it is not one number.
#include <charconv>
#include <optional>
#include <string>

namespace scv::can {

inline std::optional<double> parseNumber(const std::string& s) {
  size_t used = 0;
  double d = 0;
  try {
    d = std::stod(s, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used != s.size()) return std::nullopt;
  return d;
}

// A whole string as a decimal integer in [lo, hi]; nullopt when it is not one, or out of range
// (std::stoi would throw a bare "stoi" for 99999999999, which names neither the file nor the field).
inline std::optional<long long> parseInteger(const std::string& s, long long lo, long long hi) {
  long long v = 0;
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, v);
  if (s.empty() || ec != std::errc() || ptr != end || v < lo || v > hi) return std::nullopt;
  return v;
}

}  // namespace scv::can
