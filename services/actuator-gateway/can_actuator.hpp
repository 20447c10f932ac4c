#pragma once
// The gateway's actuator when the scenario's can.enabled is set: every command goes to the fin
// servos over SocketCAN (scv::can::GatewayCanLink, docs/can.md). With can.actuator_source = model
// the applied deflections come from the actuator model as without CAN; with `can` they are the
// servos' answer: in lockstep the answer to this very command (matched by its counter), in real
// time the newest usable feedback not older than can.feedback_timeout_s; without one the previous
// state is held. Link errors never stop the loop: they are reported once per change and counted in
// DIR/can_stats.json (finish()).
//
// Built with scv_can only (services/CMakeLists.txt); without it makeCanActuator refuses can.enabled.
#include <memory>

#include "../common/service_setup.hpp"
#include "scv/hil/gateway_tick.hpp"

namespace scv::services {

// nullptr when the scenario's can.enabled is off. Throws scv::common::ConfigError on a bad can:
// section (exit 2), std::invalid_argument for can.enabled in a build without CAN.
std::unique_ptr<scv::hil::Actuator> makeCanActuator(const ServiceContext& ctx, const scv::hil::Vec2& trim);

}  // namespace scv::services
