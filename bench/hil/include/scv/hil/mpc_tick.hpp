#pragma once
// The mpc's control step, shared by the mpc service and InProcessLoop: the sample goes through the
// sample validator (bench.validation: NaN / out of range / stale rejected, the last good estimate
// held for at most hold_max_s); with a usable estimate the controller steps on it, and an accepted
// estimate is checked against the one-step prediction of the previous step (bench.residual; the
// structured residual names the channel of a sensor step, scv/faults/structured_residual.hpp). With
// none the last command is held with status kInvalidInput. Timing (when a step runs, its wall-clock
// window, compute delays) stays with the caller: lockstep, real time or in-process.
#include <memory>
#include <vector>

#include "scv/control/controller.hpp"
#include "scv/faults/appliers.hpp"
#include "scv/faults/detectors.hpp"
#include "scv/faults/fault_spec.hpp"
#include "scv/faults/structured_residual.hpp"
#include "scv/hil/bench_settings.hpp"
#include "scv/hil/reference.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/hil/sensor_emulator.hpp"
#include "scv/hil/tick_report.hpp"

namespace scv::hil {

struct MpcStep {
  scv::faults::SampleVerdict estimate;  // what the controller was given, and why
  bool computed = false;                // the controller stepped (false: the last command is held)
};

class MpcTick {
 public:
  // The controller named by mpc.controller, designed on controllerContext(s); before the first
  // step the command is the model's trim with status kNotReady.
  MpcTick(const Scenario& s, const BenchSettings& b, scv::control::ControllerOptions options,
          const std::vector<scv::faults::FaultSpec>& faults);
  // The same with the design context already built (controllerContext(s)), for a caller that
  // needs it too.
  MpcTick(const Scenario& s, const BenchSettings& b, scv::control::ControllerOptions options,
          const std::vector<scv::faults::FaultSpec>& faults, const scv::control::ControllerContext& design);

  // Control step `step` at bench time t on the sample that arrived for it (nullptr: none).
  // time_left_ms: the wall-clock window for the command (ControlInput), 0 in virtual time.
  MpcStep control(long tick, double t, long step, const SensorReading* sample, double time_left_ms, TickReport& report);

  const scv::control::ControlOutput& command() const { return last_; }
  long lastStep() const { return last_step_; }  // -1 before the first step
  Vec4 reference(double t) const { return reference_.at(t); }
  const scv::control::Controller& controller() const { return *controller_; }
  // compute.mpc_delay faults: the caller applies the delay in its own time base.
  scv::faults::ComputeFaultApplier& faults() { return faults_; }

 private:
  // Steps expected_actuator_ over one control step with the command in force (last_.u); returns
  // the deflection it reaches.
  Vec2 followActuator();

  std::unique_ptr<scv::control::Controller> controller_;
  ReferenceGenerator reference_;
  scv::faults::SampleValidator validator_;
  scv::faults::StructuredResidual residual_;
  // The scenario's actuator (travel, rate, lag) driven by the commands: the deflection the one-step
  // prediction of the residual assumes, not the command, which a lagging servo does not follow
  ActuatorModel expected_actuator_;
  double tick_s_;
  int ticks_per_step_;
  scv::faults::ComputeFaultApplier faults_;
  scv::control::ControlOutput last_;
  long last_step_ = -1;
};

}  // namespace scv::hil
