#include "gateway_service.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "../common/realtime_loop.hpp"
#include "scv/dds/periodic_timer.hpp"
#include "scv/faults/hil_adapters.hpp"
#ifdef SCV_WITH_CAN
#include <fstream>

#include "scv/common/config.hpp"
#endif

namespace scv::services {
using namespace scv::dds;

ActuatorGatewayService::ActuatorGatewayService(ServiceNode& node, const ServiceContext& ctx)
    : node_(node),
      mode_(ctx.args.mode),
      tick_period_s_(ctx.scenario.tickPeriod()),
      decimation_(ctx.scenario.sensor_decimation),
      ticks_(ctx.scenario.ticks()),
      crash_(ctx.bench, "actuator-gateway"),
      model_(ctx.scenario.actuator, trimInput(ctx.scenario)),
      held_command_(model_.applied()),
      delivered_command_(model_.applied()),
      nominal_actuator_(ctx.scenario.actuator),
      faults_(node.participant(), "actuator-gateway", ctx.scenario),
      actuator_faults_(faults_.scheduled(), ctx.scenario.seed),
      watchdog_([&] {
        scv::faults::CommandWatchdogConfig w = ctx.bench.failsafe;  // bench.failsafe
        if (!ctx.bench.failsafe_trim_given) {  // trim: the model's u*
          const auto trim = trimInput(ctx.scenario);
          w.trim_rad = {trim[0], trim[1]};
        }
        return w;
      }()),
      tracking_(ctx.bench.tracking) {
#ifdef SCV_WITH_CAN
  // CAN (wired by the CAN issue): validate can: (bad keys -> ConfigError, exit 2), open the link and
  // DIR/can.log. A missing interface is not an error here: the link reports it and keeps retrying.
  try {
    const scv::can::CanLinkConfig can_cfg = scv::can::parseCanLinkConfig(ctx.scenario.can, ctx.scenario.file, SCV_CAN_SOURCE_DIR);
    can_enabled_ = can_cfg.enabled;
    if (can_enabled_) {
      can_link_ = std::make_unique<scv::can::GatewayCanLink>(can_cfg, can_cfg.log ? ctx.args.run_dir + "/can.log" : "");
      actuator_from_can_ = can_cfg.actuator_source == "can";
    }
  } catch (const scv::can::CanConfigError& e) {  // a bad can: key or DBC file: bad input (exit 2)
    if (!e.key.empty()) throw scv::common::ConfigError(e.file, e.key, e.line, e.reason);
    throw scv::common::ConfigError(ctx.scenario.file, "can.dbc", 0, e.what());
  }
  if (can_enabled_) {
    can_applied_.applied = model_.applied();
    can_run_dir_ = ctx.args.run_dir;
    if (!can_link_->ifaceUp()) std::cerr << "actuator-gateway: " << can_link_->lastError() << "\n";
  }
#else
  if (ctx.scenario.can.IsMap() && ctx.scenario.can["enabled"]) can_enabled_ = ctx.scenario.can["enabled"].as<bool>();
  if (can_enabled_) throw std::invalid_argument("can.enabled: this build has no CAN library (scv_can)");
#endif
  actuator_pub_ = std::make_unique<TopicOutput<ActuatorState>>(node.participant(), "actuator", faults_.scheduled(),
                                                              ctx.scenario.seed, mode_ == Mode::kLockstep);
  command_sub_ = std::make_unique<TickInput<ControlCommand>>(node.participant(), "command");
  // a service restarted in lockstep joins at the supervisor's tick
  first_tick_ = resumeLockstep(ctx.args, *command_sub_, *actuator_pub_);
  command_sub_->start();
  command_seq_ = std::make_unique<SequenceCheck>("command", "actuator-gateway");
}

scv::hil::ActuatorOutput ActuatorGatewayService::applyCommand(double t, const scv::hil::Vec2& commanded) {
#ifdef SCV_WITH_CAN
  if (can_link_) return applyOverCan(t, commanded);  // CAN (wired by the CAN issue)
#endif
  return scv::faults::stepWithFaults(actuator_faults_, model_, nominal_actuator_, t, tick_period_s_, delivered_command_);
}

void ActuatorGatewayService::tick(long k, double t, std::vector<Received<ControlCommand>> received) {
  faults_.dispatch(t, k, {&actuator_faults_, &actuator_pub_->faults()});
  faults_.advance(t, k, {&actuator_faults_, &actuator_pub_->faults()});
  // in arrival order; the watchdog also ignores a command stamped older than the newest it has
  for (const ControlCommand& cmd : command_seq_->screen(std::move(received), t, k, faults_))
    watchdog_.onCommand(t, cmd.header().t_s(), {cmd.delta_f_rad(), cmd.delta_c_rad()});
  const scv::faults::WatchdogOutput w = watchdog_.update(t);
  if (w.detection) faults_.publish(*w.detection, k);
  if (w.recovered) faults_.event(0, "failsafe_recovered", "gateway: commands are back, fail-safe left", t, k);
  held_command_ = scv::hil::Vec2(w.u[0], w.u[1]);
  // actuator.can_tx_failure: this tick's command frame fails (on the CAN path the link's
  // transmit-failure switch keeps it off the bus); the actuator keeps the last command it got
  tx_failed_ = actuator_faults_.canTransmitFails(t);
  if (!tx_failed_) delivered_command_ = held_command_;
  if (auto d = can_tx_.update(t, tx_failed_, "gateway: CAN transmit failed, the actuator keeps its last command"))
    faults_.publish(*d, k);
  const scv::hil::ActuatorOutput out = applyCommand(t, held_command_);
  for (const auto& d : tracking_.update(t, w.u, {out.applied[0], out.applied[1]})) faults_.publish(d, k);
  publish(k, t, out);
}

#ifdef SCV_WITH_CAN
// CAN (wired by the CAN issue): every command goes to the fin servos. With actuator_source = can the
// applied state is the servo's answer: in lockstep the answer to this very command (matched by its
// counter, waited for up to 1 s while the servo answers, can.feedback_timeout_s after a miss), in real time the newest usable feedback that
// is not older than that timeout; without one the previous state is held. Link errors never stop
// the loop: they are reported once per change and counted in DIR/can_stats.json.
scv::hil::ActuatorOutput ActuatorGatewayService::applyOverCan(double t, const scv::hil::Vec2& commanded) {
  can_link_->setTransmitFailure(tx_failed_);  // actuator.can_tx_failure: the frame is counted, not sent
  can_link_->sendFinCommand(t, commanded);
  scv::hil::ActuatorOutput out;
  if (!actuator_from_can_) {
    out = model_.step(tick_period_s_, delivered_command_);
    can_link_->poll();  // drain (and log) whatever the servos sent
  } else {
    std::optional<scv::can::ActuatorFeedback> fb;
    if (mode_ == Mode::kLockstep) {
      // A frame kept off the bus (actuator.can_tx_failure) has no answer to wait for: the servo keeps
      // its last command and the previous state is held. That is neither a feedback timeout nor a
      // sign that the servo stopped answering (the 1 s wait stays on for the next frame).
      if (!tx_failed_) {
        const double timeout = can_link_->config().feedback_timeout_s;
        fb = can_link_->awaitCommandAnswer(servo_answered_ ? std::max(timeout, kLockstepFeedbackWait_s) : timeout);
        servo_answered_ = fb.has_value();
      }
    } else {
      can_link_->poll();
      const auto& latest = can_link_->latestFeedback();
      if (latest && scv::can::systemClock().now() - latest->rx_time <= can_link_->config().feedback_timeout_s) fb = latest;
    }
    if (fb) {
      const scv::can::ServoStatus& st = fb->values.status;
      can_applied_.applied = fb->values.measured;
      can_applied_.travel_saturated = {st.fin_travel_limit, st.cav_travel_limit};
      can_applied_.rate_saturated = {st.fin_rate_limit, st.cav_rate_limit};
    }
    out = can_applied_;
  }
  if (can_link_->lastError() != can_reported_error_) {
    can_reported_error_ = can_link_->lastError();
    std::cerr << "actuator-gateway: " << (can_reported_error_.empty() ? "CAN interface " + can_link_->config().iface + " is back" : can_reported_error_) << "\n";
  }
  return out;
}

void ActuatorGatewayService::finishCan() {
  if (!can_link_) return;
  const std::string json = scv::can::statsJson(can_link_->stats());
  std::ofstream(can_run_dir_ + "/can_stats.json") << json << "\n";
  std::cerr << "actuator-gateway: CAN " << json << "\n";
}
#endif

void ActuatorGatewayService::publish(long tick, double t, const scv::hil::ActuatorOutput& out) {
  ActuatorState s;
  s.header().t_s(t);
  s.header().tick(tick);
  s.delta_f_rad(out.applied[0]);
  s.delta_c_rad(out.applied[1]);
  s.travel_saturated(out.travel_saturated);
  s.rate_saturated(out.rate_saturated);
  actuator_pub_->send(s, t, tick);
  ++steps_;
}

int ActuatorGatewayService::Run() {
  command_sub_->reader().waitMatched(1, std::chrono::seconds(30));
  actuator_pub_->waitMatched(2);  // plant + recorder
  faults_.waitMatched();
  node_.setState(ServiceState::kReady);
  const int rc = mode_ == Mode::kLockstep ? runLockstep() : runRealtime();
#ifdef SCV_WITH_CAN
  finishCan();  // CAN (wired by the CAN issue): DIR/can_stats.json
#endif
  return rc;
}

int ActuatorGatewayService::runLockstep() {
  for (long k = first_tick_;; ++k) {
    auto cmds = waitTickSamples(node_, *command_sub_, k);
    if (!cmds) break;
    node_.setState(ServiceState::kRunning);
    crash_.atTick(k);
    const double t = tickTime(k, tick_period_s_);
    tick(k, t, std::move(*cmds));
    node_.ackTick(k, t);
    node_.setProgress(steps_, 0, 0.0, t);
  }
  node_.setState(ServiceState::kStopping);
  return 0;
}

int ActuatorGatewayService::runRealtime() {
  RealtimeLoop loop(node_, tick_period_s_, tick_period_s_, RealtimePhase::kGateway);
  if (!loop.waitStart()) return 0;
  for (long k; loop.next(ticks_, k);) {
    loop.logWake(k);
    crash_.atTick(k);
    const double t = tickTime(k, tick_period_s_);
    // On a control step, wait a little for this tick's command (RealtimePhase::kGatewayCommandWait):
    // one that arrives just after the wake-up is still applied in its own tick.
    if (k % decimation_ == 0) {
      tick(k, t, command_sub_->takeAllAwaiting(k, loop.afterWake(k, RealtimePhase::kGatewayCommandWait)));
    } else {
      tick(k, t, command_sub_->takeAll());
    }
    node_.setProgress(steps_, loop.timer().deadlineMisses(), loop.lastIntervalS(), t);
  }
  loop.finish(steps_, loop.timer().deadlineMisses(), tickTime(ticks_, tick_period_s_));
  return 0;
}

}  // namespace scv::services
