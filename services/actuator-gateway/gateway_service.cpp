#include "gateway_service.hpp"

#include <cmath>
#include <iostream>

#include "scv/dds/periodic_timer.hpp"

namespace scv::services {
using namespace scv::dds;

ActuatorGatewayService::ActuatorGatewayService(ServiceNode& node, const ServiceContext& ctx)
    : node_(node),
      mode_(ctx.args.mode),
      tick_period_s_(ctx.scenario.tickPeriod()),
      ticks_(ctx.scenario.ticks()),
      crash_(ctx.bench, "actuator-gateway"),
      model_(ctx.scenario.actuator, trimInput(ctx.scenario)),
      held_command_(model_.applied()) {
  if (ctx.scenario.can.IsMap() && ctx.scenario.can["enabled"]) can_enabled_ = ctx.scenario.can["enabled"].as<bool>();
  if (can_enabled_) {
    // CAN SEAM: construct scv::can::GatewayCanLink from ctx.scenario.can here (and open DIR/can.log).
    throw std::invalid_argument("can.enabled: the CAN link is not wired into the gateway yet");
  }
  actuator_pub_ = node.participant().makeWriter<ActuatorState>();
  command_sub_ = node.participant().makeReader<ControlCommand>();
  command_sub_->start();
}

scv::hil::ActuatorOutput ActuatorGatewayService::applyCommand(double t, const scv::hil::Vec2& commanded) {
  // CAN SEAM: with can_enabled_, send `commanded` to the fin servos (link.sendFinCommand(t, commanded)),
  // and with actuator.source == can take the applied deflections from link.poll() instead of the model.
  (void)t;
  return model_.step(tick_period_s_, commanded);
}

void ActuatorGatewayService::publish(long tick, double t, const scv::hil::ActuatorOutput& out) {
  ActuatorState s;
  s.header().t_s(t);
  s.header().tick(tick);
  s.delta_f_rad(out.applied[0]);
  s.delta_c_rad(out.applied[1]);
  s.travel_saturated(out.travel_saturated);
  s.rate_saturated(out.rate_saturated);
  if (!actuator_pub_->publish(s)) throw DdsError("actuator-gateway: cannot publish state of tick " + std::to_string(tick));
  ++steps_;
}

int ActuatorGatewayService::Run() {
  command_sub_->waitMatched(1, std::chrono::seconds(30));
  actuator_pub_->waitMatched(2, std::chrono::seconds(30));  // plant + recorder
  node_.setState(ServiceState::kReady);
  return mode_ == Mode::kLockstep ? runLockstep() : runRealtime();
}

int ActuatorGatewayService::runLockstep() {
  for (long k = 0;; ++k) {
    auto cmd = node_.waitForTick(*command_sub_, k);
    if (!cmd) break;
    node_.setState(ServiceState::kRunning);
    crash_.atTick(k);
    const double t = tickTime(k, tick_period_s_);
    publish(k, t, applyCommand(t, scv::hil::Vec2(cmd->delta_f_rad(), cmd->delta_c_rad())));
    node_.ackTick(k, t);
    node_.setProgress(steps_, 0, 0.0, t);
  }
  node_.setState(ServiceState::kStopping);
  return 0;
}

int ActuatorGatewayService::runRealtime() {
  auto start = node_.waitStart();
  if (!start || start->phase() == static_cast<int>(ClockPhase::kStop)) return 0;
  PeriodicTimer timer(static_cast<int64_t>(std::llround(tick_period_s_ * 1e9)), start->epoch_monotonic_ns());
  node_.setState(ServiceState::kRunning);
  while (!shutdownRequested() && !node_.stopReceived()) {
    const uint64_t misses_before = timer.deadlineMisses();
    const long k = timer.waitNext();
    if (k >= ticks_) break;
    node_.logPeriod(k, timer.wakeLatencyNs(), timer.lastIntervalNs(), timer.deadlineMisses() > misses_before);
    crash_.atTick(k);
    if (auto c = command_sub_->takeLatest()) held_command_ = scv::hil::Vec2(c->delta_f_rad(), c->delta_c_rad());
    const double t = tickTime(k, tick_period_s_);
    publish(k, t, applyCommand(t, held_command_));
    node_.setProgress(steps_, timer.deadlineMisses(), timer.lastIntervalNs() * 1e-9, t);
  }
  node_.setProgress(steps_, timer.deadlineMisses(), timer.lastIntervalNs() * 1e-9, tickTime(ticks_, tick_period_s_));
  node_.setState(ServiceState::kStopping);
  node_.waitStop();
  return 0;
}

}  // namespace scv::services
