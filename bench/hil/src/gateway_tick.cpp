#include "scv/hil/gateway_tick.hpp"

#include "scv/hil/fault_adapters.hpp"

namespace scv::hil {

ActuatorOutput ModelActuator::step(const Demand& d, scv::faults::ActuatorFaultApplier& faults) {
  return stepWithFaults(faults, model_, nominal_, d.t, d.dt, d.delivered);
}

namespace {
scv::faults::CommandWatchdogConfig watchdogConfig(const BenchSettings& b, const Vec2& trim) {
  scv::faults::CommandWatchdogConfig w = b.failsafe;
  if (!b.failsafe_trim_given) w.trim_rad = {trim[0], trim[1]};
  return w;
}
}  // namespace

GatewayTick::GatewayTick(const Scenario& s, const BenchSettings& b, const std::vector<scv::faults::FaultSpec>& faults,
                         const Vec2& trim, std::unique_ptr<Actuator> actuator)
    : actuator_(std::move(actuator)),
      tick_s_(s.tickPeriod()),
      faults_(faults, s.seed),
      watchdog_(watchdogConfig(b, trim)),
      tracking_(b.tracking),
      delivered_(trim) {}

ActuatorOutput GatewayTick::step(long tick, double t, const std::vector<GatewayCommand>& commands, TickReport& report) {
  for (const GatewayCommand& c : commands) watchdog_.onCommand(t, c.stamp_s, c.u);
  const scv::faults::WatchdogOutput w = watchdog_.update(t);
  if (w.detection) report.detection(*w.detection, tick);
  if (w.recovered) report.event(0, "failsafe_recovered", "gateway: commands are back, fail-safe left", t, tick);
  Actuator::Demand d;
  d.t = t;
  d.dt = tick_s_;
  d.commanded = Vec2(w.u[0], w.u[1]);
  // actuator.can_tx_failure: this tick's command frame fails (on the CAN path the link's transmit
  // switch keeps it off the bus); the actuator keeps the last command it got
  d.tx_failed = faults_.canTransmitFails(t);
  if (!d.tx_failed) delivered_ = d.commanded;
  d.delivered = delivered_;
  if (auto det = can_tx_.update(t, d.tx_failed, "gateway: CAN transmit failed, the actuator keeps its last command"))
    report.detection(*det, tick);
  const ActuatorOutput out = actuator_->step(d, faults_);
  for (const auto& det : tracking_.update(t, w.u, {out.applied[0], out.applied[1]})) report.detection(det, tick);
  return out;
}

}  // namespace scv::hil
