// Integration tests of the detection and fail-safe wiring (docs/faults.md, "Detection and
// fail-safe"): `scvbench run` with the four service processes. The mpc's model residual on plant
// faults, a fault-free run without detections, the scenario's bench.failsafe / bench.validation
// settings, actuator.can_tx_failure on the model path, and (real time) the DDS DEADLINE of the
// gateway's command input while the mpc is paused. DDS domains 190..199, run directories under
// build/test-runs/detection.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "bench_test_support.hpp"

namespace fs = std::filesystem;
using namespace scv::test;

namespace {

const fs::path kOutRoot = testRunsRoot("detection");

// step.yaml with a faults: list and a bench: section appended (step.yaml has neither).
fs::path scenario(const std::string& name, const std::string& faults_yaml, const std::string& bench_yaml = "") {
  fs::create_directories(kOutRoot);
  const fs::path p = kOutRoot / (name + ".yaml");
  std::ofstream f(p);
  f << readFile(kScenarioDir / "step.yaml");
  if (!faults_yaml.empty()) f << "\nfaults:\n" << faults_yaml;
  if (!bench_yaml.empty()) f << "\nbench:\n" << bench_yaml;
  return p;
}

struct Event {
  double t_s = 0.0;
  std::string kind, text;
};

// bench_event.csv: t_s is the first cell, kind and text the last two (text may hold commas, so
// the row is split at its first 6 commas only).
std::vector<Event> events(const fs::path& run_dir) {
  std::vector<Event> out;
  std::ifstream f(run_dir / "bench_event.csv");
  std::string line;
  std::getline(f, line);  // header: t_s,tick,seq,source,severity,kind,text
  while (std::getline(f, line)) {
    std::vector<std::string> cells;
    size_t pos = 0;
    for (int i = 0; i < 6; ++i) {
      const size_t c = line.find(',', pos);
      if (c == std::string::npos) break;
      cells.push_back(line.substr(pos, c - pos));
      pos = c + 1;
    }
    if (cells.size() < 6) continue;
    out.push_back({num(cells[0]), cells[5], line.substr(pos)});
  }
  return out;
}

std::vector<Event> detections(const fs::path& run_dir, const std::string& signal = "") {
  std::vector<Event> out;
  for (const auto& e : events(run_dir))
    if (e.kind == "fault_detected" && (signal.empty() || e.text.find("signal=" + signal + " ") != std::string::npos))
      out.push_back(e);
  return out;
}

std::string describe(const std::vector<Event>& ev) {
  std::string s;
  for (const auto& e : ev) s += std::to_string(e.t_s) + " " + e.kind + " " + e.text + "\n";
  return s;
}

}  // namespace

// A fault-free 1 m step: the residual monitor (and every other detector) stays quiet; the
// summary's faults list is empty.
TEST(DetectionLockstep, FaultFreeStepRaisesNoDetection) {
  const fs::path d = freshDir(kOutRoot, "fault-free");
  auto r = runScenario(kScenarioDir / "step.yaml", d, 190);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(detections(d).empty()) << describe(detections(d));
  const std::string summary = readFile(d / "summary.json");
  EXPECT_EQ(jsonField(summary, "faults"), "[]") << summary;
}

// plant.force_pulse (default 200 N for 0.05 s) on the settled vehicle, and a cavity radius step
// (default factor 0.8) during the step's transient, when the transom touches the (smaller) cavity
// where the mpc's nominal model expects none: no sensor check sees either, the residual sees both.
TEST(DetectionLockstep, PlantFaultsAreDetectedByTheModelResidual) {
  auto p = scenario("plant-faults",
                    "  - {id: pulse, kind: plant.force_pulse, target: plant, start_s: 0.8}\n"
                    "  - {id: radius, kind: plant.radius_step, target: plant, start_s: 0.04, duration_s: 0.3}\n");
  const fs::path d = freshDir(kOutRoot, "plant-faults");
  auto r = runScenario(p, d, 191, {"--set", "duration_s=1.0"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string summary = readFile(d / "summary.json");
  const std::string pulse = faultEntry(summary, "pulse");
  ASSERT_FALSE(pulse.empty()) << summary;
  ASSERT_NE(jsonField(pulse, "detected_at_s"), "null") << pulse;
  const double det = num(jsonField(pulse, "detected_at_s"));
  // the pulse acts from 0.8 s; its first effect is measured at 0.808, three steps over threshold
  EXPECT_GE(det, 0.8 + 3 * 0.008 - 1e-9) << pulse;
  EXPECT_LE(det, 0.8 + 0.05 + 1e-9) << pulse;
  EXPECT_NE(jsonField(pulse, "reacted").find("mpc: model residual"), std::string::npos) << pulse;
  const std::string radius = faultEntry(summary, "radius");
  ASSERT_FALSE(radius.empty()) << summary;
  ASSERT_NE(jsonField(radius, "detected_at_s"), "null") << radius << describe(detections(d));
  EXPECT_LT(num(jsonField(radius, "detected_at_s")), 0.34) << radius;
  EXPECT_NE(jsonField(radius, "reacted").find("mpc: model residual"), std::string::npos) << radius;
  // one residual episode per fault, nothing else (lockstep: deterministic)
  EXPECT_EQ(detections(d, "model_residual").size(), 2u) << describe(detections(d));
}

// bench.failsafe {mode: trim, trim_rad} read from the scenario: while the commands are lost the
// gateway applies exactly that trim (ideal actuator: applied = trim), and leaves it when they return.
TEST(DetectionLockstep, FailsafeTrimFromTheScenarioIsAppliedExactly) {
  auto p = scenario("failsafe-trim",
                    "  - {id: drop, kind: comm.drop, target: command, start_s: 0.504, duration_s: 0.096, "
                    "params: {probability: 1}}\n",
                    "  failsafe: {mode: trim, timeout_periods: 2, trim_rad: [0.0875, -0.0275]}\n");
  const fs::path d = freshDir(kOutRoot, "failsafe-trim");
  auto r = runScenario(p, d, 192, {"--set", "duration_s=0.8"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string e = faultEntry(readFile(d / "summary.json"), "drop");
  ASSERT_FALSE(e.empty());
  ASSERT_NE(jsonField(e, "detected_at_s"), "null") << e;
  EXPECT_NE(jsonField(e, "reacted").find("fail-safe trim"), std::string::npos) << e;
  auto act = readCsv(d / "actuator_state.csv");
  const size_t tc = column(act[0], "t_s"), fc = column(act[0], "delta_f_rad"), cc = column(act[0], "delta_c_rad");
  // commands of ticks 63..74 (0.504 .. 0.592) lost; the last one at 0.496: fail-safe at the first
  // tick more than 2T after it, 0.52, until the command of 0.6 arrives
  size_t in_trim = 0;
  for (size_t i = 1; i < act.size(); ++i) {
    const double t = num(act[i][tc]);
    if (t > 0.515 && t < 0.6 - 1e-9) {
      EXPECT_EQ(num(act[i][fc]), 0.0875) << "t " << t;
      EXPECT_EQ(num(act[i][cc]), -0.0275) << "t " << t;
      ++in_trim;
    }
    if (t > 0.6 - 1e-9) {
      EXPECT_NE(num(act[i][fc]), 0.0875) << "commands are back at " << t;
    }
    if (t > 0.5 && t < 0.515) {
      EXPECT_NE(num(act[i][fc]), 0.0875) << "not yet in fail-safe at " << t;
    }
  }
  EXPECT_EQ(in_trim, 10u);  // 0.52 .. 0.592
}

// A bad bench.validation / bench.failsafe key or value is bad input: exit 2 naming file, key and
// line, before anything is started.
TEST(DetectionLockstep, BadDetectorSettingsExitTwoNamingFileKeyAndLine) {
  auto p = scenario("bad-validation", "", "  validation:\n    bounds: {depth: [0, 1]}\n");
  auto r = runScenario(p, kOutRoot / "bad-validation-out", 193);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find(p.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bench.validation.bounds.depth"), std::string::npos) << r.err;
  // step.yaml's lines, an empty one, "bench:", "  validation:", then the bounds line
  const std::string step = readFile(kScenarioDir / "step.yaml");
  const int line = static_cast<int>(std::count(step.begin(), step.end(), '\n')) + 4;
  EXPECT_NE(r.err.find(":" + std::to_string(line) + ":"), std::string::npos) << "line " << line << ": " << r.err;
  EXPECT_FALSE(fs::exists(kOutRoot / "bad-validation-out" / "plant_truth.csv"));

  p = scenario("bad-failsafe", "", "  failsafe: {mode: halt}\n");
  r = runScenario(p, kOutRoot / "bad-failsafe-out", 193);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("bench.failsafe.mode"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("trim"), std::string::npos) << r.err;  // the valid modes are listed

  p = scenario("bad-tracking", "", "  tracking: {tolerance: 0.1}\n");
  r = runScenario(p, kOutRoot / "bad-tracking-out", 193);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("bench.tracking.tolerance"), std::string::npos) << r.err;
}

// actuator.can_tx_failure on the model path (can.actuator_source: model, the default): the
// command frames fail, so the actuator keeps its last command for the fault's duration, and the
// gateway reports the CAN transmit error.
TEST(DetectionLockstep, CanTransmitFailureHoldsTheActuatorAndIsDetected) {
  auto p = scenario("can-tx",
                    "  - {id: can-tx, kind: actuator.can_tx_failure, target: can, start_s: 0.104, "
                    "duration_s: 0.096}\n");
  const fs::path d = freshDir(kOutRoot, "can-tx");
  auto r = runScenario(p, d, 194, {"--set", "duration_s=0.6"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string e = faultEntry(readFile(d / "summary.json"), "can-tx");
  ASSERT_FALSE(e.empty());
  EXPECT_NEAR(num(jsonField(e, "detected_at_s")), 0.104, 1e-9) << e;
  EXPECT_NE(jsonField(e, "reacted").find("gateway: CAN transmit failed, the actuator keeps its last command"),
            std::string::npos)
      << e;
  auto act = readCsv(d / "actuator_state.csv");
  auto cmd = readCsv(d / "control_command.csv");
  const size_t tc = column(act[0], "t_s"), fc = column(act[0], "delta_f_rad");
  const size_t ctc = column(cmd[0], "t_s"), cfc = column(cmd[0], "delta_f_rad");
  double before = NAN;
  size_t held = 0, commands_moved = 0;
  for (size_t i = 1; i < act.size(); ++i) {
    const double t = num(act[i][tc]);
    if (std::abs(t - 0.096) < 1e-9) before = num(act[i][fc]);
    if (t > 0.1 && t < 0.2 - 1e-9) {
      EXPECT_EQ(num(act[i][fc]), before) << "t " << t;
      ++held;
    }
  }
  for (size_t i = 1; i < cmd.size(); ++i) {
    const double t = num(cmd[i][ctc]);
    if (t > 0.1 && t < 0.2 - 1e-9 && num(cmd[i][cfc]) != before) ++commands_moved;
  }
  EXPECT_EQ(held, 12u);  // ticks 0.104 .. 0.192
  EXPECT_GT(commands_moved, 10u) << "the commands kept changing: the hold is the fault's";
  // after the fault the actuator follows its commands again (ideal actuator: applied = command)
  for (size_t i = 1; i < act.size() && i < cmd.size(); ++i) {
    if (num(act[i][tc]) > 0.2 - 1e-9) {
      EXPECT_EQ(num(act[i][fc]), num(cmd[i][cfc])) << "t " << num(act[i][tc]);
    }
  }
}

// Real time: the mpc is paused (SIGSTOP) for 0.2 s. The gateway's command input misses its DDS
// deadline (20 ms, config/qos/scv_bench_qos.xml): one deadline_missed detection on topic command,
// within about two periods of the pause plus the deadline, attributed to the pause; a
// deadline_recovered event when the commands return.
TEST(DetectionRealtime, PausedMpcMissesTheCommandDeadline) {
  auto p = scenario("pause-mpc",
                    "  - {id: pause-mpc, kind: process.pause, target: mpc, start_s: 0.4, "
                    "duration_s: 0.2}\n");
  const fs::path d = freshDir(kOutRoot, "pause-mpc");
  auto r =
      runScenario(p, d, 195, {"--mode", "realtime", "--set", "duration_s=0.9", "--set", "reference.amplitude_m=0"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto missed = detections(d, "deadline_missed");
  const std::string e = faultEntry(readFile(d / "summary.json"), "pause-mpc");
  ASSERT_FALSE(e.empty());
  const double t_in = num(jsonField(e, "injected_at_s"));
  // The pause's detections: those on command after the injection. (A scheduling hiccup of the
  // machine can make every reader miss a deadline at once before it, e.g. all four at
  // 0.05-0.07 s in a CI run under a concurrent build; those are real misses but not this fault's.)
  std::vector<Event> on_command;
  for (const auto& ev : missed)
    if (ev.text.find("subject=command ") != std::string::npos && ev.t_s > t_in) on_command.push_back(ev);
  ASSERT_EQ(on_command.size(), 1u) << describe(missed);
  const Event& m = on_command.front();
  EXPECT_NE(m.text.find("actuator-gateway: no sample on command within its DDS deadline"), std::string::npos) << m.text;
  EXPECT_LE(m.t_s, t_in + 2 * 0.008 + 0.020 + 0.008 + 1e-9) << describe(missed);
  EXPECT_NE(jsonField(e, "reacted").find("no sample on command within its DDS deadline"), std::string::npos) << e;
  bool recovered = false;
  for (const auto& ev : events(d))
    if (ev.kind == "deadline_recovered" && ev.text.find("command") != std::string::npos && ev.t_s > m.t_s)
      recovered = true;
  EXPECT_TRUE(recovered) << describe(events(d));
}

// The DDS DEADLINE follows the scenario's periods (2.5 publishing periods, scv/dds/input_deadline.hpp;
// the QoS values themselves: DataDeadline.* in test_dds_lib), not the XML profiles' 20 ms of the
// 8 ms tick: at control_period_s = 0.024 (tick 24 ms, d = 1) the fixed 20 ms made every one of the
// four inputs report deadline_missed from the first period (measured: 4 reports at t = 0.024 s). A
// fault-free real-time run now reports none; on a loaded machine one input may still see a real
// late period (a service delayed by more than 1.5 periods: seen on one input at a time at load 4.5),
// so the assertion is that at most two inputs report, which the false-alarm regime (all four) cannot pass.
TEST(DetectionRealtime, DeadlineFollowsTheScenarioPeriods) {
  const fs::path d = freshDir(kOutRoot, "deadline-24ms");
  auto r = runScenario(kScenarioDir / "step.yaml", d, 198,
                       {"--mode", "realtime", "--set", "control_period_s=0.024", "--set", "duration_s=1.0"});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto missed = detections(d, "deadline_missed");
  std::set<std::string> inputs;
  for (const auto& m : missed) {
    const size_t at = m.text.find("subject=");
    inputs.insert(m.text.substr(at, m.text.find(' ', at) - at));
  }
  EXPECT_LE(inputs.size(), 2u) << describe(missed);
}

// bench.validation and bench.tracking read from the scenario are the settings the mpc and the
// gateway apply: a z bound of 0.5 m rejects the 1 m step's samples from the first one above it
// (and, hold_max_s after the last good one, the estimate is stale); a tracking persistence of
// 0.2 s lets a stuck fin of 0.1 s go unreported (with the default 0.05 s the same run reports it at
// 0.08 s, error 0.84 rad).
TEST(DetectionLockstep, ValidationAndTrackingSettingsFromTheScenarioAreApplied) {
  auto p = scenario("settings-applied",
                    "  - {id: stuck, kind: actuator.stuck, target: fin, start_s: 0.024, duration_s: 0.1}\n",
                    "  validation: {bounds: {z: [-10, 0.5]}, hold_max_s: 0.016}\n"
                    "  tracking: {tolerance_rad: 0.01, persist_s: 0.2}\n");
  const fs::path d = freshDir(kOutRoot, "settings-applied");
  auto r = runScenario(p, d, 197, {"--set", "duration_s=0.6"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto sensor = readCsv(d / "sensor_sample.csv");
  const size_t tc = column(sensor[0], "t_s"), zc = column(sensor[0], "z_m");
  double first_above = -1.0;
  for (size_t i = 1; i < sensor.size() && first_above < 0; ++i)
    if (num(sensor[i][zc]) > 0.5) first_above = num(sensor[i][tc]);
  ASSERT_GT(first_above, 0.0) << "the step passes z = 0.5 m";
  const auto rejected = detections(d, "sample_rejected");
  ASSERT_FALSE(rejected.empty()) << describe(detections(d));
  EXPECT_NEAR(rejected.front().t_s, first_above, 1e-9);
  EXPECT_NE(rejected.front().text.find("outside [-10, 0.5]"), std::string::npos) << rejected.front().text;
  const auto stale = detections(d, "sample_stale");
  ASSERT_FALSE(stale.empty()) << describe(detections(d));
  // the last good sample arrived one tick before; stale at the first tick more than hold_max_s after it
  EXPECT_NEAR(stale.front().t_s, (first_above - 0.008) + 0.016 + 0.008, 1e-9);
  EXPECT_TRUE(detections(d, "actuator_tracking").empty()) << describe(detections(d));
  const std::string e = faultEntry(readFile(d / "summary.json"), "stuck");
  ASSERT_FALSE(e.empty());
  EXPECT_EQ(jsonField(e, "detected_at_s"), "null") << e;
}
