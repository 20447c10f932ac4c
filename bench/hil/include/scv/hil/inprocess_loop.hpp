#pragma once
// The closed loop in one process, without DDS: the same plant, sensor, controller and actuator
// objects and the same order of operations as the DDS lockstep bench. It is the golden reference:
// a lockstep DDS run of the same scenario must reproduce its numbers exactly.
//
// One bench tick k, t_k = k * tickPeriod():
//   1. truth(k) = plant state at t_k (with planing force and contact of that state)
//   2. sensor(k) = SensorEmulator::sample(t_k, truth(k))
//   3. if k % sensor_decimation == 0: the sample goes through the mpc's sample validator
//      (scv::faults::SampleValidator, configured by the scenario's bench.validation, as in the mpc
//      service). If it yields a usable estimate (the sample, or the last good one held for at most
//      hold_max_s), command(k) = controller.step({step = k / decimation, t_k, estimate,
//      reference(t_k)}); if not (stale, no data yet), the last command is held with status
//      kInvalidInput and the controller does not step. Otherwise (not a control tick) the last
//      command is held
//   4. actuator(k) = ActuatorModel::step(tickPeriod(), command(k))
//   5. the plant integrates [t_k, t_k + tickPeriod()] holding actuator(k).applied -> truth(k+1)
// Each step is the tick class the DDS service calls (PlantTick, SensorTick, MpcTick, GatewayTick,
// with the command watchdog and the detectors). The scenario's sensor, actuator and plant faults
// are applied as the services apply them; a scenario with communication, process or compute faults
// is refused (ConfigError naming faults[i].kind): those need the DDS bench.
// Metrics are fed at every control step with truth(k), reference(t_k) and command(k).
// The plant integrates with its own step (vehicle integrator.dt, tickPeriod() / dt substeps); the
// actuator starts at the model's trim u_trim; the controller is reset at construction.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "scv/control/controller.hpp"
#include "scv/faults/detectors.hpp"
#include "scv/faults/ledger.hpp"
#include "scv/hil/actuator_model.hpp"
#include "scv/hil/metrics.hpp"
#include "scv/hil/reference.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/hil/sensor_emulator.hpp"
#include "scv/model/planing.hpp"

namespace scv::hil {

struct TickRecord {
  long tick = 0;
  double t = 0.0;
  Vec4 truth = Vec4::Zero();
  double planing_force_N = 0.0;
  bool contact = false;
  scv::model::PlaningState planing;  // of truth(k): contact side, h', pi1, pi3, force
  SensorReading sensor;
  Vec4 reference = Vec4::Zero();
  bool control_step = false;            // the controller ran in this tick
  long control_index = -1;              // its step index (the last one when !control_step)
  scv::control::ControlOutput command;  // this tick's (or the held) command
  // The sample validator's verdict on this control tick's sample: what the controller was given
  // (estimate.x) and why (estimate.state, estimate.reason). Default (kNoData) on other ticks.
  scv::faults::SampleVerdict estimate;
  ActuatorOutput actuator;
};

// What the mpc service must build its controller from (the same in both benches).
scv::control::ControllerContext controllerContext(const Scenario& s);

// The scenario's bench.validation section as the mpc's sample validator runs it (defaults:
// scv::faults::SampleValidatorConfig). Throws scv::common::ConfigError naming the file, the key
// (bench.validation....) and its line on a bad value or an unknown key.
scv::faults::SampleValidatorConfig sampleValidatorConfig(const Scenario& s);

// How a controller runs when bench time is virtual (lockstep and in-process): virtual_time, so
// controllers with a wall-clock budget (the LMI controllers' mpc.lmi.time_budget_ms) switch it off,
// because bench time does not wait on the wall clock there and a budget would make results depend
// on machine load and break byte-identical reruns. In real time the budget applies as configured.
inline constexpr scv::control::ControllerOptions kVirtualTimeController{.virtual_time = true};

class InProcessLoop {
 public:
  // Builds the plant from scenario.vehicle_params, the discrete model at control_period_s (ZOH),
  // the controller named by mpc.controller, the sensor emulator and the actuator model.
  // Throws scv::common::ConfigError / std::invalid_argument on bad config.
  explicit InProcessLoop(const Scenario& scenario);
  ~InProcessLoop();

  // One bench tick (see above). Returns false once the scenario's duration is done.
  bool tick(TickRecord* out = nullptr);
  // Runs the remaining ticks; on_tick (optional) sees every record.
  void run(const std::function<void(const TickRecord&)>& on_tick = {});

  long ticksDone() const;
  RunSummary summary() const;
  const Scenario& scenario() const;
  const scv::control::Controller& controller() const;
  // What the mpc's and the gateway's detectors found (validator, residual, watchdog, tracking), in order.
  const std::vector<scv::faults::Detection>& detections() const;
  // The scenario's faults and those detections, attributed (summary.json "faults").
  const scv::faults::FaultLedger& faultLedger() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace scv::hil
