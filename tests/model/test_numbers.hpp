#pragma once
// Comparing with numbers printed in the notes/paper: a number printed with k decimals is known to
// +/- half a unit in its last place, so that is the tolerance (plus round-off).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace scv::test {
inline double printedTolerance(const std::string& printed) {
  const auto dot = printed.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(printed.size() - dot - 1);
  return 0.5 * std::pow(10.0, -decimals) * (1 + 1e-9) + 1e-12;
}
inline ::testing::AssertionResult matchesPrinted(double value, const std::string& printed) {
  const double ref = std::stod(printed), tol = printedTolerance(printed);
  if (std::abs(value - ref) <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << value << " differs from the printed " << printed << " by " << value - ref
                                       << " (tolerance " << tol << ")";
}
}  // namespace scv::test
