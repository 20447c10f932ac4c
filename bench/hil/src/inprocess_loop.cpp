#include "scv/hil/inprocess_loop.hpp"

#include <cmath>
#include <stdexcept>

#include "scv/common/config.hpp"
#include "scv/faults/fault_schedule.hpp"
#include "scv/hil/bench_settings.hpp"
#include "scv/hil/gateway_tick.hpp"
#include "scv/hil/mpc_tick.hpp"
#include "scv/hil/plant_tick.hpp"
#include "scv/hil/sensor_tick.hpp"
#include "scv/model/lpv.hpp"

namespace scv::hil {

scv::control::ControllerContext controllerContext(const Scenario& s) {
  scv::control::ControllerContext ctx;
  ctx.model = scv::model::discretize(scv::model::buildLpvModel(s.vehicle_params), s.control_period_s, "zoh");
  ctx.V = s.vehicle_params.V;
  ctx.params = s.vehicle_params;
  for (int c = 0; c < 2; ++c) {
    const ActuatorChannelConfig& a = s.actuator.channel[static_cast<std::size_t>(c)];
    auto& l = ctx.limits.channel[static_cast<std::size_t>(c)];
    l.travel_limit = a.travel_limit;
    l.travel_min_rad = a.travel_min_rad;
    l.travel_max_rad = a.travel_max_rad;
    l.rate_limit = a.rate_limit;
    l.rate_max_rad_s = a.rate_max_rad_s;
    l.time_constant_s = a.time_constant_s;
  }
  return ctx;
}

// s.bench is the scenario file's own node (its source marks kept), so errors name the line.
scv::faults::SampleValidatorConfig sampleValidatorConfig(const Scenario& s) { return readBenchSettings(s).validation; }

namespace {
// The in-process loop's detections are kept, in order, and go into its fault ledger with the
// faults' events (the services publish theirs as bench events, which the supervisor's ledger reads).
class KeptReport : public TickReport {
 public:
  void detection(const scv::faults::Detection& d, long) override {
    detections.push_back(d);
    ledger.onDetection(d);
  }
  void event(int, const std::string&, const std::string&, double, long) override {}
  void faultEvents(const std::vector<scv::faults::FaultEvent>& events) {
    for (const auto& e : events) ledger.onEvent(e);
  }
  std::vector<scv::faults::Detection> detections;
  scv::faults::FaultLedger ledger;
};

// The scenario's faults that act on what the loop has: the sensors, the actuators, the plant.
// Communication, process and compute faults act on topics, processes and their timing, which only
// the DDS bench has: a scenario with one is refused rather than run without it.
std::vector<scv::faults::FaultSpec> inProcessFaults(const Scenario& s) {
  std::vector<scv::faults::FaultSpec> faults = scv::faults::parseFaults(s.faults, s.file);
  for (std::size_t i = 0; i < faults.size(); ++i) {
    const scv::faults::FaultClass c = scv::faults::classOf(faults[i]);
    if (c == scv::faults::FaultClass::kSensor || c == scv::faults::FaultClass::kActuator ||
        c == scv::faults::FaultClass::kPlant)
      continue;
    const YAML::Node item = s.faults[i];
    const int line = item && item["kind"] ? item["kind"].Mark().line + 1 : (item ? item.Mark().line + 1 : 0);
    throw scv::common::ConfigError(s.file, "faults[" + std::to_string(i) + "].kind", line,
                                   "'" + faults[i].kind + "' needs the DDS bench (scvbench run): the in-process " +
                                       "loop has no topics, processes or compute timing to fault (it applies sensor, " +
                                       "actuator and plant faults)");
  }
  return faults;
}
}  // namespace

struct InProcessLoop::Impl {
  Scenario scenario;
  BenchSettings bench;
  std::vector<scv::faults::FaultSpec> faults;
  scv::control::ControllerContext ctx;
  PlantTick plant;
  SensorTick sensor;
  MpcTick mpc;
  GatewayTick gateway;
  RunMetrics metrics;
  KeptReport report;
  long k = 0;
  long n_ticks = 0;
  double tick_s = 0.0;

  explicit Impl(const Scenario& s)
      : scenario(s),
        bench(readBenchSettings(s)),
        faults(inProcessFaults(s)),
        ctx(controllerContext(s)),
        plant(s, faults),
        sensor(s, faults),
        mpc(s, bench, kVirtualTimeController, faults, ctx),
        gateway(s, bench, faults, ctx.model.u_trim, std::make_unique<ModelActuator>(s.actuator, ctx.model.u_trim)),
        metrics(s.reference, s.control_period_s, ctx.model.u_trim) {
    n_ticks = s.ticks();
    tick_s = s.tickPeriod();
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
  const scv::model::PlaningState planing = m.plant.planing();
  const bool contact = planing.contact != scv::model::Contact::kInside;
  // 2. sensor(k)
  m.report.faultEvents(m.sensor.faults().advance(t));
  const SensorReading reading = m.sensor.sample(t, truth);
  const Vec4 ref = m.mpc.reference(t);
  // 3. command(k) on control ticks; held otherwise
  const bool control_step = m.k % m.scenario.sensor_decimation == 0;
  scv::faults::SampleVerdict estimate;
  if (control_step) {
    estimate = m.mpc.control(m.k, t, m.k / m.scenario.sensor_decimation, &reading, 0.0, m.report).estimate;
    const scv::control::ControlOutput& c = m.mpc.command();
    MetricsSample ms;
    ms.t = t;
    ms.truth = truth;
    ms.reference = ref;
    ms.planing_force_N = planing.force_N;
    ms.contact = contact;
    ms.status = c.status;
    ms.solve_time_ms = c.solve_time_ms;
    ms.command = c.u;
    m.metrics.add(ms);
  }
  const scv::control::ControlOutput& command = m.mpc.command();
  // 4. actuator(k): the mpc publishes its command (held between control steps) every tick
  m.report.faultEvents(m.gateway.faults().advance(t));
  const ActuatorOutput act = m.gateway.step(m.k, t, {{t, {command.u[0], command.u[1]}}}, m.report);
  m.metrics.addActuator(m.k / m.scenario.sensor_decimation, act.travel_saturated[0] || act.travel_saturated[1] ||
                                                                act.rate_saturated[0] || act.rate_saturated[1]);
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
    out->control_index = m.mpc.lastStep();
    out->command = command;
    out->estimate = estimate;
    out->actuator = act;
  }
  // 5. plant over [t_k, t_k + tick] with actuator(k) held -> truth(k+1)
  m.report.faultEvents(m.plant.faults().advance(t));
  m.plant.integrate(t, act.applied);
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
const scv::control::Controller& InProcessLoop::controller() const { return impl_->mpc.controller(); }
const std::vector<scv::faults::Detection>& InProcessLoop::detections() const { return impl_->report.detections; }
const scv::faults::FaultLedger& InProcessLoop::faultLedger() const { return impl_->report.ledger; }

}  // namespace scv::hil
