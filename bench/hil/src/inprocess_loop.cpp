#include "scv/hil/inprocess_loop.hpp"

#include <cmath>
#include <stdexcept>

#include "scv/common/config.hpp"
#include "scv/faults/detector_config.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/plant.hpp"

namespace scv::hil {

scv::control::ControllerContext controllerContext(const Scenario& s) {
  scv::control::ControllerContext ctx;
  ctx.model = scv::model::discretize(scv::model::buildLpvModel(s.vehicle_params), s.control_period_s, "zoh");
  ctx.V = s.vehicle_params.V;
  return ctx;
}

namespace {
scv::faults::SampleValidatorConfig readValidation(const YAML::Node& bench, const std::string& file) {
  scv::common::ConfigReader r(bench, file, "bench");
  scv::common::ConfigReader v = r.child("validation");
  auto c = scv::faults::readSampleValidatorConfig(v);
  v.rejectUnknown();
  return c;
}
}  // namespace

// s.bench is the scenario file's own node (its source marks kept), so errors name the line.
scv::faults::SampleValidatorConfig sampleValidatorConfig(const Scenario& s) { return readValidation(s.bench, s.file); }

struct InProcessLoop::Impl {
  Scenario scenario;
  scv::control::ControllerContext ctx;
  scv::model::VehiclePlant plant;
  SensorEmulator sensor;
  ReferenceGenerator reference;
  std::unique_ptr<scv::control::Controller> controller;
  scv::faults::SampleValidator validator;
  ActuatorModel actuator;
  RunMetrics metrics;
  long k = 0;
  long n_ticks = 0;
  long substeps = 0;
  double tick_s = 0.0;
  long control_index = -1;
  scv::control::ControlOutput command;

  explicit Impl(const Scenario& s)
      : scenario(s),
        ctx(controllerContext(s)),
        plant(s.vehicle_params, s.initial_state),
        sensor(s.sensors, s.seed),
        reference(s.reference),
        controller(scv::control::makeController(s.controllerName(), s.mpc, ctx, kVirtualTimeController)),
        validator(sampleValidatorConfig(s)),
        actuator(s.actuator, ctx.model.u_trim),
        metrics(s.reference) {
    n_ticks = s.ticks();
    tick_s = s.tickPeriod();
    const double sub = tick_s / plant.dt();
    substeps = std::lround(sub);
    if (substeps < 1 || std::abs(sub - static_cast<double>(substeps)) > 1e-9)
      throw std::invalid_argument("InProcessLoop: the bench tick is not a whole number of integrator steps");
    controller->reset();
    command.u = ctx.model.u_trim;
  }
};

InProcessLoop::InProcessLoop(const Scenario& scenario) : impl_(std::make_unique<Impl>(scenario)) {}
InProcessLoop::~InProcessLoop() = default;

bool InProcessLoop::tick(TickRecord* out) {
  Impl& m = *impl_;
  if (m.k >= m.n_ticks) return false;
  const double t = static_cast<double>(m.k) * m.tick_s;
  // 1. truth(k)
  const Vec4 truth = m.plant.state();
  const scv::model::PlaningState planing = m.plant.lastPlaning();
  const bool contact = planing.contact != scv::model::Contact::kInside;
  // 2. sensor(k)
  const SensorReading reading = m.sensor.sample(t, truth);
  const Vec4 ref = m.reference.at(t);
  // 3. command(k) on control ticks; held otherwise
  const bool control_step = m.k % m.scenario.sensor_decimation == 0;
  scv::faults::SampleVerdict estimate;
  if (control_step) {
    m.control_index = m.k / m.scenario.sensor_decimation;
    // the mpc service's rule (services/mpc): a rejected sample is replaced by the held last good
    // estimate; without a usable one the controller does not step and the last command is held
    estimate = m.validator.onSample(t, reading.t, reading.value, reading.valid);
    if (estimate.usable()) {
      scv::control::ControlInput in;
      in.step = m.control_index;
      in.t = t;
      in.x = Vec4(estimate.x[0], estimate.x[1], estimate.x[2], estimate.x[3]);
      in.x_ref = ref;
      m.command = m.controller->step(in);
    } else {
      m.command.status = scv::control::ControllerStatus::kInvalidInput;
      m.command.solve_time_ms = 0.0;
    }
    MetricsSample ms;
    ms.t = t;
    ms.truth = truth;
    ms.reference = ref;
    ms.planing_force_N = planing.force_N;
    ms.contact = contact;
    ms.status = m.command.status;
    ms.solve_time_ms = m.command.solve_time_ms;
    m.metrics.add(ms);
  }
  // 4. actuator(k)
  const ActuatorOutput act = m.actuator.step(m.tick_s, m.command.u);
  if (out) {
    out->tick = m.k;
    out->t = t;
    out->truth = truth;
    out->planing_force_N = planing.force_N;
    out->contact = contact;
    out->planing = planing;
    out->sensor = reading;
    out->reference = ref;
    out->control_step = control_step;
    out->control_index = m.control_index;
    out->command = m.command;
    out->estimate = estimate;
    out->actuator = act;
  }
  // 5. plant over [t_k, t_k + tick] with actuator(k) held -> truth(k+1)
  for (long i = 0; i < m.substeps; ++i) m.plant.step(act.applied);
  ++m.k;
  return true;
}

void InProcessLoop::run(const std::function<void(const TickRecord&)>& on_tick) {
  TickRecord rec;
  while (tick(&rec))
    if (on_tick) on_tick(rec);
}

long InProcessLoop::ticksDone() const { return impl_->k; }
RunSummary InProcessLoop::summary() const { return impl_->metrics.summary(); }
const Scenario& InProcessLoop::scenario() const { return impl_->scenario; }
const scv::control::Controller& InProcessLoop::controller() const { return *impl_->controller; }

}  // namespace scv::hil
