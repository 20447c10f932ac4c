// Integration tests of the fault wiring: `scvbench run` with the four service processes and faults
// from the scenario's faults: list (docs/faults.md). Each test has its own DDS domain (220..231) and
// run directory under the build tree; runs are short lockstep runs of step.yaml.
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include "bench_test_support.hpp"

namespace fs = std::filesystem;
using namespace scv::test;

namespace {

const fs::path kScenarios = kScenarioDir;
const fs::path kOutRoot = testRunsRoot("faults");

fs::path freshDir(const std::string& name) { return scv::test::freshDir(kOutRoot, name); }

fs::path scenarioWithFaults(const std::string& name, const std::string& faults_yaml) {
  return scv::test::scenarioWithFaults(kOutRoot, name, faults_yaml);
}

}  // namespace

TEST(FaultRunInput, UnknownKindTargetOrParameterExitsTwoListingTheValidNames) {
  auto p = scenarioWithFaults("bad-kind", "  - {kind: sensor.wobble, target: z}\n");
  auto r = runScenario(p, kOutRoot / "bad-kind-out", 221);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find(p.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("faults[0].kind"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sensor.bias"), std::string::npos) << r.err;  // the valid kinds are listed
  EXPECT_FALSE(fs::exists(kOutRoot / "bad-kind-out" / "plant_truth.csv")) << "rejected before anything started";

  p = scenarioWithFaults("bad-target", "  - {kind: sensor.bias, target: depth}\n");
  r = runScenario(p, kOutRoot / "bad-target-out", 221);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("faults[0].target"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("theta"), std::string::npos) << r.err;

  p = scenarioWithFaults("bad-param", "  - {kind: comm.drop, target: command, params: {prob: 0.5}}\n");
  r = runScenario(p, kOutRoot / "bad-param-out", 221);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("faults[0].params.prob"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("probability"), std::string::npos) << r.err;

  // a pause in lockstep is not supported (docs/faults.md): rejected, real time is required
  p = scenarioWithFaults("pause-lockstep", "  - {kind: process.pause, target: mpc, start_s: 0.2, duration_s: 0.1}\n");
  r = runScenario(p, kOutRoot / "pause-lockstep-out", 221);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("faults[0].kind"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("needs mode: realtime"), std::string::npos) << r.err;
}

// Sensor class: three NaN samples of theta. The mpc rejects them (detected at the first), holds its
// last good estimate, keeps computing finite commands, and the step still settles.
TEST(FaultLoop, SensorNanIsRejectedHeldAndReportedInTheSummary) {
  auto p = scenarioWithFaults("sensor-nan",
                              "  - {id: nan-theta, kind: sensor.nan, target: theta, start_s: 0.4, "
                              "duration_s: 0.024}\n");
  const fs::path d = freshDir("sensor-nan");
  auto r = runScenario(p, d, 222);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string summary = readFile(d / "summary.json");
  const std::string e = faultEntry(summary, "nan-theta");
  ASSERT_FALSE(e.empty()) << summary;
  EXPECT_EQ(jsonField(e, "kind"), "\"sensor.nan\"");
  EXPECT_EQ(jsonField(e, "target"), "\"theta\"");
  EXPECT_NEAR(num(jsonField(e, "injected_at_s")), 0.4, 1e-9);
  EXPECT_NEAR(num(jsonField(e, "cleared_at_s")), 0.424, 1e-9);
  EXPECT_NEAR(num(jsonField(e, "detected_at_s")), 0.4, 1e-9);
  EXPECT_NE(jsonField(e, "reacted").find("mpc: sample rejected (nan on theta)"), std::string::npos) << e;

  // effect: the emulator published NaN theta for exactly the three ticks, the mpc's commands
  // stayed finite, and the depth still settles at 1 m
  auto sensor = readCsv(d / "sensor_sample.csv");
  const size_t thc = column(sensor[0], "theta_rad");
  auto during = rowsIn(sensor, 0.4, 0.424);
  ASSERT_EQ(during.size(), 3u);
  for (auto& row : during) EXPECT_TRUE(std::isnan(num(row[thc]))) << row[thc];
  for (auto& row : rowsIn(sensor, 0.424, 1.0)) EXPECT_FALSE(std::isnan(num(row[thc])));
  auto cmd = readCsv(d / "control_command.csv");
  const size_t fc = column(cmd[0], "delta_f_rad");
  for (size_t i = 1; i < cmd.size(); ++i) EXPECT_TRUE(std::isfinite(num(cmd[i][fc]))) << "row " << i;
  auto truth = readCsv(d / "plant_truth.csv");
  const size_t zc = column(truth[0], "z_m");
  EXPECT_NEAR(num(truth.back()[zc]), 1.0, 0.02);

  // every injection, removal and detection is a bench event
  const std::string events = readFile(d / "bench_event.csv");
  EXPECT_NE(events.find("fault_injected"), std::string::npos);
  EXPECT_NE(events.find("fault_cleared"), std::string::npos);
  EXPECT_NE(events.find("fault_detected"), std::string::npos);
}

// Determinism: the same scenario and seed, with random sensor faults (spikes on z, noise on theta),
// give byte-identical recordings, fault events included.
TEST(FaultLoop, LockstepRecordingsWithRandomFaultsAreByteIdentical) {
  auto p =
      scenarioWithFaults("random-faults",
                         "  - {id: spikes-z, kind: sensor.spikes, target: z, start_s: 0.1, duration_s: 0.4, "
                         "params: {probability: 0.3, amplitude: 200}}\n"
                         "  - {id: noise-q, kind: sensor.noise_scale, target: q, start_s: 0.2, duration_s: 0.3}\n");
  const fs::path a = freshDir("random-a"), b = freshDir("random-b");
  auto ra = runScenario(p, a, 223, {"--set", "duration_s=0.6", "--set", "sensors.q.noise_std=0.01"});
  ASSERT_EQ(ra.code, 0) << ra.err;
  auto rb = runScenario(p, b, 224, {"--set", "duration_s=0.6", "--set", "sensors.q.noise_std=0.01"});
  ASSERT_EQ(rb.code, 0) << rb.err;
  for (const char* f :
       {"plant_truth.csv", "sensor_sample.csv", "control_command.csv", "actuator_state.csv", "bench_event.csv"}) {
    EXPECT_FALSE(readFile(a / f).empty()) << f;
    EXPECT_TRUE(readFile(a / f) == readFile(b / f)) << f << " differs between two lockstep runs";
  }
  // the spikes (200 m, outside the validator's bounds) were rejected, so the spike fault is detected
  const std::string e = faultEntry(readFile(a / "summary.json"), "spikes-z");
  ASSERT_FALSE(e.empty());
  EXPECT_NE(jsonField(e, "detected_at_s"), "null") << e;
}

// Actuator class: the fin jams at 0 rad (trim 0.099 rad) for 0.2 s. The applied fin angle is 0
// during the fault and follows the command again afterwards; the gateway's tracking monitor
// reports it (|commanded - applied| > 0.01 rad for 0.05 s).
TEST(FaultLoop, StuckFinHoldsItsAngleAndTheTrackingMonitorReportsIt) {
  auto p = scenarioWithFaults("fin-stuck",
                              "  - {id: fin-stuck, kind: actuator.stuck, target: fin, start_s: 0.3, "
                              "duration_s: 0.2, params: {angle_rad: 0.0}}\n");
  const fs::path d = freshDir("fin-stuck");
  auto r = runScenario(p, d, 225, {"--set", "duration_s=0.8"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto act = readCsv(d / "actuator_state.csv");
  auto cmd = readCsv(d / "control_command.csv");
  const size_t af = column(act[0], "delta_f_rad"), cf = column(cmd[0], "delta_f_rad");
  const auto during = rowsIn(act, 0.3, 0.5);
  ASSERT_EQ(during.size(), 25u);
  for (auto& row : during) EXPECT_EQ(num(row[af]), 0.0);
  // after the fault the ideal actuator applies the command of the same tick again
  const auto act_after = rowsIn(act, 0.5, 0.8), cmd_after = rowsIn(cmd, 0.5, 0.8);
  ASSERT_EQ(act_after.size(), cmd_after.size());
  for (size_t i = 0; i < act_after.size(); ++i) EXPECT_EQ(num(act_after[i][af]), num(cmd_after[i][cf]));
  const std::string e = faultEntry(readFile(d / "summary.json"), "fin-stuck");
  ASSERT_FALSE(e.empty());
  ASSERT_NE(jsonField(e, "detected_at_s"), "null") << e;
  const double det = num(jsonField(e, "detected_at_s"));
  EXPECT_GE(det, 0.3 + 0.05 - 1e-9);
  EXPECT_LE(det, 0.3 + 0.05 + 0.016 + 1e-9);  // persist time plus at most two ticks
  EXPECT_NE(jsonField(e, "reacted").find("gateway"), std::string::npos) << e;
}

// Plant class: a 500 N force pulse for 0.048 s. The truth leaves the nominal trajectory from the
// pulse on (and not before); no detector covers plant faults yet (the residual monitor is not
// wired), so only the effect and the ledger's times are asserted.
TEST(FaultLoop, PlantForcePulseMovesTheTruthAndIsLedgered) {
  const fs::path nominal = freshDir("plant-nominal"), d = freshDir("plant-pulse");
  ASSERT_EQ(runScenario(kScenarios / "step.yaml", nominal, 226, {"--set", "duration_s=0.6"}).code, 0);
  auto p = scenarioWithFaults("plant-pulse",
                              "  - {id: pulse, kind: plant.force_pulse, target: plant, start_s: 0.2, "
                              "duration_s: 0.048, params: {force_n: 500, moment_nm: 0}}\n");
  auto r = runScenario(p, d, 227, {"--set", "duration_s=0.6"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto a = readCsv(nominal / "plant_truth.csv"), b = readCsv(d / "plant_truth.csv");
  ASSERT_EQ(a.size(), b.size());
  const size_t tc = column(a[0], "t_s"), wc = column(a[0], "w_mps");
  double max_diff_after = 0.0;
  for (size_t i = 1; i < a.size(); ++i) {
    const double t = num(a[i][tc]);
    const double diff = std::abs(num(a[i][wc]) - num(b[i][wc]));
    if (t <= 0.2 + 1e-9)
      EXPECT_EQ(diff, 0.0) << "t = " << t;  // truth(0.2) is before the pulse acts
    else
      max_diff_after = std::max(max_diff_after, diff);
  }
  EXPECT_GT(max_diff_after, 1e-4);
  const std::string e = faultEntry(readFile(d / "summary.json"), "pulse");
  ASSERT_FALSE(e.empty());
  EXPECT_NEAR(num(jsonField(e, "injected_at_s")), 0.2, 1e-9);
  EXPECT_NEAR(num(jsonField(e, "cleared_at_s")), 0.248, 1e-9);  // six 8 ms ticks
}

// Live injection: `scvbench up` in the background, `inject` NaN theta, `clear` it, `down`. The NaN
// shows in the published samples exactly between the injection and the removal events, both
// stamped with bench time; the mpc detects it; the summary lists the live fault.
TEST(LiveFaults, InjectAndClearOnABenchStartedWithUp) {
  const fs::path state = kOutRoot / "up-state.json";
  fs::create_directories(kOutRoot);
  fs::remove(state);
  ::setenv("SCVBENCH_UP_STATE", state.c_str(), 1);  // inherited by every scvbench below
  const fs::path d = freshDir("live-up");
  // at rest at trim (reference 0), so the recording shows the fault and nothing else
  const pid_t up = startScvbench({"up", (kScenarios / "step.yaml").string(), "--out", d.string(), "--domain", "228",
                                  "--set", "reference.amplitude_m=0"},
                                 kOutRoot / "live-up.err");
  for (int i = 0; i < 600 && !fs::exists(state); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(fs::exists(state)) << readFile(kOutRoot / "live-up.err");

  auto r = scvbench({"inject", "sensor.nan", "--target", "theta", "--id", "live-nan"}, kOutRoot / "live-inject.err");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "live-nan\n");
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  r = scvbench({"clear", "live-nan"}, kOutRoot / "live-clear.err");
  EXPECT_EQ(r.code, 0) << r.err;
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  r = scvbench({"down"}, kOutRoot / "live-down.err");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(waitExit(up), 0) << readFile(kOutRoot / "live-up.err");
  EXPECT_FALSE(fs::exists(state)) << "up removes its state file";
  ::unsetenv("SCVBENCH_UP_STATE");

  const std::string summary = readFile(d / "summary.json");
  const std::string e = faultEntry(summary, "live-nan");
  ASSERT_FALSE(e.empty()) << summary;
  EXPECT_EQ(jsonField(e, "origin"), "\"live\"");
  ASSERT_NE(jsonField(e, "cleared_at_s"), "null") << e;
  const double t_in = num(jsonField(e, "injected_at_s")), t_out = num(jsonField(e, "cleared_at_s"));
  EXPECT_GT(t_in, 0.0);
  // at least the test's pause between inject and clear; at most that plus the start-up and DDS
  // discovery of the `clear` process
  EXPECT_GT(t_out - t_in, 0.6 - 0.016);
  EXPECT_LT(t_out - t_in, 5.0);

  // the samples carry NaN theta exactly while the fault is active (between the two events)
  auto sensor = readCsv(d / "sensor_sample.csv");
  const size_t st = column(sensor[0], "t_s"), sth = column(sensor[0], "theta_rad");
  size_t nan = 0;
  for (size_t i = 1; i < sensor.size(); ++i) {
    const double t = num(sensor[i][st]);
    const bool active = t >= t_in - 1e-9 && t < t_out - 1e-9;
    if (active) ++nan;
    EXPECT_EQ(std::isnan(num(sensor[i][sth])), active) << "t = " << t;
  }
  EXPECT_GT(nan, 30u);
  // detected by the mpc's validator as soon as the first NaN sample reaches it
  ASSERT_NE(jsonField(e, "detected_at_s"), "null") << e;
  EXPECT_GE(num(jsonField(e, "detected_at_s")), t_in - 1e-9);
  EXPECT_LE(num(jsonField(e, "detected_at_s")), t_in + 3 * 0.008 + 1e-9);
  EXPECT_NE(jsonField(e, "reacted").find("mpc: sample rejected (nan on theta)"), std::string::npos) << e;
  const std::string events = readFile(d / "bench_event.csv");
  EXPECT_NE(events.find("id=live-nan kind=sensor.nan target=theta origin=live"), std::string::npos) << events;
  EXPECT_NE(readFile(d / "fault_command.csv").find("live-nan"), std::string::npos);
}

// A service a process fault took down reads no fault command: the state file names it, and the
// operator's later commands wait for the others only (they used to wait out the 5 s match
// timeout and fail with "does not answer" for the rest of the run).
TEST(LiveFaults, CommandsStillReachTheBenchWhileAServiceIsDown) {
  const fs::path state = kOutRoot / "up-down-state.json";
  fs::create_directories(kOutRoot);
  fs::remove(state);
  ::setenv("SCVBENCH_UP_STATE", state.c_str(), 1);
  const fs::path d = freshDir("live-down");
  const pid_t up = startScvbench({"up", (kScenarios / "step.yaml").string(), "--out", d.string(), "--domain", "145",
                                  "--set", "reference.amplitude_m=0", "--set", "mpc.controller=baseline"},
                                 kOutRoot / "live-down-up.err");
  for (int i = 0; i < 600 && !fs::exists(state); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(fs::exists(state)) << readFile(kOutRoot / "live-down-up.err");
  EXPECT_NE(readFile(state).find("\"down\": []"), std::string::npos) << readFile(state);

  auto r = scvbench({"inject", "process.kill", "--target", "mpc", "--id", "mpc-gone"}, kOutRoot / "live-down-k.err");
  ASSERT_EQ(r.code, 0) << r.err;
  bool listed = false;
  for (int i = 0; i < 100 && !listed; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    listed = readFile(state).find("\"mpc\"") != std::string::npos;
  }
  EXPECT_TRUE(listed) << "the state file does not name the killed mpc:\n" << readFile(state);

  const auto t0 = std::chrono::steady_clock::now();
  r = scvbench({"inject", "sensor.bias", "--target", "z", "--id", "bias-after"}, kOutRoot / "live-down-b.err");
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.code, 0) << r.err;
  // discovery of the three services and the recorder, not the 5 s timeout
  EXPECT_LT(took, 4.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  r = scvbench({"clear", "bias-after"}, kOutRoot / "live-down-c.err");
  EXPECT_EQ(r.code, 0) << r.err;
  r = scvbench({"down"}, kOutRoot / "live-down-d.err");
  EXPECT_EQ(r.code, 0) << r.err;
  waitExit(up);
  ::unsetenv("SCVBENCH_UP_STATE");

  const std::string summary = readFile(d / "summary.json");
  const std::string e = faultEntry(summary, "bias-after");
  ASSERT_FALSE(e.empty()) << summary;
  EXPECT_EQ(jsonField(e, "origin"), "\"live\"");
  EXPECT_NE(jsonField(e, "cleared_at_s"), "null") << e;
  // the sensor emulator applied it: z carries the 0.1 m offset while it was active
  const double t_in = num(jsonField(e, "injected_at_s")), t_out = num(jsonField(e, "cleared_at_s"));
  // (the reading minus the truth of its tick, averaged: the emulator's noise is zero-mean)
  auto sensor = readCsv(d / "sensor_sample.csv");
  auto truth = readCsv(d / "plant_truth.csv");
  ASSERT_GT(sensor.size(), 10u);
  ASSERT_GT(truth.size(), 10u);
  std::map<std::string, double> z_true;
  for (size_t i = 1; i < truth.size(); ++i)
    z_true[truth[i][column(truth[0], "tick")]] = num(truth[i][column(truth[0], "z_m")]);
  double sum_on = 0.0, sum_off = 0.0;
  size_t on = 0, off = 0;
  const size_t st = column(sensor[0], "t_s"), sk = column(sensor[0], "tick"), sz = column(sensor[0], "z_m");
  for (size_t i = 1; i < sensor.size(); ++i) {
    const auto it = z_true.find(sensor[i][sk]);
    if (it == z_true.end()) continue;
    const double t = num(sensor[i][st]), dz = num(sensor[i][sz]) - it->second;
    if (t >= t_in + 1e-9 && t < t_out - 1e-9) {
      sum_on += dz;
      ++on;
    } else if (t < t_in - 0.05) {
      sum_off += dz;
      ++off;
    }
  }
  ASSERT_GT(on, 20u);
  ASSERT_GT(off, 20u);
  EXPECT_NEAR(sum_on / on, 0.1, 0.01);
  EXPECT_NEAR(sum_off / off, 0.0, 0.01);
  EXPECT_FALSE(faultEntry(summary, "mpc-gone").empty()) << summary;
}

// Process class: SIGKILL of the mpc in a real-time run, restarted 0.3 s later. The gateway goes to
// its fail-safe (hold) within two periods after the deadline of the last command it got, the bench
// reports it (summary faults, detection by the gateway), plant, emulator and gateway keep running
// through the gap, and the restarted mpc takes control back.
TEST(FaultLoop, KilledMpcSendsTheGatewayToFailSafeAndARestartedMpcTakesBack) {
  auto p = scenarioWithFaults("kill-mpc",
                              "  - {id: kill-mpc, kind: process.kill, target: mpc, start_s: 0.6, "
                              "duration_s: 0.3, params: {signal: 9}}\n");
  const fs::path d = freshDir("kill-mpc");
  // at rest at trim (reference 0): the real-time loop is not excited, so what changes is the fault's doing
  auto r =
      runScenario(p, d, 229, {"--mode", "realtime", "--set", "duration_s=2.5", "--set", "reference.amplitude_m=0"});
  ASSERT_EQ(r.code, 0) << r.err;
  const double T = 0.008;
  auto cmd = readCsv(d / "control_command.csv");
  const size_t ct = column(cmd[0], "t_s"), cc = column(cmd[0], "computed");
  // the gap in the commands: the last one before it (t_L) and the first one after (t_R)
  double t_L = -1, t_R = -1;
  for (size_t i = 2; i < cmd.size(); ++i) {
    const double a = num(cmd[i - 1][ct]), b = num(cmd[i][ct]);
    if (b - a > 0.1) {
      t_L = a;
      t_R = b;
    }
  }
  ASSERT_GT(t_L, 0.55) << "no gap in the commands";
  EXPECT_LT(t_L, 0.62);
  EXPECT_GT(t_R, 0.9);  // nothing from the mpc while it is down ...
  EXPECT_LT(t_R, 2.3);  // ... and the restarted one publishes again
  size_t computed_after = 0;
  for (size_t i = 1; i < cmd.size(); ++i)
    if (num(cmd[i][ct]) >= t_R && cmd[i][cc] == "1") ++computed_after;
  EXPECT_GT(computed_after, 10u);

  const std::string e = faultEntry(readFile(d / "summary.json"), "kill-mpc");
  ASSERT_FALSE(e.empty());
  ASSERT_NE(jsonField(e, "detected_at_s"), "null") << e;
  const double det = num(jsonField(e, "detected_at_s"));
  // fail-safe at the first gateway tick more than two periods after the last command arrived; it
  // arrives at most one gateway tick after it was stamped (transport), its deadline is t_L + T
  EXPECT_GT(det, t_L + 2 * T - 1e-9);
  EXPECT_LE(det, t_L + T + 2 * T + T + 1e-9) << e;
  EXPECT_NE(jsonField(e, "reacted").find("gateway: fail-safe"), std::string::npos) << e;

  // the other services kept running through the gap: truth and actuator state every tick
  for (const char* f : {"plant_truth.csv", "actuator_state.csv", "sensor_sample.csv"}) {
    auto rows = readCsv(d / f);
    const size_t tc = column(rows[0], "t_s");
    size_t in_gap = 0;
    for (size_t i = 1; i < rows.size(); ++i)
      if (num(rows[i][tc]) > t_L && num(rows[i][tc]) < t_R) ++in_gap;
    EXPECT_GT(in_gap, static_cast<size_t>(0.8 * (t_R - t_L) / T)) << f;
  }
  // hold: the fin stays at the last command during the gap
  auto act = readCsv(d / "actuator_state.csv");
  const size_t at = column(act[0], "t_s"), af = column(act[0], "delta_f_rad");
  std::set<std::string> during;
  for (size_t i = 1; i < act.size(); ++i) {
    const double t = num(act[i][at]);
    if (t > det + 1e-9 && t < t_R - 1e-9) during.insert(act[i][af]);
  }
  EXPECT_EQ(during.size(), 1u);
  // the restarted mpc's commands end the fail-safe: the gateway reports it within a tick or two
  double recovered = -1;
  for (const auto& row : readCsv(d / "bench_event.csv"))
    if (row.size() > 5 && row[5] == "failsafe_recovered") recovered = num(row[0]);
  EXPECT_GE(recovered, t_R - 1e-9);
  EXPECT_LE(recovered, t_R + 3 * T + 1e-9);
  // DDS LIVELINESS on the gateway's command input: the killed mpc's writer is reported lost within
  // its lease (200 ms, config/qos/scv_bench_qos.xml) plus a gateway period and scheduling slack,
  // and alive again once the restarted mpc's writer matches.
  double lost = -1, alive_again = -1;
  for (const auto& row : readCsv(d / "bench_event.csv")) {
    if (row.size() < 7) continue;
    if (row[5] == "fault_detected" && row[6].find("signal=liveliness_lost subject=mpc ") != std::string::npos &&
        lost < 0)
      lost = num(row[0]);
    if (row[5] == "liveliness_recovered" && row[6].find("(mpc)") != std::string::npos) alive_again = num(row[0]);
  }
  EXPECT_GT(lost, t_L);
  EXPECT_LE(lost, t_L + 0.2 + 0.15);
  EXPECT_GT(alive_again, lost);
  EXPECT_NE(jsonField(e, "reacted").find("lost its DDS liveliness"), std::string::npos) << e;
  // and the mpc computes on valid samples again (status 0 = ok, not 4 = invalid input)
  const size_t cs = column(cmd[0], "status");
  size_t ok_after = 0;
  for (size_t i = 1; i < cmd.size(); ++i)
    if (num(cmd[i][ct]) > t_R + 0.1 && cmd[i][cs] == "0") ++ok_after;
  EXPECT_GT(ok_after, 10u);
}

// Compute class: 12 ms of extra computation per 8 ms control period for 0.2 s (real time, at rest).
// The mpc's steps overrun their deadlines while the fault lasts (flagged in the commands) and its
// period-overrun detector reports it.
TEST(FaultLoop, MpcComputeDelayOverrunsTheControlPeriodAndIsDetected) {
  auto p = scenarioWithFaults("compute-delay",
                              "  - {id: slow-mpc, kind: compute.mpc_delay, target: mpc, start_s: 0.5, "
                              "duration_s: 0.2, params: {delay_s: 0.012}}\n");
  const fs::path d = freshDir("compute-delay");
  auto r =
      runScenario(p, d, 220, {"--mode", "realtime", "--set", "duration_s=1.2", "--set", "reference.amplitude_m=0"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto cmd = readCsv(d / "control_command.csv");
  const size_t ct = column(cmd[0], "t_s"), cm = column(cmd[0], "deadline_missed");
  size_t missed_during = 0;
  for (size_t i = 1; i < cmd.size(); ++i)
    if (num(cmd[i][ct]) >= 0.5 - 1e-9 && num(cmd[i][ct]) < 0.7 - 1e-9 && cmd[i][cm] == "1") ++missed_during;
  EXPECT_GE(missed_during, 8u);  // every computed step in the window overruns (12 ms > 8 ms), one in two periods runs
  const std::string e = faultEntry(readFile(d / "summary.json"), "slow-mpc");
  ASSERT_FALSE(e.empty());
  ASSERT_NE(jsonField(e, "detected_at_s"), "null") << e;
  EXPECT_GE(num(jsonField(e, "detected_at_s")), 0.5 - 1e-9);
  EXPECT_LE(num(jsonField(e, "detected_at_s")), 0.5 + 0.024 + 1e-9);
  EXPECT_NE(jsonField(e, "reacted").find("mpc: control step overran its period"), std::string::npos) << e;
}

// Real time: a command a little after the gateway's wake-up (0.7 T) is still applied in its own
// tick. compute.mpc_delay of 3.9 ms for 0.3 s delays each command's publication from the mpc's
// 0.2 T wake-up to ~0.75 T, inside the gateway's bounded wait (RealtimePhase::kGatewayCommandWait,
// 0.1 T): the actuator state of tick k carries tick k's command, and the mpc does not count a
// deadline miss. Measured on this machine (2 cores, idle or with one core busy): 32-35 of the 35
// commands in the window on time; without the wait 0 of 35 (each applied a tick late, 37 misses).
// At SCHED_FIFO (bench.realtime_priority), as a loaded rig runs: what is tested is the phase plan,
// and under SCHED_OTHER another job's builds (or the qemu CAN tests beside it in ctest -j2) can
// delay a wake-up by a period and skip a command.
TEST(FaultLoop, CommandJustAfterTheGatewaysWakeUpIsAppliedInItsTick) {
  auto p = scenarioWithFaults("late-command",
                              "  - {id: slow-mpc, kind: compute.mpc_delay, target: mpc, start_s: 0.1, "
                              "duration_s: 0.3, params: {delay_s: 0.0039}}\n");
  const fs::path d = freshDir("late-command");
  auto r =
      runScenario(p, d, 231, {"--mode", "realtime", "--set", "duration_s=0.6", "--set", "bench.realtime_priority=50"});
  ASSERT_EQ(r.code, 0) << r.err;
  auto cmd = readCsv(d / "control_command.csv");
  auto act = readCsv(d / "actuator_state.csv");
  const size_t ct = column(cmd[0], "t_s"), ck = column(cmd[0], "tick"), cc = column(cmd[0], "computed"),
               cf = column(cmd[0], "delta_f_rad"), cm = column(cmd[0], "deadline_missed");
  const size_t ak = column(act[0], "tick"), af = column(act[0], "delta_f_rad");
  std::map<std::string, double> applied;
  for (size_t i = 1; i < act.size(); ++i) applied[act[i][ak]] = num(act[i][af]);
  size_t n = 0, on_time = 0, missed = 0;
  for (size_t i = 1; i < cmd.size(); ++i) {
    const double t = num(cmd[i][ct]);
    if (t < 0.1 + 0.016 || t >= 0.4 || cmd[i][cc] != "1" || !applied.count(cmd[i][ck])) continue;
    ++n;
    if (applied[cmd[i][ck]] == num(cmd[i][cf])) ++on_time;  // the 1 m step's commands change every tick
    if (cmd[i][cm] == "1") ++missed;
  }
  ASSERT_GE(n, 30u);
  EXPECT_GE(4 * on_time, 3 * n) << on_time << " of " << n << " commands applied in their own tick";
  EXPECT_LE(4 * missed, n) << missed << " of " << n << " counted as deadline misses";
}

// Process class, pause: SIGSTOP of the sensor emulator for 0.3 s (real time, at rest). No samples
// while it is stopped, the mpc's estimate goes stale after its hold time (the detection), the bench
// is not failed for it, and after SIGCONT the samples come back.
TEST(FaultLoop, PausedSensorEmulatorStalesTheEstimateAndResumes) {
  auto p = scenarioWithFaults("pause-sensor",
                              "  - {id: pause-sensor, kind: process.pause, target: sensor-emulator, "
                              "start_s: 0.4, duration_s: 0.3}\n");
  const fs::path d = freshDir("pause-sensor");
  auto r =
      runScenario(p, d, 230, {"--mode", "realtime", "--set", "duration_s=1.2", "--set", "reference.amplitude_m=0"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string e = faultEntry(readFile(d / "summary.json"), "pause-sensor");
  ASSERT_FALSE(e.empty());
  ASSERT_NE(jsonField(e, "detected_at_s"), "null") << e;
  const double t_in = num(jsonField(e, "injected_at_s")), det = num(jsonField(e, "detected_at_s"));
  EXPECT_GT(det, t_in);
  EXPECT_LE(det, t_in + 0.04 + 3 * 0.008 + 1e-9);  // hold_max_s plus a few periods
  EXPECT_NE(jsonField(e, "reacted").find("mpc: estimate stale"), std::string::npos) << e;
  auto sensor = readCsv(d / "sensor_sample.csv");
  const size_t st = column(sensor[0], "t_s");
  size_t during = 0, after = 0;
  for (size_t i = 1; i < sensor.size(); ++i) {
    const double t = num(sensor[i][st]);
    if (t > t_in + 0.02 && t < 0.68) ++during;
    if (t > 0.8) ++after;
  }
  EXPECT_EQ(during, 0u);
  EXPECT_GT(after, 30u);
}
