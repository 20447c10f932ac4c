// Integration tests of the communication faults (comm.drop/delay/duplicate/reorder on the four data
// topics) and of sensor.latency in the running bench: `scvbench run` with the four service
// processes, lockstep unless said otherwise (docs/faults.md, "Who applies what"; the tick protocol
// with topic marks in docs/architecture.md). step.yaml has ideal sensors and actuators, so the
// recorded numbers can be checked exactly: the applied deflection of tick k is the command the
// gateway holds at tick k. Each test has its own DDS domain (181..188) and run directory.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "bench_test_support.hpp"

namespace fs = std::filesystem;
using namespace scv::test;

namespace {

const fs::path kOutRoot = testRunsRoot("comm-faults");
constexpr double kT = 0.008;  // step.yaml: tick = control period

fs::path freshDir(const std::string& name) { return scv::test::freshDir(kOutRoot, name); }
fs::path scenarioWithFaults(const std::string& name, const std::string& faults_yaml) {
  return scv::test::scenarioWithFaults(kOutRoot, name, faults_yaml);
}

long tickOf(double t) { return std::lround(t / kT); }

// Lines of a file, sorted (files written by several writers: same rows, arrival order may differ).
std::vector<std::string> sortedLines(const fs::path& p) {
  std::vector<std::string> lines;
  std::istringstream is(readFile(p));
  for (std::string l; std::getline(is, l);) lines.push_back(l);
  std::sort(lines.begin(), lines.end());
  return lines;
}

}  // namespace

// comm.drop, probability 1, on the sensor topic for 13 ticks (0.104 s): no sensor sample reaches
// anybody. The run completes (the tick protocol takes a tick without a sample), the recording
// shows the gap in the sensor seq, the mpc holds its estimate and then its command, and the
// ledger lists the fault as detected.
TEST(CommFaults, SensorDropLeavesASeqGapTheMpcHoldsAndTheLedgerHasIt) {
  auto p = scenarioWithFaults("sensor-drop",
                              "  - {id: drop-sensor, kind: comm.drop, target: sensor, start_s: 0.4, "
                              "duration_s: 0.104, params: {probability: 1}}\n");
  const fs::path d = freshDir("sensor-drop");
  auto r = runScenario(p, d, 181);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(jsonField(readFile(d / "summary.json"), "ticks_done"), "125");

  const auto sensor = readCsv(d / "sensor_sample.csv");
  const long first = tickOf(0.4), last = tickOf(0.496);  // 50..62 dropped
  ASSERT_EQ(sensor.size(), 1 + 125 - (last - first + 1));
  const auto s = rowsByTick(sensor);
  for (long k = first; k <= last; ++k) EXPECT_FALSE(s.count(k)) << "sample of tick " << k << " was not dropped";
  // the seq numbers were given before the fault queue: the gap is visible in the recording
  const size_t seq = column(sensor[0], "seq");
  EXPECT_EQ(num(s.at(first - 1)[seq]), first - 1);
  EXPECT_EQ(num(s.at(last + 1)[seq]), last + 1);

  // the mpc: a command every tick; first the held estimate (computed, status ok), then stale
  // (status 4 invalid input, the last command held), then back to normal with the samples
  const auto cmd = readCsv(d / "control_command.csv");
  ASSERT_EQ(cmd.size(), 126u);
  const auto c = rowsByTick(cmd);
  const size_t status = column(cmd[0], "status"), df = column(cmd[0], "delta_f_rad");
  EXPECT_EQ(num(c.at(first)[status]), 0) << "the held estimate is used within hold_max_s";
  long stale = -1;
  for (long k = first; k <= last; ++k)
    if (num(c.at(k)[status]) == 4) {
      stale = k;
      break;
    }
  ASSERT_GT(stale, first) << "the estimate became stale after hold_max_s (0.04 s)";
  EXPECT_NEAR((stale - (first - 1)) * kT, 0.04, kT + 1e-9);
  for (long k = stale; k <= last; ++k) {
    EXPECT_EQ(num(c.at(k)[status]), 4) << k;
    EXPECT_EQ(num(c.at(k)[df]), num(c.at(stale - 1)[df])) << "tick " << k << ": the command is held";
  }
  EXPECT_EQ(num(c.at(last + 1)[status]), 0) << "the next sample recovers";

  const std::string e = faultEntry(readFile(d / "summary.json"), "drop-sensor");
  ASSERT_FALSE(e.empty());
  EXPECT_EQ(jsonField(e, "kind"), "\"comm.drop\"");
  EXPECT_NEAR(num(jsonField(e, "injected_at_s")), 0.4, 1e-9);
  EXPECT_NEAR(num(jsonField(e, "cleared_at_s")), 0.504, 1e-9);
  ASSERT_NE(jsonField(e, "detected_at_s"), "null") << e;
  const double det = num(jsonField(e, "detected_at_s"));
  EXPECT_GE(det, 0.4 - 1e-9);
  EXPECT_LE(det, 0.504 + 1e-9) << "stale estimate or the seq gap when samples return";
  EXPECT_NE(jsonField(e, "reacted"), "[]") << e;
  // the mpc's sequence check saw the gap when the samples came back
  EXPECT_NE(readFile(d / "bench_event.csv").find("signal=sequence_gap subject=sensor"), std::string::npos);
}

// comm.delay of two ticks on the command topic for 0.2 s. With ideal actuators the applied
// deflection at tick k is the command of tick k - 2 while the delay lasts; at the onset the
// gateway holds the last command for two ticks (no fail-safe: exactly two periods), and when the
// delay ends the queued commands arrive together and the newest one is applied.
TEST(CommFaults, CommandDelayMakesTheActuatorLagByTheDelay) {
  auto p = scenarioWithFaults("command-delay",
                              "  - {id: delay-cmd, kind: comm.delay, target: command, start_s: 0.4, "
                              "duration_s: 0.2, params: {delay_s: 0.016}}\n");
  const fs::path d = freshDir("command-delay");
  auto r = runScenario(p, d, 182);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto cmd = readCsv(d / "control_command.csv"), act = readCsv(d / "actuator_state.csv");
  ASSERT_EQ(cmd.size(), 126u);
  ASSERT_EQ(act.size(), 126u);
  const auto c = rowsByTick(cmd), a = rowsByTick(act);
  const size_t cf = column(cmd[0], "delta_f_rad"), cc = column(cmd[0], "delta_c_rad");
  const size_t af = column(act[0], "delta_f_rad"), ac = column(act[0], "delta_c_rad");
  const long on = tickOf(0.4), off = tickOf(0.6);  // commands of ticks 50..74 are delayed
  for (long k = 0; k < on; ++k) EXPECT_EQ(num(a.at(k)[af]), num(c.at(k)[cf])) << k;
  for (long k = on; k < on + 2; ++k) EXPECT_EQ(num(a.at(k)[af]), num(c.at(on - 1)[cf])) << k << ": held at the onset";
  int lagging = 0;
  for (long k = on + 2; k <= off; ++k) {
    EXPECT_EQ(num(a.at(k)[af]), num(c.at(k - 2)[cf])) << "tick " << k;
    EXPECT_EQ(num(a.at(k)[ac]), num(c.at(k - 2)[cc])) << "tick " << k;
    if (num(c.at(k - 2)[cf]) != num(c.at(k)[cf])) ++lagging;
  }
  EXPECT_GT(lagging, 10) << "the commands change during the window, so the lag is visible";
  // the last delayed command (74) is due at 0.608 = tick 76, and so are 75 and 76 (delivery keeps
  // order): the gateway applies the newest, and the same-tick command from then on
  for (long k = off + 1; k < 125; ++k) EXPECT_EQ(num(a.at(k)[af]), num(c.at(k)[cf])) << k;
  const std::string e = faultEntry(readFile(d / "summary.json"), "delay-cmd");
  ASSERT_FALSE(e.empty());
  EXPECT_NEAR(num(jsonField(e, "injected_at_s")), 0.4, 1e-9);
  EXPECT_NEAR(num(jsonField(e, "cleared_at_s")), 0.6, 1e-9);
  // a two-period delay trips no watchdog and no max_age check (off in step.yaml): unnoticed
  EXPECT_EQ(readFile(d / "bench_event.csv").find("command_timeout"), std::string::npos);
}

// comm.delay of two ticks on the sensor topic with the mpc's age check on (bench.validation
// max_age_s one tick): the first delayed sample arrives two ticks after the onset, 0.016 s old, and
// is rejected as late; the ledger attributes the detection to the delay.
TEST(CommFaults, SensorDelayIsDetectedByTheMpcAgeCheck) {
  auto p = scenarioWithFaults("sensor-delay",
                              "  - {id: delay-sensor, kind: comm.delay, target: sensor, start_s: 0.4, "
                              "duration_s: 0.2, params: {delay_s: 0.016}}\n"
                              "bench:\n  validation: {max_age_s: 0.008}\n");
  const fs::path d = freshDir("sensor-delay");
  auto r = runScenario(p, d, 188, setArgs({"duration_s=0.8"}));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string e = faultEntry(readFile(d / "summary.json"), "delay-sensor");
  ASSERT_FALSE(e.empty());
  ASSERT_NE(jsonField(e, "detected_at_s"), "null") << e;
  EXPECT_NEAR(num(jsonField(e, "detected_at_s")), 0.416, 1e-9) << e;
  EXPECT_NE(jsonField(e, "reacted").find("late by 0.016"), std::string::npos) << e;
  // no sample is lost: every one is recorded, those of the window two ticks late (in order)
  EXPECT_EQ(readCsv(d / "sensor_sample.csv").size(), 101u);
}

// comm.duplicate (every command twice for 5 ticks) and comm.reorder (probability 1: every other
// command held back behind its successor for 5 ticks) on the command topic. Both show in the
// recording (repeated and decreasing seq), both are detected by the gateway's sequence check,
// and the gateway never applies an older command than the newest it has.
TEST(CommFaults, DuplicateAndReorderAreDetectedAndStaleCommandsIgnored) {
  auto p =
      scenarioWithFaults("dup-reorder",
                         "  - {id: dup-cmd, kind: comm.duplicate, target: command, start_s: 0.096, duration_s: 0.04, "
                         "params: {probability: 1}}\n"
                         "  - {id: reorder-cmd, kind: comm.reorder, target: command, start_s: 0.2, "
                         "duration_s: 0.04, params: {probability: 1}}\n");
  const fs::path d = freshDir("dup-reorder");
  auto r = runScenario(p, d, 183);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto cmd = readCsv(d / "control_command.csv"), act = readCsv(d / "actuator_state.csv");
  ASSERT_EQ(cmd.size(), 1 + 125 + 5u) << "five duplicates recorded";
  const size_t seq = column(cmd[0], "seq");
  int repeated = 0, decreasing = 0;
  for (size_t i = 2; i < cmd.size(); ++i) {
    if (num(cmd[i][seq]) == num(cmd[i - 1][seq])) ++repeated;
    if (num(cmd[i][seq]) < num(cmd[i - 1][seq])) ++decreasing;
  }
  EXPECT_EQ(repeated, 5);
  EXPECT_EQ(decreasing, 2) << "ticks 25, 27 held behind 26, 28; 29 released in order when the fault ends";

  const auto c = rowsByTick(cmd), a = rowsByTick(act);
  const size_t cf = column(cmd[0], "delta_f_rad"), af = column(act[0], "delta_f_rad");
  // duplicates: the copy is ignored, the actuator follows the same-tick command throughout
  for (long k = tickOf(0.096); k < tickOf(0.136); ++k) EXPECT_EQ(num(a.at(k)[af]), num(c.at(k)[cf])) << k;
  // reorder: at a held tick nothing arrives (the previous command is kept); at the next one the
  // successor arrives first and the held, older command after it is ignored
  const long r0 = tickOf(0.2);
  for (long k = r0; k < tickOf(0.24); ++k) {
    const bool held = (k - r0) % 2 == 0;  // 25, 27, 29 (29 is released when the fault ends, in order)
    const long applied = held ? k - 1 : k;
    EXPECT_EQ(num(a.at(k)[af]), num(c.at(applied)[cf])) << "tick " << k;
    if (!held) {
      EXPECT_NE(num(c.at(k - 1)[cf]), num(c.at(k)[cf])) << "tick " << k << ": the stale command differs";
    }
  }
  const std::string summary = readFile(d / "summary.json");
  const std::string dup = faultEntry(summary, "dup-cmd"), reo = faultEntry(summary, "reorder-cmd");
  ASSERT_FALSE(dup.empty());
  ASSERT_FALSE(reo.empty());
  EXPECT_NEAR(num(jsonField(dup, "detected_at_s")), 0.096, 1e-9) << dup;
  EXPECT_NE(jsonField(dup, "reacted").find("duplicate sample"), std::string::npos) << dup;
  ASSERT_NE(jsonField(reo, "detected_at_s"), "null") << reo;
  EXPECT_NEAR(num(jsonField(reo, "detected_at_s")), 0.208, 1e-9) << "the gap at tick 26, then the out-of-order 25";
  EXPECT_NE(jsonField(reo, "reacted").find("out-of-order sample"), std::string::npos) << reo;
}

// sensor.latency on z (3 ticks) for 0.2 s: the sample of tick k reports the truth of tick k - 3
// on z (exact: no noise), the other channels the truth of tick k.
TEST(CommFaults, SensorLatencyReportsTheTruthOfDelayEarlier) {
  auto p = scenarioWithFaults("latency",
                              "  - {id: lat-z, kind: sensor.latency, target: z, start_s: 0.2, "
                              "duration_s: 0.2, params: {delay_s: 0.024}}\n");
  const fs::path d = freshDir("latency");
  auto r = runScenario(p, d, 184, setArgs({"duration_s=0.6"}));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto truth = readCsv(d / "plant_truth.csv"), sensor = readCsv(d / "sensor_sample.csv");
  const auto tr = rowsByTick(truth), s = rowsByTick(sensor);
  const size_t tz = column(truth[0], "z_m"), sz = column(sensor[0], "z_m");
  const size_t tth = column(truth[0], "theta_rad"), sth = column(sensor[0], "theta_rad");
  int differs = 0;
  for (long k = 0; k < tickOf(0.6); ++k) {
    const bool late = k >= tickOf(0.2) && k < tickOf(0.4);
    EXPECT_EQ(num(s.at(k)[sz]), num(tr.at(late ? k - 3 : k)[tz])) << "tick " << k;
    EXPECT_EQ(num(s.at(k)[sth]), num(tr.at(k)[tth])) << "tick " << k;
    if (late && num(tr.at(k - 3)[tz]) != num(tr.at(k)[tz])) ++differs;
  }
  EXPECT_EQ(differs, tickOf(0.4) - tickOf(0.2)) << "z moves during the window: the latency is visible";
  const std::string e = faultEntry(readFile(d / "summary.json"), "lat-z");
  ASSERT_FALSE(e.empty());
  EXPECT_NEAR(num(jsonField(e, "injected_at_s")), 0.2, 1e-9);
}

// The same scenario with random communication faults (probability < 1) twice: byte-identical
// recordings, faults included.
TEST(CommFaults, LockstepRecordingsWithRandomCommFaultsAreByteIdentical) {
  auto p =
      scenarioWithFaults("random-comm",
                         "  - {id: drop-truth, kind: comm.drop, target: truth, start_s: 0.1, duration_s: 0.3, "
                         "params: {probability: 0.3}}\n"
                         "  - {id: dup-act, kind: comm.duplicate, target: actuator, start_s: 0.2, duration_s: 0.2, "
                         "params: {probability: 0.4}}\n"
                         "  - {id: reo-sensor, kind: comm.reorder, target: sensor, start_s: 0.3, duration_s: 0.2, "
                         "params: {probability: 0.3}}\n");
  const fs::path a = freshDir("random-a"), b = freshDir("random-b");
  auto ra = runScenario(p, a, 185, setArgs({"duration_s=0.6"}));
  ASSERT_EQ(ra.code, 0) << ra.err;
  auto rb = runScenario(p, b, 186, setArgs({"duration_s=0.6"}));
  ASSERT_EQ(rb.code, 0) << rb.err;
  for (const char* f : {"plant_truth.csv", "sensor_sample.csv", "control_command.csv", "actuator_state.csv"}) {
    EXPECT_FALSE(readFile(a / f).empty()) << f;
    EXPECT_TRUE(readFile(a / f) == readFile(b / f)) << f << " differs between two lockstep runs";
  }
  // written by several services: the same rows (arrival order between writers may differ)
  for (const char* f : {"bench_event.csv", "topic_mark.csv"}) EXPECT_EQ(sortedLines(a / f), sortedLines(b / f)) << f;
  // the faults did act: truths were lost, actuator states duplicated
  EXPECT_LT(readCsv(a / "plant_truth.csv").size(), 76u);
  EXPECT_GT(readCsv(a / "actuator_state.csv").size(), 76u);
  const std::string summary = readFile(a / "summary.json");
  EXPECT_NE(jsonField(faultEntry(summary, "drop-truth"), "detected_at_s"), "null");
  EXPECT_NE(jsonField(faultEntry(summary, "dup-act"), "detected_at_s"), "null");
}

// Real time, vehicle at rest at trim: every command is dropped for 0.15 s; the gateway's watchdog
// goes to its fail-safe (no command for more than two periods), and the ledger attributes it.
TEST(CommFaultsRealtime, CommandDropTripsTheGatewayFailSafe) {
  auto p = scenarioWithFaults("rt-drop",
                              "  - {id: drop-cmd, kind: comm.drop, target: command, start_s: 0.2, "
                              "duration_s: 0.15, params: {probability: 1}}\n");
  const fs::path d = freshDir("rt-drop");
  auto r = runScenario(p, d, 187, setArgs({"mode=realtime", "duration_s=0.5", "reference.amplitude_m=0"}));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string e = faultEntry(readFile(d / "summary.json"), "drop-cmd");
  ASSERT_FALSE(e.empty());
  ASSERT_NE(jsonField(e, "detected_at_s"), "null") << e;
  const double det = num(jsonField(e, "detected_at_s"));  // the first detection (DDS deadline or watchdog)
  EXPECT_GE(det, 0.2 - 1e-9) << e;
  EXPECT_LT(det, 0.35) << e;
  EXPECT_NE(jsonField(e, "reacted").find("fail-safe"), std::string::npos) << e;
  // the watchdog's fail-safe: more than two periods after the last command, within the fault
  const auto events = readCsv(d / "bench_event.csv");
  const size_t text = column(events[0], "text"), t_s = column(events[0], "t_s");
  double failsafe_at = -1;
  for (size_t i = 1; i < events.size(); ++i)
    if (events[i][text].rfind("signal=command_timeout subject=command", 0) == 0) {
      failsafe_at = num(events[i][t_s]);
      break;
    }
  EXPECT_GT(failsafe_at, 0.2 + 2 * kT - 1e-9) << "not before two periods without commands";
  EXPECT_LT(failsafe_at, 0.35);
  EXPECT_NE(readFile(d / "bench_event.csv").find("failsafe_recovered"), std::string::npos)
      << "commands came back after the fault";
}
