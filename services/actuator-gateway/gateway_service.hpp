#pragma once
// scv-actuator-gateway: turns control commands into applied deflections through
// scv::hil::ActuatorModel (travel and rate limits, first-order lag) and publishes ActuatorState.
// Lockstep: one actuator step of one bench tick per command, in tick order. Real time: every bench
// tick, with the newest command held.
//
// CAN seam (issue: the CAN bus): the scenario's `can:` section configures scv::can::GatewayCanLink;
// with can.enabled the gateway also sends each command to the fin servos over SocketCAN, and with
// actuator.source = can the applied deflections come from the servos' feedback frames instead of
// the model. See applyCommand() — the only place that needs to change.
#include <memory>

#include "../common/service_faults.hpp"
#include "../common/service_setup.hpp"
#include "../common/topic_output.hpp"
#include "scv/faults/detectors.hpp"
#include "scv/dds/participant.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/dds/tick_input.hpp"
#include "scv/hil/actuator_model.hpp"
#ifdef SCV_WITH_CAN  // CAN (wired by the CAN issue): defined when scv_can is built, see services/fin-servo/CMakeLists.txt
#include "scv/can/gateway_link.hpp"
#endif

namespace scv::services {

class ActuatorGatewayService {
 public:
  ActuatorGatewayService(scv::dds::ServiceNode& node, const ServiceContext& ctx);
  int Run();

 private:
  int runLockstep();
  int runRealtime();
  // One bench tick of the actuators with `commanded` held; returns what is applied.
  scv::hil::ActuatorOutput applyCommand(double t, const scv::hil::Vec2& commanded);
  void publish(long tick, double t, const scv::hil::ActuatorOutput& out);

  scv::dds::ServiceNode& node_;
  // publications
  std::unique_ptr<TopicOutput<scv::dds::ActuatorState>> actuator_pub_;  // comm faults on "actuator"
  // subscriptions: commands, sequence-checked (duplicates and older ones left out)
  std::unique_ptr<scv::dds::TickInput<scv::dds::ControlCommand>> command_sub_;
  std::unique_ptr<SequenceCheck> command_seq_;
  // parameters
  scv::dds::Mode mode_;
  long first_tick_ = 0;  // lockstep: the first tick this process takes (> 0: restarted, --resume)
  double tick_period_s_;
  long decimation_;  // bench ticks per control step: the ticks that carry a command
  long ticks_;
  bool can_enabled_ = false;  // can.enabled (the CAN link is wired by the CAN issue)
#ifdef SCV_WITH_CAN
  // CAN (wired by the CAN issue): the link to the fin servos, and whether the applied deflections
  // come from their feedback (can.actuator_source = can) instead of model_.
  std::unique_ptr<scv::can::GatewayCanLink> can_link_;
  bool actuator_from_can_ = false;
  scv::hil::ActuatorOutput can_applied_;  // last state from feedback, held when an answer is missing
  // lockstep: the servo answered the previous command (then its answer to this one is waited for
  // up to kLockstepFeedbackWait_s: virtual time has no deadline, and a slow machine (the qemu TCG
  // guest under load) answers later than can.feedback_timeout_s); after a miss, the short timeout
  // again, so that a dead servo does not cost a second per tick
  bool servo_answered_ = true;
  static constexpr double kLockstepFeedbackWait_s = 1.0;
  std::string can_run_dir_;
  std::string can_reported_error_;
  scv::hil::ActuatorOutput applyOverCan(double t, const scv::hil::Vec2& commanded);
  void finishCan();
#endif
  CrashSwitch crash_;
  // the actuator model
  scv::hil::ActuatorModel model_;
  scv::hil::Vec2 held_command_;
  // the last command that reached the actuator: held_command_ unless actuator.can_tx_failure
  // failed its frame (then the actuator keeps what it had)
  scv::hil::Vec2 delivered_command_;
  bool tx_failed_ = false;  // this tick's frame fails
  scv::hil::ActuatorConfig nominal_actuator_;
  // faults (docs/faults.md): actuator faults on the model, the command watchdog (fail-safe hold or
  // trim when commands stop for timeout_periods control periods), the tracking monitor (settings:
  // the scenario's bench.failsafe and bench.tracking) and the CAN transmit-error report
  ServiceFaults faults_;
  scv::faults::ActuatorFaultApplier actuator_faults_;
  scv::faults::CommandWatchdog watchdog_;
  scv::faults::ActuatorTrackingMonitor tracking_;
  scv::faults::CanTransmitMonitor can_tx_;
  // One gateway tick: the commands received this tick (0, 1 or several), watchdog, faults, model, publish.
  void tick(long k, double t, std::vector<scv::dds::Received<scv::dds::ControlCommand>> received);
  // perf counters
  uint64_t steps_ = 0;
};

}  // namespace scv::services
