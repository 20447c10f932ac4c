#pragma once
// A whole string as a double (std::stod with the rest of the string checked): the CAN tools' and
// the servo's option values. nullopt when it is not one number.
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

}  // namespace scv::can
