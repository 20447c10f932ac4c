// The appliers and detectors wired into an in-process closed loop (plant, sensor emulator, baseline
// controller, actuator model of scv_hil/scv_model), in the order of the lockstep bench: this is
// how the services are meant to call them (scv/hil/fault_adapters.hpp), and each fault class's effect on the
// loop and its detection are asserted here without DDS. Process faults are emulated the way the
// supervisor acts on them: while the mpc is "killed" it computes and publishes nothing, and a
// restart builds a fresh controller and validator.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "scv/control/controller.hpp"
#include "scv/faults/detectors.hpp"
#include "scv/hil/fault_adapters.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/reference.hpp"
#include "scv/hil/scenario.hpp"

using namespace scv::faults;
using scv::hil::applyPlantFaults;
using scv::hil::sampleWithFaults;
using scv::hil::stepWithFaults;

namespace {

struct Command {
  double t = 0.0;
  std::array<double, 2> u{};
};

struct LoopRun {
  std::vector<double> t, z, z_ref;
  std::vector<std::array<double, 2>> commanded, applied;  // mpc output, actuator position
  std::vector<WatchdogState> watchdog;
  std::vector<EstimateState> estimate;
  std::vector<Detection> detections;
  std::vector<FaultEvent> events;
  FaultLedger ledger;
  std::string recording;  // one CSV line per tick, %.17g: the byte-identity check
  double tau_end = 0.0;
  const LedgerEntry* entry(const std::string& id) const {
    for (const auto& e : ledger.entries())
      if (e.spec.id == id) return &e;
    return nullptr;
  }
  double maxAbsDepthError(double from, double to) const {
    double m = 0.0;
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t[i] >= from && t[i] < to) m = std::max(m, std::abs(z[i] - z_ref[i]));
    return m;
  }
  std::size_t index(double time) const {
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t[i] >= time - 1e-9) return i;
    return t.size();
  }
};

LoopRun runLoop(const std::vector<FaultSpec>& faults, double duration_s = 1.6, uint64_t seed_override = 0,
                std::vector<std::string> overrides = {}) {
  // step.yaml in lockstep order (the loop is the lockstep bench without DDS).
  overrides.push_back("duration_s=" + std::to_string(duration_s));
  if (seed_override) overrides.push_back("seed=" + std::to_string(seed_override));
  const scv::hil::Scenario s = scv::hil::loadScenario(std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml", overrides);
  const auto ctx = scv::hil::controllerContext(s);
  scv::model::VehiclePlant plant(s.vehicle_params, s.initial_state);
  scv::hil::SensorEmulator emulator(s.sensors, s.seed);
  scv::hil::ActuatorModel actuator(s.actuator, ctx.model.u_trim);
  scv::hil::ReferenceGenerator reference(s.reference);
  auto controller = scv::control::makeController(s.controllerName(), s.mpc, ctx);
  controller->reset();

  // One applier per concern, as the services will own them.
  SensorFaultApplier sensor_faults(faults, s.seed);
  CommFaultQueue<scv::hil::SensorReading> sensor_topic("sensor", faults, s.seed);
  CommFaultQueue<Command> command_topic("command", faults, s.seed);
  ActuatorFaultApplier actuator_faults(faults, s.seed);
  PlantFaultApplier plant_faults(faults, ctx.V, s.seed);
  PlantPerturbation plant_applied;
  ProcessFaultApplier process_faults(faults);
  SampleValidatorConfig vcfg;
  vcfg.hold_max_s = 0.04;
  auto validator = std::make_unique<SampleValidator>(vcfg);
  CommandWatchdogConfig wcfg;
  wcfg.period_s = s.control_period_s;
  wcfg.mode = FailSafeMode::kHold;
  wcfg.trim_rad = {ctx.model.u_trim[0], ctx.model.u_trim[1]};
  CommandWatchdog watchdog(wcfg);
  ActuatorTrackingMonitor tracking;

  LoopRun run;
  auto detected = [&](const Detection& d) {
    run.detections.push_back(d);
    run.ledger.onDetection(d);
  };
  auto events = [&](std::vector<FaultEvent> ev) {
    for (auto& e : ev) {
      run.ledger.onEvent(e);
      run.events.push_back(std::move(e));
    }
  };
  const double tick = s.tickPeriod();
  const long substeps = std::lround(tick / plant.dt());
  std::array<double, 2> last_command{ctx.model.u_trim[0], ctx.model.u_trim[1]};
  bool mpc_up = true;
  for (long k = 0; k < s.ticks(); ++k) {
    const double t = k * tick;
    // supervisor
    std::vector<FaultEvent> pev;
    for (const auto& a : process_faults.step(t, &pev)) {
      if (a.service != "mpc") continue;
      if (a.action == ProcessAction::kKill) mpc_up = false;
      if (a.action == ProcessAction::kRestart) {  // a new process: fresh controller and validator
        mpc_up = true;
        controller = scv::control::makeController(s.controllerName(), s.mpc, ctx);
        controller->reset();
        validator = std::make_unique<SampleValidator>(vcfg);
      }
    }
    events(std::move(pev));
    // plant: truth(k)
    events(plant_faults.advance(t));
    const scv::hil::Vec4 truth = plant.state();
    // sensor-emulator
    events(sensor_faults.advance(t));
    events(sensor_topic.advance(t));
    sensor_topic.push(sampleWithFaults(sensor_faults, emulator, s.sensors, t, truth), t);
    // mpc
    events(command_topic.advance(t));
    for (const auto& reading : sensor_topic.popReady(t)) {
      if (!mpc_up) continue;
      const SampleVerdict v = validator->onSample(t, reading.t, reading.value, reading.valid);
      if (v.detection) detected(*v.detection);
      if (v.usable()) {
        scv::control::ControlInput in;
        in.step = k;
        in.t = t;
        in.x = scv::hil::Vec4(v.x[0], v.x[1], v.x[2], v.x[3]);
        in.x_ref = reference.at(t);
        const auto out = controller->step(in);
        last_command = {out.u[0], out.u[1]};
      }  // stale: the last command is held (status kInvalidInput in the service)
      command_topic.push(Command{t, last_command}, t);
    }
    // actuator-gateway
    events(actuator_faults.advance(t));
    for (const auto& c : command_topic.popReady(t)) watchdog.onCommand(t, c.t, c.u);
    const WatchdogOutput w = watchdog.update(t);
    if (w.detection) detected(*w.detection);
    const auto act = stepWithFaults(actuator_faults, actuator, s.actuator, t, tick, scv::hil::Vec2(w.u[0], w.u[1]));
    for (const auto& d : tracking.update(t, w.u, {act.applied[0], act.applied[1]})) detected(d);
    // record
    run.t.push_back(t);
    run.z.push_back(truth[0]);
    run.z_ref.push_back(reference.at(t)[0]);
    run.commanded.push_back(last_command);
    run.applied.push_back({act.applied[0], act.applied[1]});
    run.watchdog.push_back(w.state);
    run.estimate.push_back(validator->state());
    char line[256];
    std::snprintf(line, sizeof line, "%ld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d\n", k, truth[0], truth[1], truth[2],
                  truth[3], act.applied[0], act.applied[1], static_cast<int>(w.state));
    run.recording += line;
    // plant over the tick
    applyPlantFaults(plant_faults, plant, t, &plant_applied);
    for (long i = 0; i < substeps; ++i) plant.step(act.applied);
  }
  run.tau_end = plant.tau();
  return run;
}

FaultSpec spec(const std::string& id, const std::string& kind, const std::string& target, double start,
               std::optional<double> dur = std::nullopt, std::map<std::string, double> p = {}) {
  return FaultSpec{id, kind, target, start, dur, std::move(p)};
}

const LoopRun& nominal() {
  static const LoopRun r = runLoop({});
  return r;
}

}  // namespace

TEST(FaultsInTheLoop, NominalRunTracksTheStepWithoutDetections) {
  const LoopRun& r = nominal();
  EXPECT_TRUE(r.detections.empty());
  EXPECT_LT(r.maxAbsDepthError(1.2, 1.6), 0.05);  // settled at 1 m
  for (auto s : r.watchdog) EXPECT_NE(s, WatchdogState::kFailSafe);
}

TEST(FaultsInTheLoop, SensorNanIsRejectedHeldAndTheLoopRidesThrough) {
  const LoopRun r = runLoop({spec("nan-theta", "sensor.nan", "theta", 0.4, 0.024)});
  const LedgerEntry* e = r.entry("nan-theta");
  ASSERT_TRUE(e);
  ASSERT_TRUE(e->detected_at_s);
  EXPECT_NEAR(*e->detected_at_s, 0.4, 1e-9);
  ASSERT_FALSE(e->reacted.empty());
  EXPECT_EQ(e->reacted[0], "mpc: sample rejected (nan on theta), last good estimate held");
  // effect: for the three NaN samples the controller worked from the held estimate ...
  const std::size_t i = r.index(0.4);
  EXPECT_EQ(r.estimate[i], EstimateState::kHolding);
  EXPECT_EQ(r.estimate[i + 2], EstimateState::kHolding);
  EXPECT_EQ(r.estimate[i + 3], EstimateState::kValid);
  EXPECT_NE(r.commanded[i + 1], nominal().commanded[i + 1]);
  // ... never computed with a NaN, never went stale, and the step still settles
  for (const auto& c : r.commanded) EXPECT_TRUE(std::isfinite(c[0]) && std::isfinite(c[1]));
  for (auto s : r.estimate) EXPECT_NE(s, EstimateState::kStale);
  EXPECT_LT(r.maxAbsDepthError(1.2, 1.6), 0.05);
}

TEST(FaultsInTheLoop, StuckFinIsDetectedByTrackingAndDisturbsTheDepth) {
  const LoopRun r = runLoop({spec("fin-stuck", "actuator.stuck", "fin", 0.6, 0.1, {{"angle_rad", 0.0}})});
  const std::size_t i = r.index(0.6);
  EXPECT_DOUBLE_EQ(r.applied[i][0], 0.0);
  EXPECT_DOUBLE_EQ(r.applied[i + 5][0], 0.0);
  const LedgerEntry* e = r.entry("fin-stuck");
  ASSERT_TRUE(e && e->detected_at_s);
  EXPECT_GE(*e->detected_at_s, 0.6);
  EXPECT_LE(*e->detected_at_s, 0.6 + 0.05 + 0.008 + 1e-9);  // the monitor's persistence + one tick
  EXPECT_NE(e->reacted.at(0).find("gateway: fin not following its command"), std::string::npos);
  EXPECT_GT(r.maxAbsDepthError(0.6, 1.0), nominal().maxAbsDepthError(0.6, 1.0) + 0.01);
}

TEST(FaultsInTheLoop, CommandDelayTripsTheWatchdogAtOnsetThenCommandsFlowLate) {
  const LoopRun r = runLoop({spec("cmd-delay", "comm.delay", "command", 0.6, 0.3, {{"delay_s", 0.04}})});
  const LedgerEntry* e = r.entry("cmd-delay");
  ASSERT_TRUE(e && e->detected_at_s);
  // the last undelayed command arrived at 0.592; fail-safe when more than 2 periods passed
  EXPECT_NEAR(*e->detected_at_s, 0.592 + 3 * 0.008, 1e-9);
  EXPECT_NE(e->reacted.at(0).find("gateway: fail-safe hold"), std::string::npos);
  const std::size_t i = r.index(0.64);  // first delayed command arrives at 0.6 + 0.04
  EXPECT_EQ(r.watchdog[i - 1], WatchdogState::kFailSafe);
  EXPECT_EQ(r.watchdog[i], WatchdogState::kActive);  // recovered
  // applied deflections lag the controller's output by 5 ticks while the delay lasts
  const std::size_t j = r.index(0.8);
  EXPECT_EQ(r.applied[j][1], r.commanded[j - 5][1]);
}

TEST(FaultsInTheLoop, KilledMpcPutsTheGatewayInFailSafeAndARestartedOneTakesBack) {
  const LoopRun r = runLoop({spec("kill-mpc", "process.kill", "mpc", 0.8, 0.2)});
  const std::size_t kill = r.index(0.8);
  // last command at 0.792, its successor's deadline 0.800: fail-safe within two periods after it
  std::size_t fs = kill;
  while (fs < r.t.size() && r.watchdog[fs] != WatchdogState::kFailSafe) ++fs;
  ASSERT_LT(fs, r.t.size());
  EXPECT_LE(r.t[fs], 0.800 + 2 * 0.008 + 1e-9);
  for (std::size_t i = fs; i < r.index(1.0); ++i) {
    EXPECT_EQ(r.watchdog[i], WatchdogState::kFailSafe);
    EXPECT_EQ(r.applied[i], r.applied[fs]);  // hold
  }
  EXPECT_EQ(r.watchdog[r.index(1.0)], WatchdogState::kActive);  // restarted mpc took control back
  const LedgerEntry* e = r.entry("kill-mpc");
  ASSERT_TRUE(e && e->detected_at_s && e->cleared_at_s);
  EXPECT_DOUBLE_EQ(*e->detected_at_s, r.t[fs]);
  EXPECT_NEAR(*e->cleared_at_s, 1.0, 1e-9);
  EXPECT_LT(r.maxAbsDepthError(1.5, 1.6), 0.1);  // back on track
}

TEST(FaultsInTheLoop, PlantForcePulseAndSpeedChangeActOnTheVehicle) {
  const LoopRun pulse = runLoop({spec("push", "plant.force_pulse", "plant", 1.0, 0.05, {{"force_n", 2000.0}})});
  EXPECT_GT(pulse.maxAbsDepthError(1.0, 1.6), nominal().maxAbsDepthError(1.0, 1.6) + 0.005);
  const LedgerEntry* e = pulse.entry("push");
  ASSERT_TRUE(e);
  EXPECT_NEAR(*e->cleared_at_s, 1.056, 1e-9);  // ends at 1.05: stamped at the first tick after it
  // no residual monitor in this loop: the pulse goes unnoticed and the ledger says so
  EXPECT_FALSE(e->detected_at_s);
  const LoopRun slow = runLoop({spec("slow", "plant.speed", "plant", 0.5, std::nullopt, {{"speed_m_s", 60.0}})});
  const double L = 1.8;
  EXPECT_NEAR(slow.tau_end, L / 60.0, 1e-12);  // tau = L / V follows the speed
  EXPECT_NEAR(nominal().tau_end, L / 75.0, 1e-12);
  EXPECT_NE(slow.recording, nominal().recording);
}

TEST(FaultsInTheLoop, SameScenarioAndSeedGiveByteIdenticalRecordingsWithRandomFaults) {
  const std::vector<FaultSpec> faults{
      spec("spikes", "sensor.spikes", "q", 0.2, 0.5, {{"probability", 0.2}, {"amplitude", 0.5}}),
      spec("drop", "comm.drop", "sensor", 0.3, 0.4, {{"probability", 0.3}}),
      spec("dup", "comm.duplicate", "command", 0.5, 0.3, {{"probability", 0.5}}),
      spec("reo", "comm.reorder", "sensor", 0.9, 0.2, {{"probability", 0.3}}),
  };
  const LoopRun a = runLoop(faults, 1.2), b = runLoop(faults, 1.2);
  EXPECT_EQ(a.recording, b.recording);
  EXPECT_EQ(a.ledger.toJson().dump(), b.ledger.toJson().dump());
  const LoopRun c = runLoop(faults, 1.2, 2);
  EXPECT_NE(a.recording, c.recording);  // another seed, other fault draws
  EXPECT_NE(a.recording, runLoop({}, 1.2).recording);
}

TEST(FaultsInTheLoop, DemoScenarioLoadsAndEachOfItsFaultsHasTheDocumentedOutcome) {
  const std::string path = std::string(SCV_CONFIG_DIR) + "/scenarios/faults-demo.yaml";
  const scv::hil::Scenario demo = scv::hil::loadScenario(path);  // the hil loader accepts the file
  const auto faults = parseFaults(demo.faults, path);
  ASSERT_EQ(faults.size(), 5u);
  const LoopRun r = runLoop(faults, demo.duration_s);
  ASSERT_EQ(r.ledger.entries().size(), 5u);
  EXPECT_NEAR(*r.entry("nan-theta")->detected_at_s, 0.4, 1e-9);
  EXPECT_FALSE(r.entry("bias-z")->detected_at_s);  // inside the validator's bounds: unnoticed
  ASSERT_TRUE(r.entry("fin-stuck")->detected_at_s);
  EXPECT_LE(*r.entry("fin-stuck")->detected_at_s, 1.8 + 0.05 + 0.008 + 1e-9);
  EXPECT_FALSE(r.entry("cmd-delay")->detected_at_s);  // a 3-period gap: below the watchdog's trip
  ASSERT_TRUE(r.entry("kill-mpc")->detected_at_s);
  EXPECT_LE(*r.entry("kill-mpc")->detected_at_s, 3.0 + 2 * 0.008 + 1e-9);
  EXPECT_NEAR(*r.entry("kill-mpc")->cleared_at_s, 3.304, 1e-9);  // 3.3 is between ticks: the next one
  EXPECT_LT(r.maxAbsDepthError(3.8, 4.0), 0.1);                  // back on track after the restart
}
