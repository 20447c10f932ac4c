// makeCanActuator in a build without the CAN library (scv_can): can.enabled is refused.
#include <stdexcept>

#include "can_actuator.hpp"

namespace scv::services {

std::unique_ptr<scv::hil::Actuator> makeCanActuator(const ServiceContext& ctx, const scv::hil::Vec2&) {
  const YAML::Node& can = ctx.scenario.can;
  if (can.IsMap() && can["enabled"] && can["enabled"].as<bool>())
    throw std::invalid_argument("can.enabled: this build has no CAN library (scv_can)");
  return nullptr;
}

}  // namespace scv::services
