// Integration tests of the compute and process faults in lockstep (virtual time) in the running
// bench: `scvbench run` with the four service processes (docs/faults.md, "Process faults in
// lockstep", compute.mpc_delay). step.yaml has ideal sensors and actuators, so the applied
// deflection of tick k is exactly the command the gateway holds at tick k. Each test has its own
// DDS domain (161..169, 204..206) and run directory.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "bench_test_support.hpp"
#include "scv/dds/lockstep.hpp"

namespace fs = std::filesystem;
using namespace scv::test;

namespace {

const fs::path kOutRoot = testRunsRoot("lockstep-process-faults");
constexpr double kT = 0.008;  // step.yaml: tick = control period

fs::path freshDir(const std::string& name) { return scv::test::freshDir(kOutRoot, name); }
fs::path scenarioWithFaults(const std::string& name, const std::string& faults_yaml) {
  return scv::test::scenarioWithFaults(kOutRoot, name, faults_yaml);
}

long tickOf(double t) { return std::lround(t / kT); }

// The TopicMark samples of `topic` in a run's topic_mark.csv (ticks without a sample: sent by the
// writer, or by the supervisor for a killed one): tick -> published count.
std::map<long, double> marksOf(const fs::path& run_dir, const std::string& topic) {
  const auto marks = readCsv(run_dir / "topic_mark.csv");
  const size_t mt = column(marks[0], "topic"), mtick = column(marks[0], "tick"), mp = column(marks[0], "published");
  std::map<long, double> out;
  for (size_t i = 1; i < marks.size(); ++i)
    if (marks[i][mt] == topic) out[std::lround(num(marks[i][mtick]))] = num(marks[i][mp]);
  return out;
}

}  // namespace

// compute.mpc_delay of two ticks (0.016 s) for 0.2 s in lockstep: the command computed at tick k
// is released at tick k + 2 (virtual time: the run is not slowed), so the applied deflection at
// tick k is the command of tick k - 2 during the fault; at the onset the gateway holds the last
// command for two ticks (exactly two periods: no fail-safe). The mpc reports the overrun at the
// first late step, which the ledger attributes to the fault.
TEST(LockstepComputeFaults, MpcDelayReleasesTheCommandTwoTicksLate) {
  auto p = scenarioWithFaults("mpc-delay",
                              "  - {id: slow-mpc, kind: compute.mpc_delay, target: mpc, start_s: 0.4, "
                              "duration_s: 0.2, params: {delay_s: 0.016}}\n");
  const fs::path d = freshDir("mpc-delay");
  auto r = runScenario(p, d, 161);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string summary = readFile(d / "summary.json");
  EXPECT_EQ(jsonField(summary, "ticks_done"), "125");
  const auto cmd = readCsv(d / "control_command.csv"), act = readCsv(d / "actuator_state.csv");
  ASSERT_EQ(cmd.size(), 126u) << "every command is recorded, late ones included";
  ASSERT_EQ(act.size(), 126u);
  const auto c = rowsByTick(cmd), a = rowsByTick(act);
  const size_t cf = column(cmd[0], "delta_f_rad"), cc = column(cmd[0], "delta_c_rad");
  const size_t af = column(act[0], "delta_f_rad"), ac = column(act[0], "delta_c_rad");
  const size_t computed = column(cmd[0], "computed");
  const long on = tickOf(0.4), off = tickOf(0.6);  // the steps of ticks 50..74 are late
  for (long k = 0; k < on; ++k) EXPECT_EQ(num(a.at(k)[af]), num(c.at(k)[cf])) << k;
  for (long k = on; k < on + 2; ++k) EXPECT_EQ(num(a.at(k)[af]), num(c.at(on - 1)[cf])) << k << ": held at the onset";
  int lagging = 0;
  for (long k = on + 2; k <= off; ++k) {
    EXPECT_EQ(num(a.at(k)[af]), num(c.at(k - 2)[cf])) << "tick " << k;
    EXPECT_EQ(num(a.at(k)[ac]), num(c.at(k - 2)[cc])) << "tick " << k;
    EXPECT_EQ(num(c.at(k - 2)[computed]), 1) << "tick " << k - 2 << ": a computed command, only late";
    if (num(c.at(k - 2)[cf]) != num(c.at(k)[cf])) ++lagging;
  }
  EXPECT_GT(lagging, 10) << "the commands change during the window, so the lag is visible";
  // the last late command (74) is due at tick 76, and 75, 76 wait behind it: the gateway applies
  // the newest, then the same-tick command again
  for (long k = off + 1; k < 125; ++k) EXPECT_EQ(num(a.at(k)[af]), num(c.at(k)[cf])) << k;

  const std::string e = faultEntry(summary, "slow-mpc");
  ASSERT_FALSE(e.empty()) << summary;
  EXPECT_EQ(jsonField(e, "kind"), "\"compute.mpc_delay\"");
  EXPECT_NEAR(num(jsonField(e, "injected_at_s")), 0.4, 1e-9);
  EXPECT_NEAR(num(jsonField(e, "cleared_at_s")), 0.6, 1e-9);
  ASSERT_NE(jsonField(e, "detected_at_s"), "null") << e;
  EXPECT_NEAR(num(jsonField(e, "detected_at_s")), 0.4, 1e-9) << "the mpc's overrun at the first late step";
  EXPECT_NE(jsonField(e, "reacted").find("2 tick(s) late"), std::string::npos) << e;
  // one overrun report for the run of late steps; two periods without a command trip no watchdog
  const std::string events = readFile(d / "bench_event.csv");
  EXPECT_EQ(events.find("compute_overrun"), events.rfind("compute_overrun")) << "reported once";
  EXPECT_EQ(events.find("command_timeout"), std::string::npos);
}

// A compute delay of more than two periods (0.03 s -> 4 ticks) leaves the gateway without a
// command for four ticks at the onset: its watchdog goes to fail-safe after two periods, and
// recovers when the late commands arrive.
TEST(LockstepComputeFaults, MpcDelayBeyondTwoPeriodsTripsTheGatewayWatchdog) {
  auto p = scenarioWithFaults("mpc-delay-long",
                              "  - {id: slow-mpc, kind: compute.mpc_delay, target: mpc, "
                              "start_s: 0.4, duration_s: 0.2, params: {delay_s: 0.03}}\n");
  const fs::path d = freshDir("mpc-delay-long");
  auto r = runScenario(p, d, 162, setArgs({"duration_s=0.8"}));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string events = readFile(d / "bench_event.csv");
  EXPECT_NE(events.find("command_timeout"), std::string::npos) << events;
  EXPECT_NE(events.find("failsafe_recovered"), std::string::npos) << events;
  const auto cmd = readCsv(d / "control_command.csv"), act = readCsv(d / "actuator_state.csv");
  const auto c = rowsByTick(cmd), a = rowsByTick(act);
  const size_t cf = column(cmd[0], "delta_f_rad"), af = column(act[0], "delta_f_rad");
  const long on = tickOf(0.4);
  // 0.03 s rounds up to 4 ticks: from on + 4 the command of k - 4 is applied
  for (long k = on + 4; k <= tickOf(0.6); ++k) EXPECT_EQ(num(a.at(k)[af]), num(c.at(k - 4)[cf])) << "tick " << k;
  const std::string e = faultEntry(readFile(d / "summary.json"), "slow-mpc");
  ASSERT_FALSE(e.empty());
  ASSERT_NE(jsonField(e, "detected_at_s"), "null") << e;
  EXPECT_NEAR(num(jsonField(e, "detected_at_s")), 0.4, 1e-9) << e;
  EXPECT_NE(jsonField(e, "reacted").find("fail"), std::string::npos) << "the gateway's fail-safe is a reaction: " << e;
}

namespace {
// step.yaml, killed mpc at 0.4 s for the rest of the run, gateway fail-safe: trim to a set value.
fs::path killMpcScenario(const std::string& name) {
  return scenarioWithFaults(name,
                            "  - {id: kill-mpc, kind: process.kill, target: mpc, start_s: 0.4}\n"
                            "bench:\n  failsafe: {mode: trim, timeout_periods: 2, trim_rad: [0.0875, -0.0275]}\n");
}
}  // namespace

// process.kill of the mpc in lockstep (no duration: dead for the rest of the run). The supervisor
// kills it between ticks 49 and 50, stops waiting for its acks and marks the command topic on its
// behalf, so the plant, sensor-emulator and gateway run every tick to the end; the gateway's
// watchdog goes to its fail-safe more than two periods after the last command (tick 49, 0.392 s):
// at tick 52, 0.416 s, and applies the trim from then on. The ledger attributes it to the kill.
TEST(LockstepProcessFaults, KilledMpcTripsTheGatewayFailSafeAndTheRestRunsOn) {
  const fs::path d = freshDir("kill-mpc");
  auto r = runScenario(killMpcScenario("kill-mpc"), d, 163, setArgs({"duration_s=0.6"}));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string summary = readFile(d / "summary.json");
  EXPECT_EQ(jsonField(summary, "ticks_done"), "75");
  EXPECT_EQ(readCsv(d / "plant_truth.csv").size(), 76u);
  EXPECT_EQ(readCsv(d / "sensor_sample.csv").size(), 76u);
  const auto cmd = readCsv(d / "control_command.csv"), act = readCsv(d / "actuator_state.csv");
  ASSERT_EQ(cmd.size(), 1 + 50u) << "commands of ticks 0..49 only";
  ASSERT_EQ(act.size(), 76u) << "the gateway answers every tick";
  const auto c = rowsByTick(cmd), a = rowsByTick(act);
  EXPECT_EQ(c.rbegin()->first, 49);
  const size_t cf = column(cmd[0], "delta_f_rad"), af = column(act[0], "delta_f_rad"),
               ac = column(act[0], "delta_c_rad");
  for (long k = 0; k < 50; ++k) EXPECT_EQ(num(a.at(k)[af]), num(c.at(k)[cf])) << k;
  for (long k = 50; k < 52; ++k) EXPECT_EQ(num(a.at(k)[af]), num(c.at(49)[cf])) << k << ": last command held";
  for (long k = 52; k < 75; ++k) {
    EXPECT_EQ(num(a.at(k)[af]), 0.0875) << k << ": fail-safe trim";
    EXPECT_EQ(num(a.at(k)[ac]), -0.0275) << k;
  }
  const std::string events = readFile(d / "bench_event.csv");
  EXPECT_NE(events.find("signal=command_timeout subject=command"), std::string::npos) << events;
  // the supervisor's marks on the mpc's behalf: ticks 50..74, the count staying at 50
  const auto command_marks = marksOf(d, "command");
  EXPECT_EQ(command_marks.size(), 25u);
  for (const auto& [tick, published] : command_marks) {
    EXPECT_GE(tick, 50);
    EXPECT_EQ(published, 50) << tick;
  }

  const std::string e = faultEntry(summary, "kill-mpc");
  ASSERT_FALSE(e.empty()) << summary;
  EXPECT_EQ(jsonField(e, "kind"), "\"process.kill\"");
  EXPECT_NEAR(num(jsonField(e, "injected_at_s")), 0.4, 1e-9);
  ASSERT_NE(jsonField(e, "detected_at_s"), "null") << e;
  EXPECT_NEAR(num(jsonField(e, "detected_at_s")), 0.416, 1e-9) << e;
  EXPECT_NE(jsonField(e, "reacted").find("fail-safe trim"), std::string::npos) << e;
}

// The same kill twice: byte-identical data recordings.
TEST(LockstepProcessFaults, KilledMpcRunsAreByteIdentical) {
  const fs::path p = killMpcScenario("kill-mpc-twice");
  const fs::path a = freshDir("kill-a"), b = freshDir("kill-b");
  auto ra = runScenario(p, a, 164, setArgs({"duration_s=0.6"}));
  ASSERT_EQ(ra.code, 0) << ra.err;
  auto rb = runScenario(p, b, 165, setArgs({"duration_s=0.6"}));
  ASSERT_EQ(rb.code, 0) << rb.err;
  for (const char* f : {"plant_truth.csv", "sensor_sample.csv", "control_command.csv", "actuator_state.csv"}) {
    EXPECT_FALSE(readFile(a / f).empty()) << f;
    EXPECT_TRUE(readFile(a / f) == readFile(b / f)) << f << " differs between two lockstep runs";
  }
}

// process.kill of the mpc for 0.1 s in lockstep (duration_s: a restart). Killed before tick 25
// (0.2 s), the supervisor marks its topic for ticks 25..37 and the gateway holds, then goes to the
// fail-safe trim after two periods; at tick 38 (0.304 s, the first tick after the fault's end) a
// new mpc process joins (--resume 38:...): its first command is of tick 38 with seq 0 (a new
// writer), not_ready for d = 3 steps (a fresh controller: no history), then ok; the gateway leaves
// the fail-safe at once and applies each command at its tick again. Two runs are byte-identical.
TEST(LockstepProcessFaults, KilledMpcWithARestartJoinsAtItsTickAndTakesBack) {
  const fs::path p = scenarioWithFaults("kill-restart",
                                        "  - {id: kill-mpc, kind: process.kill, target: mpc, "
                                        "start_s: 0.2, duration_s: 0.1}\n"
                                        "bench:\n  failsafe: {mode: trim, timeout_periods: 2, "
                                        "trim_rad: [0.0875, -0.0275]}\n");
  const fs::path d = freshDir("kill-restart");
  auto r = runScenario(p, d, 169, setArgs({"duration_s=0.6"}));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(jsonField(readFile(d / "summary.json"), "ticks_done"), "75");
  EXPECT_TRUE(fs::exists(d / "logs" / "mpc.restart1.log"));
  const auto cmd = readCsv(d / "control_command.csv"), act = readCsv(d / "actuator_state.csv");
  const auto c = rowsByTick(cmd), a = rowsByTick(act);
  ASSERT_EQ(cmd.size(), 1 + 25u + 37u) << "commands of ticks 0..24 and 38..74";
  for (long k = 25; k < 38; ++k) EXPECT_EQ(c.count(k), 0u) << k;
  const size_t seq = column(cmd[0], "seq"), status = column(cmd[0], "status"), cf = column(cmd[0], "delta_f_rad");
  const size_t af = column(act[0], "delta_f_rad");
  EXPECT_EQ(num(c.at(38)[seq]), 0) << "the restarted process's writer";
  EXPECT_EQ(num(c.at(74)[seq]), 36);
  for (long k = 38; k < 41; ++k) EXPECT_EQ(num(c.at(k)[status]), 5) << k << ": not ready, no history yet";
  EXPECT_EQ(num(c.at(41)[status]), 0);
  for (long k = 25; k < 27; ++k) EXPECT_EQ(num(a.at(k)[af]), num(c.at(24)[cf])) << k << ": last command held";
  for (long k = 27; k < 38; ++k) EXPECT_EQ(num(a.at(k)[af]), 0.0875) << k << ": fail-safe trim";
  for (long k = 38; k < 75; ++k) EXPECT_EQ(num(a.at(k)[af]), num(c.at(k)[cf])) << k << ": commands applied again";
  const std::string events = readFile(d / "bench_event.csv");
  EXPECT_NE(events.find("0.216,27,"), std::string::npos) << events;  // command_timeout, two periods after the kill
  EXPECT_NE(events.find("failsafe_recovered"), std::string::npos) << events;
  // the supervisor marked the mpc's topic only while it was down, at the count it had reached
  const auto command_marks = marksOf(d, "command");
  EXPECT_EQ(command_marks.size(), 13u);
  for (const auto& [tick, published] : command_marks) {
    EXPECT_GE(tick, 25);
    EXPECT_LE(tick, 37);
    EXPECT_EQ(published, 25) << tick;
  }
  const std::string e = faultEntry(readFile(d / "summary.json"), "kill-mpc");
  ASSERT_FALSE(e.empty());
  EXPECT_NEAR(num(jsonField(e, "detected_at_s")), 0.216, 1e-9) << e;

  const fs::path d2 = freshDir("kill-restart-again");
  auto r2 = runScenario(p, d2, 204, setArgs({"duration_s=0.6"}));
  ASSERT_EQ(r2.code, 0) << r2.err;
  for (const char* f : {"plant_truth.csv", "sensor_sample.csv", "control_command.csv", "actuator_state.csv"})
    EXPECT_TRUE(readFile(d / f) == readFile(d2 / f)) << f << " differs between two lockstep runs";
}

// The sensor emulator and, in another run, the gateway killed for 0.1 s and restarted in lockstep:
// each new process joins at tick 38 with its writer's seq from 0 and its topic's marks continuing
// the count, the run completes, and its readers take its samples again from that tick (the mpc a
// fresh estimate, the plant the restarted gateway's actuator state, which is the command of the
// same tick with ideal actuators).
TEST(LockstepProcessFaults, RestartedSensorEmulatorOrGatewayIsReadAgainFromItsTick) {
  struct Case {
    std::string target, topic_file;
    int domain;
  };
  for (const Case& c :
       {Case{"sensor-emulator", "sensor_sample.csv", 205}, Case{"actuator-gateway", "actuator_state.csv", 206}}) {
    const fs::path p =
        scenarioWithFaults("restart-" + c.target, "  - {id: kill, kind: process.kill, target: " + c.target +
                                                      ", start_s: 0.2, duration_s: 0.1}\n");
    const fs::path d = freshDir("restart-" + c.target);
    auto r = runScenario(p, d, c.domain, setArgs({"duration_s=0.6"}));
    ASSERT_EQ(r.code, 0) << c.target << ": " << r.err;
    EXPECT_TRUE(fs::exists(d / "logs" / (c.target + ".restart1.log"))) << c.target;
    const auto rows = readCsv(d / c.topic_file);
    const auto byTick = rowsByTick(rows);
    ASSERT_EQ(rows.size(), 1 + 25u + 37u) << c.target << ": ticks 0..24 and 38..74";
    EXPECT_EQ(num(byTick.at(38)[column(rows[0], "seq")]), 0) << c.target;
    EXPECT_EQ(byTick.rbegin()->first, 74) << c.target;
    const auto cmd = readCsv(d / "control_command.csv");
    const auto cmds = rowsByTick(cmd);
    ASSERT_EQ(cmd.size(), 76u) << c.target << ": the mpc answers every tick";
    if (c.target == "sensor-emulator") {
      EXPECT_EQ(num(cmds.at(37)[column(cmd[0], "status")]), 4) << "stale estimate while the sensor was down";
      EXPECT_EQ(num(cmds.at(38)[column(cmd[0], "status")]), 0) << "a fresh sample again";
    } else {
      const size_t af = column(rows[0], "delta_f_rad"), cf = column(cmd[0], "delta_f_rad");
      for (long k = 38; k < 75; ++k) EXPECT_EQ(num(byTick.at(k)[af]), num(cmds.at(k)[cf])) << k;
    }
  }
}

// What lockstep cannot do yet is bad input (exit 2) naming file, key and the rule: killing the
// plant (it paces the clock), a pause.
TEST(LockstepProcessFaults, UnsupportedProcessFaultsAreRejectedNamingTheRule) {
  struct Case {
    std::string name, fault, key, rule;
  };
  const std::vector<Case> cases = {
      {"kill-plant", "{id: k, kind: process.kill, target: plant, start_s: 0.4}", "faults[0].target",
       "the plant paces the bench clock"},
      {"pause-mpc", "{id: k, kind: process.pause, target: mpc, start_s: 0.4, duration_s: 0.1}", "faults[0].kind",
       "skip the ticks it missed"},
  };
  for (const auto& c : cases) {
    const fs::path p = scenarioWithFaults(c.name, "  - " + c.fault + "\n");
    const fs::path d = freshDir(c.name);
    auto r = runScenario(p, d, 166);
    EXPECT_EQ(r.code, 2) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(p.filename().string()), std::string::npos) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.key), std::string::npos) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.rule), std::string::npos) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find("mode: realtime"), std::string::npos) << c.name << ": " << r.err;
  }
}

// process.kill of the sensor-emulator and, in another run, of the gateway in lockstep: the
// readers of their topics take "no sample this tick" from the supervisor's marks. The mpc holds
// its last estimate for hold_max_s (0.04 s) and then holds its command as stale (status 4,
// invalid input); the plant holds the last actuator state. Both runs reach the end.
TEST(LockstepProcessFaults, KilledSensorEmulatorOrGatewayLeavesItsReadersHolding) {
  {
    const fs::path p = scenarioWithFaults("kill-sensor",
                                          "  - {id: kill-sensor, kind: process.kill, "
                                          "target: sensor-emulator, start_s: 0.4}\n");
    const fs::path d = freshDir("kill-sensor");
    auto r = runScenario(p, d, 167, setArgs({"duration_s=0.6"}));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(readCsv(d / "sensor_sample.csv").size(), 1 + 50u);
    const auto cmd = readCsv(d / "control_command.csv");
    ASSERT_EQ(cmd.size(), 76u) << "the mpc answers every tick";
    const auto c = rowsByTick(cmd);
    const size_t status = column(cmd[0], "status"), df = column(cmd[0], "delta_f_rad");
    EXPECT_EQ(num(c.at(50)[status]), 0) << "the held estimate within hold_max_s";
    EXPECT_EQ(num(c.at(74)[status]), 4) << "stale: the command is held";
    EXPECT_EQ(num(c.at(74)[df]), num(c.at(73)[df]));
    const std::string e = faultEntry(readFile(d / "summary.json"), "kill-sensor");
    ASSERT_FALSE(e.empty());
    EXPECT_NE(jsonField(e, "detected_at_s"), "null") << e;
  }
  {
    const fs::path p = scenarioWithFaults("kill-gateway",
                                          "  - {id: kill-gw, kind: process.kill, "
                                          "target: actuator-gateway, start_s: 0.4}\n");
    const fs::path d = freshDir("kill-gateway");
    auto r = runScenario(p, d, 168, setArgs({"duration_s=0.6"}));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(readCsv(d / "actuator_state.csv").size(), 1 + 50u);
    EXPECT_EQ(readCsv(d / "plant_truth.csv").size(), 76u) << "the plant runs on with the last actuator state";
    EXPECT_EQ(readCsv(d / "control_command.csv").size(), 76u);
  }
}

// The barrier without a killed service: the tick completes on the others' acks; an early ack of
// the removed service is forgotten, a later one is a protocol error; an unknown name is rejected.
TEST(LockstepBarrier, RemovedServiceIsNoLongerAwaited) {
  scv::dds::TickBarrier b({"plant", "mpc", "gateway"});
  b.begin(0);
  b.ack("plant", 0);
  b.ack("mpc", 1);  // early ack of the next tick
  b.ack("gateway", 0);
  EXPECT_FALSE(b.complete());
  b.remove("mpc");
  EXPECT_TRUE(b.complete());
  b.begin(1);
  EXPECT_FALSE(b.complete()) << "mpc's early ack of tick 1 does not count any more";
  EXPECT_EQ(b.missing(), (std::vector<std::string>{"plant", "gateway"}));
  b.ack("plant", 1);
  b.ack("gateway", 1);
  EXPECT_TRUE(b.complete());
  b.begin(2);
  EXPECT_THROW(b.ack("mpc", 2), scv::dds::ProtocolError);
  EXPECT_THROW(b.remove("mpc"), scv::dds::ProtocolError);
  // a restarted mpc is added between ticks: the current tick stays complete, the next waits for it
  b.ack("plant", 2);
  b.ack("gateway", 2);
  b.add("mpc");
  EXPECT_TRUE(b.complete());
  EXPECT_THROW(b.add("mpc"), scv::dds::ProtocolError);
  b.begin(3);
  b.ack("plant", 3);
  b.ack("gateway", 3);
  EXPECT_FALSE(b.complete());
  EXPECT_EQ(b.missing(), (std::vector<std::string>{"mpc"}));
  b.ack("mpc", 3);
  EXPECT_TRUE(b.complete());
}
