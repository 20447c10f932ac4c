#pragma once
// scv-actuator-gateway: turns control commands into applied deflections through the gateway's tick
// (scv::hil::GatewayTick: command watchdog, actuator faults, tracking monitor) and publishes
// ActuatorState. The actuator is the model (scv::hil::ModelActuator: travel and rate limits,
// first-order lag) or, with can.enabled, the fin servos over SocketCAN (can_actuator.hpp).
// Lockstep: one actuator step of one bench tick per command, in tick order. Real time: every bench
// tick, with the newest command held.
#include <memory>
#include <vector>

#include "../common/service_faults.hpp"
#include "../common/service_loop.hpp"
#include "../common/service_setup.hpp"
#include "../common/topic_output.hpp"
#include "scv/dds/participant.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/dds/tick_input.hpp"
#include "scv/hil/gateway_tick.hpp"

namespace scv::services {

class ActuatorGatewayService {
 public:
  ActuatorGatewayService(scv::dds::ServiceNode& node, const ServiceContext& ctx);
  int Run();

 private:
  // One gateway tick: the commands received this tick (0, 1 or several), the gateway's tick, publish.
  void tick(long k, double t, std::vector<scv::dds::Received<scv::dds::ControlCommand>> received);
  void publish(long tick, double t, const scv::hil::ActuatorOutput& out);

  // publications
  std::unique_ptr<TopicOutput<scv::dds::ActuatorState>> actuator_pub_;  // comm faults on "actuator"
  // subscriptions: commands, sequence-checked (duplicates and older ones left out)
  std::unique_ptr<scv::dds::TickInput<scv::dds::ControlCommand>> command_sub_;
  SequenceCheck command_seq_{"command", "actuator-gateway"};
  // parameters
  long first_tick_ = 0;  // lockstep: the first tick this process takes (> 0: restarted, --resume)
  double tick_period_s_;
  long decimation_;  // bench ticks per control step: the ticks that carry a command
  long ticks_;
  // the gateway's tick and the faults (docs/faults.md): actuator faults, watchdog, tracking, CAN transmit
  ServiceFaults faults_;
  scv::hil::GatewayTick gateway_;
  // perf counters
  uint64_t steps_ = 0;
  ServiceLoop loop_;
};

}  // namespace scv::services
