#include "scv/hil/reference.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace scv::hil {

ReferenceGenerator::ReferenceGenerator(ReferenceSpec spec) : spec_(std::move(spec)) {
  if (spec_.type != "step" && spec_.type != "sine" && spec_.type != "constant")
    throw std::invalid_argument("reference type '" + spec_.type + "' is not one of step, sine, constant");
}

Vec4 ReferenceGenerator::at(double t) const {
  double z = spec_.offset_m;
  if (spec_.type == "step") {
    if (t >= spec_.start_s) z += spec_.amplitude_m;
  } else if (spec_.type == "sine") {
    if (t >= spec_.start_s)
      z += spec_.amplitude_m * std::sin(2.0 * std::numbers::pi * spec_.frequency_hz * (t - spec_.start_s));
  }
  return Vec4(z, 0.0, 0.0, 0.0);
}

}  // namespace scv::hil
