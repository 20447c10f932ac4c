#include "scv/hil/mpc_tick.hpp"

#include "scv/hil/inprocess_loop.hpp"

namespace scv::hil {

MpcTick::MpcTick(const Scenario& s, const BenchSettings& b, scv::control::ControllerOptions options,
                 const std::vector<scv::faults::FaultSpec>& faults)
    : MpcTick(s, b, options, faults, controllerContext(s)) {}

MpcTick::MpcTick(const Scenario& s, const BenchSettings& b, scv::control::ControllerOptions options,
                 const std::vector<scv::faults::FaultSpec>& faults, const scv::control::ControllerContext& design)
    : controller_(scv::control::makeController(s.controllerName(), s.mpc, design, options)),
      reference_(s.reference),
      validator_(b.validation),
      residual_(s.vehicle_params, s.control_period_s, design.model.d, b.residual),
      expected_actuator_(s.actuator, design.model.u_trim),
      tick_s_(s.tickPeriod()),
      ticks_per_step_(s.sensor_decimation),
      faults_(faults) {
  controller_->reset();
  last_.u = design.model.u_trim;
  last_.status = scv::control::ControllerStatus::kNotReady;
}

MpcStep MpcTick::control(long tick, double t, long step, const SensorReading* sample, double time_left_ms,
                         TickReport& report) {
  MpcStep out;
  out.estimate = sample ? validator_.onSample(t, sample->t, sample->value, sample->valid) : validator_.onNoSample(t);
  const scv::faults::SampleVerdict& v = out.estimate;
  if (v.detection) report.detection(*v.detection, tick);
  last_step_ = step;
  if (!v.usable()) {  // no estimate to compute with: the last command is held
    last_.status = scv::control::ControllerStatus::kInvalidInput;
    last_.solve_time_ms = 0.0;
    followActuator();  // the servo keeps moving towards the held command
    return out;
  }
  scv::control::ControlInput in;
  in.step = step;
  in.t = t;
  in.x = Vec4(v.x[0], v.x[1], v.x[2], v.x[3]);
  in.x_ref = reference_.at(t);
  in.time_left_ms = time_left_ms;
  // model residual: this accepted estimate against the predictions made at the previous step
  if (v.accepted)
    if (auto d = residual_.check(t, step, in.x)) report.detection(*d, tick);
  last_ = controller_->step(in);
  const Vec2 expected = followActuator();
  // only accepted estimates feed the prediction (a held one is not a measurement of this step)
  if (v.accepted) residual_.record(step, in.x, expected);
  out.computed = true;
  return out;
}

Vec2 MpcTick::followActuator() {
  // the gateway steps the actuator every bench tick, ticks_per_step_ of them per control step
  for (int i = 1; i < ticks_per_step_; ++i) expected_actuator_.step(tick_s_, last_.u);
  return expected_actuator_.step(tick_s_, last_.u).applied;
}

}  // namespace scv::hil
