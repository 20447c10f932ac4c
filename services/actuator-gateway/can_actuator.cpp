#include "can_actuator.hpp"

#include <algorithm>
#include <fstream>
#include <iostream>

#include "scv/can/gateway_link.hpp"
#include "scv/common/config.hpp"

namespace scv::services {

namespace {

class CanActuator : public scv::hil::Actuator {
 public:
  CanActuator(const scv::can::CanLinkConfig& cfg, const ServiceContext& ctx, const scv::hil::Vec2& trim)
      : link_(cfg, cfg.log ? ctx.args.run_dir + "/can.log" : ""),
        lockstep_(ctx.args.mode == scv::dds::Mode::kLockstep),
        from_can_(cfg.actuator_source == "can"),
        model_(ctx.scenario.actuator, trim),
        run_dir_(ctx.args.run_dir) {
    applied_.applied = trim;
    // A missing interface is not an error here: the link reports it and keeps retrying.
    if (!link_.ifaceUp()) std::cerr << "actuator-gateway: " << link_.lastError() << "\n";
    if (!link_.setupReport().empty()) std::cerr << "actuator-gateway: " << link_.setupReport() << "\n";
  }

  scv::hil::ActuatorOutput step(const Demand& d, scv::faults::ActuatorFaultApplier&) override {
    link_.setTransmitFailure(d.tx_failed);  // actuator.can_tx_failure: the frame is counted, not sent
    link_.sendFinCommand(d.t, d.commanded);
    scv::hil::ActuatorOutput out;
    if (!from_can_) {
      out = model_.step(d.dt, d.delivered);
      link_.poll();  // drain (and log) whatever the servos sent
    } else {
      if (auto fb = feedback(d)) {
        const scv::can::ServoStatus& st = fb->values.status;
        applied_.applied = fb->values.measured;
        applied_.travel_saturated = {st.fin_travel_limit, st.cav_travel_limit};
        applied_.rate_saturated = {st.fin_rate_limit, st.cav_rate_limit};
      }
      out = applied_;
    }
    for (const std::string& line : link_.takeReports()) std::cerr << "actuator-gateway: " << line << "\n";
    if (link_.lastError() != reported_error_) {
      reported_error_ = link_.lastError();
      std::cerr << "actuator-gateway: "
                << (reported_error_.empty() ? "CAN interface " + link_.config().iface + " is back" : reported_error_)
                << "\n";
    }
    return out;
  }

  void finish() override {
    const std::string json = scv::can::statsJson(link_.stats());
    std::ofstream(run_dir_ + "/can_stats.json") << json << "\n";
    std::cerr << "actuator-gateway: CAN " << json << "\n";
  }

 private:
  std::optional<scv::can::ActuatorFeedback> feedback(const Demand& d) {
    if (lockstep_) {
      // A frame kept off the bus (actuator.can_tx_failure) has no answer to wait for: the servo
      // keeps its last command and the previous state is held. That is neither a feedback timeout
      // nor a sign that the servo stopped answering (the long wait stays on for the next frame).
      if (d.tx_failed) return std::nullopt;
      const double timeout = link_.config().feedback_timeout_s;
      const uint64_t accepted = link_.stats().rx_accepted;
      auto fb = link_.awaitCommandAnswer(servo_answered_ ? std::max(timeout, kLockstepFeedbackWait_s) : timeout);
      // Alive: it answered this command, or at least sent good feedback meanwhile (e.g. its answer to
      // a command it rejected, after lost frames: the counter rule's resynchronisation).
      servo_answered_ = fb.has_value() || link_.stats().rx_accepted > accepted;
      return fb;
    }
    link_.poll();
    const auto& latest = link_.latestFeedback();
    if (latest && scv::can::systemClock().now() - latest->rx_time <= link_.config().feedback_timeout_s) return latest;
    return std::nullopt;
  }

  scv::can::GatewayCanLink link_;
  bool lockstep_;
  bool from_can_;                     // can.actuator_source = can: the applied state is the servos' feedback
  scv::hil::ActuatorModel model_;     // can.actuator_source = model
  scv::hil::ActuatorOutput applied_;  // the last state from feedback, held when an answer is missing
  // Lockstep: the servo answered the previous command, so its answer to this one is waited for up
  // to kLockstepFeedbackWait_s (virtual time has no deadline, and a slow machine, the qemu TCG guest
  // under load, answers later than can.feedback_timeout_s); after a miss the short timeout again,
  // so that a dead servo does not cost a second per tick.
  bool servo_answered_ = true;
  static constexpr double kLockstepFeedbackWait_s = 1.0;
  std::string run_dir_;
  std::string reported_error_;
};

}  // namespace

std::unique_ptr<scv::hil::Actuator> makeCanActuator(const ServiceContext& ctx, const scv::hil::Vec2& trim) {
  scv::can::CanLinkConfig cfg;
  try {
    cfg = scv::can::parseCanLinkConfig(ctx.scenario.can, ctx.scenario.file, SCV_CAN_SOURCE_DIR);
  } catch (const scv::can::CanConfigError& e) {  // a bad can: key or DBC file: bad input (exit 2)
    if (!e.key.empty()) throw scv::common::ConfigError(e.file, e.key, e.line, e.reason);
    throw scv::common::ConfigError(ctx.scenario.file, "can.dbc", 0, e.what());
  }
  if (!cfg.enabled) return nullptr;
  return std::make_unique<CanActuator>(cfg, ctx, trim);
}

}  // namespace scv::services
