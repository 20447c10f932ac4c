#pragma once
// The actuator gateway's part of a bench tick, shared by the actuator-gateway service and
// InProcessLoop: the commands that arrived go to the command watchdog (fail-safe hold or trim when
// they stop: bench.failsafe), the actuator faults decide whether this tick's frame reaches the
// actuator (actuator.can_tx_failure), the actuator moves, and the tracking monitor compares what
// it did with what was commanded (bench.tracking).
#include <array>
#include <memory>
#include <vector>

#include "scv/faults/appliers.hpp"
#include "scv/faults/detectors.hpp"
#include "scv/faults/fault_spec.hpp"
#include "scv/hil/actuator_model.hpp"
#include "scv/hil/bench_settings.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/hil/tick_report.hpp"

namespace scv::hil {

// What moves the fins: the modelled actuator (ModelActuator) or the servos on a CAN bus (the
// actuator-gateway service's CanActuator). One step per bench tick.
class Actuator {
 public:
  struct Demand {
    double t = 0.0;
    double dt = 0.0;         // the bench tick
    Vec2 commanded;          // this tick's command, after the watchdog
    Vec2 delivered;          // the last command that reached the actuator: commanded unless tx_failed
    bool tx_failed = false;  // actuator.can_tx_failure fails this tick's frame
  };
  virtual ~Actuator() = default;
  virtual ActuatorOutput step(const Demand& d, scv::faults::ActuatorFaultApplier& faults) = 0;
  // After the run's last tick (e.g. the CAN link's statistics).
  virtual void finish() {}
};

// ActuatorModel (travel and rate limits, lag) with the actuator faults applied to its limits.
class ModelActuator : public Actuator {
 public:
  ModelActuator(const ActuatorConfig& config, const Vec2& initial) : model_(config, initial), nominal_(config) {}
  ActuatorOutput step(const Demand& d, scv::faults::ActuatorFaultApplier& faults) override;

 private:
  ActuatorModel model_;
  ActuatorConfig nominal_;
};

// A command as the gateway received it: its bench time stamp and deflections.
struct GatewayCommand {
  double stamp_s = 0.0;
  std::array<double, 2> u{};
};

class GatewayTick {
 public:
  // trim: the model's u* (the actuators start there, and bench.failsafe's trim without trim_rad).
  GatewayTick(const Scenario& s, const BenchSettings& b, const std::vector<scv::faults::FaultSpec>& faults,
              const Vec2& trim, std::unique_ptr<Actuator> actuator);

  // One bench tick with the commands received in it (0, 1 or several, in arrival order; the
  // watchdog ignores one stamped older than the newest it has). The faults' schedule must have
  // been advanced to t.
  ActuatorOutput step(long tick, double t, const std::vector<GatewayCommand>& commands, TickReport& report);

  scv::faults::ActuatorFaultApplier& faults() { return faults_; }
  Actuator& actuator() { return *actuator_; }

 private:
  std::unique_ptr<Actuator> actuator_;
  double tick_s_;  // the bench tick: one actuator step
  scv::faults::ActuatorFaultApplier faults_;
  scv::faults::CommandWatchdog watchdog_;
  scv::faults::ActuatorTrackingMonitor tracking_;
  scv::faults::CanTransmitMonitor can_tx_;
  Vec2 delivered_;  // the last command that reached the actuator
};

}  // namespace scv::hil
