// Integration tests of the DDS bench: `scvbench run` with the four service processes.
// Each test uses its own DDS domain (210..219) and its own run directory under the build tree.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "bench_test_support.hpp"
#include "scv/dds/domain_lease.hpp"

namespace fs = std::filesystem;
using namespace scv::test;

namespace {

const fs::path kScenarios = kScenarioDir;
const fs::path kOutRoot = testRunsRoot("dds");

fs::path freshDir(const std::string& name) { return scv::test::freshDir(kOutRoot, name); }

const char* kDeterministicFiles[] = {"plant_truth.csv",    "sensor_sample.csv", "control_command.csv",
                                     "actuator_state.csv", "bench_clock.csv",   "bench_event.csv"};

}  // namespace

TEST(BenchLockstep, StepSettlesWithinTwoPercentAndRepeatsByteForByte) {
  auto shm_before = devShm();
  fs::path a = freshDir("step-a"), b = freshDir("step-b");
  auto ra = scvbench({"run", (kScenarios / "step.yaml").string(), "--out", a.string(), "--domain", "210", "--quiet"},
                     kOutRoot / "step-a.err");
  ASSERT_EQ(ra.code, 0) << ra.err;
  auto rb = scvbench({"run", (kScenarios / "step.yaml").string(), "--out", b.string(), "--domain", "211", "--quiet"},
                     kOutRoot / "step-b.err");
  ASSERT_EQ(rb.code, 0) << rb.err;

  // 125 ticks of 8 ms, one row per tick on each data topic
  auto truth = readCsv(a / "plant_truth.csv");
  ASSERT_EQ(truth.size(), 126u);
  EXPECT_EQ(truth[0][0], "t_s");
  EXPECT_EQ(readCsv(a / "control_command.csv").size(), 126u);
  EXPECT_EQ(readCsv(a / "sensor_sample.csv").size(), 126u);
  EXPECT_EQ(readCsv(a / "actuator_state.csv").size(), 126u);

  // settles to 1 m: the summary says so, and the recording agrees (last 10 % of the run in the band)
  const std::string summary = readFile(a / "summary.json");
  const std::string settling = jsonField(summary, "settling_time_s");
  ASSERT_NE(settling, "null") << summary;
  const double ts = num(settling);
  EXPECT_GT(ts, 0.0);
  EXPECT_LT(ts, 1.0);
  const size_t zc = column(truth[0], "z_m"), tc = column(truth[0], "t_s");
  for (size_t i = 1; i < truth.size(); ++i)
    if (num(truth[i][tc]) >= ts) {
      EXPECT_NEAR(num(truth[i][zc]), 1.0, 0.02) << "t = " << truth[i][tc];
    }
  EXPECT_EQ(jsonField(summary, "control_steps"), "125");
  EXPECT_EQ(jsonField(summary, "completed"), "true");
  EXPECT_EQ(jsonField(summary, "deadline_misses"), "0");
  for (const char* k : {"overshoot_pct", "peak_planing_force_N", "wall_contacts", "rms_depth_error_m", "solve_time_ms"})
    EXPECT_NE(jsonField(summary, k), "<missing>") << k;
  EXPECT_NE(summary.find("\"config\""), std::string::npos);
  EXPECT_TRUE(fs::exists(a / "timing.csv"));

  for (const char* f : kDeterministicFiles) {
    EXPECT_FALSE(readFile(a / f).empty()) << f;
    EXPECT_TRUE(readFile(a / f) == readFile(b / f)) << f << " differs between two lockstep runs";
  }
  EXPECT_TRUE(processesOf(a).empty());
  EXPECT_TRUE(newFastDdsShm(shm_before).empty());
}

TEST(BenchRealtime, TwoSecondRunCompletesAndReportsDeadlineMisses) {
  fs::path d = freshDir("realtime");
  auto r = scvbench({"run", (kScenarios / "step.yaml").string(), "--out", d.string(), "--domain", "212", "--mode",
                     "realtime", "--set", "duration_s=2", "--quiet"},
                    kOutRoot / "realtime.err");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string summary = readFile(d / "summary.json");
  EXPECT_EQ(jsonField(summary, "mode"), "\"realtime\"");
  const std::string misses = jsonField(summary, "deadline_misses");
  ASSERT_NE(misses, "<missing>");
  EXPECT_GE(num(misses), 0.0);
  EXPECT_NE(summary.find("\"deadline_misses_by_service\""), std::string::npos);
  // 2 s at 125 Hz: 250 control periods; a loaded 2-core machine may lose a few to misses.
  const double steps = num(jsonField(summary, "control_steps"));
  EXPECT_GE(steps, 200.0);
  EXPECT_LE(steps, 250.0);
  auto truth = readCsv(d / "plant_truth.csv");
  EXPECT_GE(truth.size(), 200u);
  EXPECT_LE(truth.size(), 251u);
  EXPECT_TRUE(processesOf(d).empty());
  // ordinary scheduling unless bench.realtime_priority asks otherwise (next test)
  EXPECT_EQ(jsonField(summary, "realtime_priority"), "0");
  for (const char* s : {"plant", "sensor-emulator", "mpc", "actuator-gateway"})
    EXPECT_NE(readFile(d / "logs" / (std::string(s) + ".log")).find("scheduling SCHED_OTHER"), std::string::npos) << s;
}

// bench.realtime_priority: the supervisor switches to SCHED_FIFO before it starts anything, and
// every service process inherits it (each logs the policy it runs with). Needs a machine that
// allows SCHED_FIFO (root or CAP_SYS_NICE, as CI's): elsewhere the run fails with exit 1 and says
// why, and so does this test.
TEST(BenchRealtime, RealtimePriorityIsInheritedByEveryService) {
  fs::path d = freshDir("realtime-priority");
  auto r = scvbench({"run", (kScenarios / "step.yaml").string(), "--out", d.string(), "--domain", "217", "--mode",
                     "realtime", "--set", "duration_s=0.5", "--set", "bench.realtime_priority=10", "--quiet"},
                    kOutRoot / "realtime-priority.err");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(jsonField(readFile(d / "summary.json"), "realtime_priority"), "10");
  for (const char* s : {"plant", "sensor-emulator", "mpc", "actuator-gateway"}) {
    const std::string log = readFile(d / "logs" / (std::string(s) + ".log"));
    EXPECT_NE(log.find("scheduling SCHED_FIFO priority 10"), std::string::npos) << s << ": " << log;
    EXPECT_EQ(log.find("warning"), std::string::npos) << s << ": " << log;
  }
  EXPECT_TRUE(processesOf(d).empty());
}

TEST(BenchInput, BadScenarioFilesExitTwoNamingFileKeyAndLine) {
  fs::create_directories(kOutRoot);
  const fs::path bad = kOutRoot / "bad-key.yaml";
  {
    std::ofstream f(bad);
    f << "name: bad\nduration_s: 1.0\ndurration_s: 2.0\n";
  }
  auto r = scvbench({"run", bad.string(), "--out", (kOutRoot / "bad-key-out").string(), "--domain", "213"},
                    kOutRoot / "bad-key.err");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find(bad.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("durration_s"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(":3:"), std::string::npos) << r.err;

  const fs::path typed = kOutRoot / "bad-type.yaml";
  {
    std::ofstream f(typed);
    f << "name: bad\nreference:\n  type: step\n  amplitude_m: one\n";
  }
  r = scvbench({"run", typed.string(), "--domain", "213"}, kOutRoot / "bad-type.err");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("reference.amplitude_m"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(":4:"), std::string::npos) << r.err;

  r = scvbench({"run", (kScenarios / "step.yaml").string(), "--set", "bench.no_such_key=1", "--domain", "213"},
               kOutRoot / "bad-bench.err");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("bench.no_such_key"), std::string::npos) << r.err;

  for (const char* prio : {"99", "-1", "high"}) {
    r = scvbench({"run", (kScenarios / "step.yaml").string(), "--mode", "realtime", "--set",
                  std::string("bench.realtime_priority=") + prio, "--domain", "213"},
                 kOutRoot / "bad-priority.err");
    EXPECT_EQ(r.code, 2) << prio << ": " << r.err;
    EXPECT_NE(r.err.find("bench.realtime_priority"), std::string::npos) << r.err;
  }

  r = scvbench({"run", (kOutRoot / "does-not-exist.yaml").string()}, kOutRoot / "missing.err");
  EXPECT_EQ(r.code, 2) << r.err;
  r = scvbench({"run", (kScenarios / "step.yaml").string(), "--mode", "fast"}, kOutRoot / "bad-mode.err");
  EXPECT_EQ(r.code, 2) << r.err;
  r = scvbench({"run", (kScenarios / "step.yaml").string(), "--domain", "300"}, kOutRoot / "bad-domain.err");
  EXPECT_EQ(r.code, 2) << r.err;
}

TEST(BenchFailure, CrashingServiceExitsOneCleansUpAndKeepsRecording) {
  auto shm_before = devShm();
  fs::path d = freshDir("crash");
  auto r = scvbench({"run", (kScenarios / "step.yaml").string(), "--out", d.string(), "--domain", "214", "--set",
                     "bench.test_crash.service=mpc", "--set", "bench.test_crash.at_tick=40", "--quiet"},
                    kOutRoot / "crash.err");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("mpc"), std::string::npos) << r.err;
  const std::string summary = readFile(d / "summary.json");
  EXPECT_EQ(jsonField(summary, "completed"), "false");
  EXPECT_NE(jsonField(summary, "failure").find("mpc"), std::string::npos) << summary;
  // the ticks before the crash are on disk
  auto truth = readCsv(d / "plant_truth.csv");
  EXPECT_GE(truth.size(), 41u);
  EXPECT_LE(truth.size(), 42u);
  EXPECT_EQ(readCsv(d / "control_command.csv").size(), 41u);
  EXPECT_TRUE(processesOf(d).empty());
  EXPECT_TRUE(newFastDdsShm(shm_before).empty());
}

// A service killed from outside (kill -9) during a run, and Ctrl-C of the supervisor.

TEST(BenchFailure, ServiceKilledWithSigkillIsDetectedAndEverythingStops) {
  fs::path d = freshDir("kill9");
  // a long real-time run, so that there is time to kill a service in the middle of it
  pid_t sup = startScvbench({"run", (kScenarios / "step.yaml").string(), "--out", d.string(), "--domain", "215",
                             "--mode", "realtime", "--set", "duration_s=30"},
                            kOutRoot / "kill9.err");
  ASSERT_TRUE(waitRows(d / "plant_truth.csv", 20, std::chrono::seconds(30)));
  pid_t victim = pidOfService(d, "scv-sensor-emulator");
  ASSERT_GT(victim, 0);
  const auto t0 = std::chrono::steady_clock::now();
  kill(victim, SIGKILL);
  EXPECT_EQ(waitExit(sup), 1);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(10));
  const std::string err = readFile(kOutRoot / "kill9.err");
  EXPECT_NE(err.find("sensor-emulator"), std::string::npos) << err;
  EXPECT_TRUE(processesOf(d).empty());
  EXPECT_GT(readCsv(d / "plant_truth.csv").size(), 20u);
  EXPECT_EQ(jsonField(readFile(d / "summary.json"), "completed"), "false");
}

// kill -9 of the supervisor: its services die with it (PR_SET_PDEATHSIG) but not at once; they
// hold the domain's lock too, so no new run can take the domain while any of them still lives.
TEST(BenchFailure, DomainStaysLockedWhileAServiceOfAKilledSupervisorLives) {
  fs::path d = freshDir("kill9-supervisor");
  pid_t sup = startScvbench({"run", (kScenarios / "step.yaml").string(), "--out", d.string(), "--domain", "214",
                             "--mode", "realtime", "--set", "duration_s=30"},
                            kOutRoot / "kill9-supervisor.err");
  ASSERT_TRUE(waitRows(d / "plant_truth.csv", 20, std::chrono::seconds(30)));
  // every service holds the lock's descriptor (how quickly they die after the supervisor is up
  // to the kernel: on an idle machine often before the loop below looks)
  for (const char* service : {"scv-plant", "scv-sensor-emulator", "scv-mpc", "scv-actuator-gateway"}) {
    const pid_t pid = pidOfService(d, service);
    ASSERT_GT(pid, 0) << service;
    bool holds = false;
    for (const auto& fd : fs::directory_iterator("/proc/" + std::to_string(pid) + "/fd")) {
      std::error_code ec;
      holds = holds || fs::read_symlink(fd.path(), ec) == "/tmp/scvbench-domain-214.lock";
    }
    EXPECT_TRUE(holds) << service << " does not hold the domain lock";
  }
  kill(sup, SIGKILL);
  EXPECT_EQ(waitExit(sup), 128 + SIGKILL);
  bool taken = false;
  for (int i = 0; i < 1000 && !taken; ++i) {
    try {
      auto lease = scv::dds::DomainLease::acquire(214);
      taken = true;
      // the lock is free: then no process of the run may be left
      EXPECT_EQ(processesOf(d), std::vector<std::string>{}) << "domain 214 free while services of the run live";
    } catch (const scv::dds::DomainBusy&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  EXPECT_TRUE(taken) << "domain 214 still locked 5 s after the supervisor was killed";
}

TEST(BenchFailure, CtrlCStopsTheRunAndKeepsWhatWasRecorded) {
  fs::path d = freshDir("sigint");
  pid_t sup = startScvbench({"run", (kScenarios / "step.yaml").string(), "--out", d.string(), "--domain", "216",
                             "--mode", "realtime", "--set", "duration_s=30"},
                            kOutRoot / "sigint.err");
  ASSERT_TRUE(waitRows(d / "plant_truth.csv", 20, std::chrono::seconds(30)));
  kill(sup, SIGINT);
  EXPECT_EQ(waitExit(sup), 1);
  const std::string err = readFile(kOutRoot / "sigint.err");
  EXPECT_NE(err.find("interrupted"), std::string::npos) << err;
  EXPECT_TRUE(processesOf(d).empty());
  EXPECT_GT(readCsv(d / "plant_truth.csv").size(), 20u);
  EXPECT_TRUE(fs::exists(d / "summary.json"));
}

// ---- golden check: a lockstep DDS run reproduces scv::hil::InProcessLoop exactly ----
#include <yaml-cpp/yaml.h>
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"

namespace {
void expectSameNumber(const std::string& cell, double ref, const std::string& what) {
  if (std::isnan(ref)) {
    EXPECT_EQ(cell, "nan") << what;
    return;
  }
  EXPECT_EQ(num(cell), ref) << what << " (exact: the same operations in the same order)";
}

// Runs the scenario through the DDS lockstep bench and InProcessLoop, compares every recorded number;
// returns the in-process ticks (for checks of what the scenario exercised).
std::vector<scv::hil::TickRecord> goldenCompare(const std::vector<std::string>& sets, const std::string& name,
                                                int domain, const std::string& scenario_file = "step.yaml") {
  const fs::path scenario = kScenarios / scenario_file;
  fs::path d = freshDir(name);
  auto r = runScenario(scenario, d, domain, setArgs(sets));
  scv::hil::InProcessLoop loop(scv::hil::loadScenario(scenario.string(), sets));
  std::vector<scv::hil::TickRecord> ref;
  loop.run([&](const scv::hil::TickRecord& t) { ref.push_back(t); });
  EXPECT_EQ(r.code, 0) << r.err;
  if (r.code != 0 || ref.size() <= 10u) {
    ADD_FAILURE() << "no run to compare (" << ref.size() << " in-process ticks)";
    return ref;
  }

  auto truth = readCsv(d / "plant_truth.csv");
  auto sensor = readCsv(d / "sensor_sample.csv");
  auto command = readCsv(d / "control_command.csv");
  auto act = readCsv(d / "actuator_state.csv");
  EXPECT_EQ(truth.size(), ref.size() + 1);
  EXPECT_EQ(sensor.size(), ref.size() + 1);
  EXPECT_EQ(command.size(), ref.size() + 1);
  EXPECT_EQ(act.size(), ref.size() + 1);
  if (truth.size() != ref.size() + 1 || sensor.size() != ref.size() + 1 || command.size() != ref.size() + 1 ||
      act.size() != ref.size() + 1)
    return ref;
  const auto& th = truth[0];
  const auto& sh = sensor[0];
  const auto& ch = command[0];
  const auto& ah = act[0];
  const char* xs[4] = {"z_m", "w_mps", "theta_rad", "q_radps"};
  for (size_t k = 0; k < ref.size(); ++k) {
    const auto& rk = ref[k];
    const std::string at = " at tick " + std::to_string(k);
    const auto& tr = truth[k + 1];
    EXPECT_EQ(tr[column(th, "tick")], std::to_string(rk.tick)) << "lost or reordered truth sample" << at;
    EXPECT_EQ(tr[column(th, "seq")], std::to_string(k)) << at;
    expectSameNumber(tr[column(th, "t_s")], rk.t, "t" + at);
    for (int i = 0; i < 4; ++i)
      expectSameNumber(tr[column(th, xs[i])], rk.truth[i], std::string("truth ") + xs[i] + at);
    expectSameNumber(tr[column(th, "planing_force_N")], rk.planing_force_N, "planing force" + at);
    const auto& sr = sensor[k + 1];
    EXPECT_EQ(sr[column(sh, "tick")], std::to_string(rk.tick)) << "lost or reordered sensor sample" << at;
    for (int i = 0; i < 4; ++i) {
      expectSameNumber(sr[column(sh, xs[i])], rk.sensor.value[i], std::string("sensor ") + xs[i] + at);
      EXPECT_EQ(sr[column(sh, std::string(xs[i]).substr(0, std::string(xs[i]).find('_')) + "_valid")],
                rk.sensor.valid[i] ? "1" : "0")
          << at;
    }
    const auto& cr = command[k + 1];
    EXPECT_EQ(cr[column(ch, "tick")], std::to_string(rk.tick)) << "lost or reordered command" << at;
    EXPECT_EQ(cr[column(ch, "step")], std::to_string(rk.control_index)) << at;
    EXPECT_EQ(cr[column(ch, "computed")], rk.control_step ? "1" : "0") << at;
    expectSameNumber(cr[column(ch, "delta_f_rad")], rk.command.u[0], "command delta_f" + at);
    expectSameNumber(cr[column(ch, "delta_c_rad")], rk.command.u[1], "command delta_c" + at);
    expectSameNumber(cr[column(ch, "z_ref_m")], rk.reference[0], "z_ref" + at);
    EXPECT_EQ(cr[column(ch, "status")], std::to_string(static_cast<int>(rk.command.status))) << at;
    const auto& ar = act[k + 1];
    EXPECT_EQ(ar[column(ah, "tick")], std::to_string(rk.tick)) << "lost or reordered actuator state" << at;
    expectSameNumber(ar[column(ah, "delta_f_rad")], rk.actuator.applied[0], "applied delta_f" + at);
    expectSameNumber(ar[column(ah, "delta_c_rad")], rk.actuator.applied[1], "applied delta_c" + at);
    if (::testing::Test::HasFatalFailure() || ::testing::Test::HasNonfatalFailure()) break;  // first difference only
  }
  // and the same metrics
  const auto sum = loop.summary();
  const std::string summary = readFile(d / "summary.json");
  EXPECT_EQ(num(jsonField(summary, "control_steps")), static_cast<double>(sum.control_steps));
  if (sum.rms_depth_error_m) {
    EXPECT_EQ(num(jsonField(summary, "rms_depth_error_m")), *sum.rms_depth_error_m);
  }
  EXPECT_EQ(num(jsonField(summary, "peak_planing_force_N")), sum.peak_planing_force_N);
  // the commanded deflections' size and rate, and the actuator's clips (from ActuatorState's flags)
  const YAML::Node js = YAML::LoadFile((d / "summary.json").string());
  EXPECT_EQ(js["actuator_clipped_steps"].as<long>(), sum.actuator_clipped_steps);
  if (sum.max_abs_delta_rad && sum.max_abs_delta_rate_rad_s) {
    for (int c = 0; c < 2; ++c) {
      EXPECT_EQ(js["max_abs_delta_rad"][c].as<double>(), (*sum.max_abs_delta_rad)[c]) << c;
      EXPECT_EQ(js["max_abs_delta_rate_rad_s"][c].as<double>(), (*sum.max_abs_delta_rate_rad_s)[c]) << c;
    }
  }
  return ref;
}
}  // namespace

TEST(BenchGolden, LockstepStepEqualsInProcessLoop) { goldenCompare({}, "golden-step", 217); }

// The paper's controller through the four processes: lmi-fcv, N = 3,
// on the 1 m step, number for number equal to the in-process loop (so no sample was lost or
// reordered, and the wall-clock solve budget does not act in lockstep), and settled within 2 %.
TEST(BenchGolden, LmiFcvStepEqualsInProcessLoopAndSettles) {
  goldenCompare({"mpc.controller=lmi-fcv", "mpc.horizon=3"}, "golden-lmi", 219);
  const std::string summary = readFile(kOutRoot / "golden-lmi" / "summary.json");
  const std::string settling = jsonField(summary, "settling_time_s");
  ASSERT_NE(settling, "null") << summary;
  EXPECT_LT(num(settling), 1.0);
}

// Noise, quantisation, sensor dropout, actuator limits and lag, and two bench ticks per control
// step: every library path of the services, compared number for number. On a dropped channel both
// benches apply the mpc's sample validator (docs/hil.md): the last good estimate is held for at most
// bench.validation.hold_max_s, then the estimate is stale and the last command is held.
TEST(BenchGolden, LockstepWithNoiseDropoutLimitsAndDecimationEqualsInProcessLoop) {
  const auto ref = goldenCompare(
      {"sensors.z.noise_std=0.002", "sensors.w.bias=0.01", "sensors.theta.quantum=0.0005",
       "sensors.theta.dropout_probability=0.7", "actuator.fin.rate_limit=true", "actuator.fin.rate_max_rad_s=2.0",
       "actuator.cavitator.time_constant_s=0.01", "sensor_decimation=2", "seed=7"},
      "golden-noisy", 218);
  // the comparison covered held and stale estimates (the seed gives both)
  int held = 0, stale = 0;
  for (const auto& t : ref) {
    if (!t.control_step) continue;
    if (t.estimate.state == scv::faults::EstimateState::kHolding) ++held;
    if (t.estimate.state == scv::faults::EstimateState::kStale) ++stale;
  }
  EXPECT_GT(held, 5);
  EXPECT_GT(stale, 0);
}

// Sensor, actuator and plant faults act in the tick classes that both benches call, so a lockstep
// run with them is still the in-process loop number for number, and both fault ledgers (the
// supervisor's from the services' bench events, the loop's own) tell the same story.
TEST(BenchGolden, LockstepWithSensorActuatorAndPlantFaultsEqualsInProcessLoop) {
  const std::string faults =
      "faults=[{id: bias, kind: sensor.bias, target: z, start_s: 0.2, duration_s: 0.3, params: {offset: 0.05}},"
      " {id: nan, kind: sensor.nan, target: theta, start_s: 0.3, duration_s: 0.02},"
      " {id: stuck, kind: actuator.stuck, target: fin, start_s: 0.5, duration_s: 0.1},"
      " {id: tx, kind: actuator.can_tx_failure, target: can, start_s: 0.62, duration_s: 0.03},"
      " {id: pulse, kind: plant.force_pulse, target: plant, start_s: 0.7}]";
  goldenCompare({faults}, "golden-faults", 209);
  scv::hil::InProcessLoop loop(scv::hil::loadScenario((kScenarios / "step.yaml").string(), {faults}));
  loop.run();
  const YAML::Node dds = YAML::LoadFile((kOutRoot / "golden-faults" / "summary.json").string())["faults"];
  const auto& entries = loop.faultLedger().entries();
  ASSERT_EQ(dds.size(), entries.size());
  ASSERT_EQ(entries.size(), 5u);
  int detected = 0;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const auto& e = entries[i];
    const std::string at = " (fault " + e.spec.id + ")";
    EXPECT_EQ(dds[i]["id"].as<std::string>(), e.spec.id) << at;
    EXPECT_EQ(dds[i]["injected_at_s"].as<double>(), e.injected_at_s) << at;
    ASSERT_TRUE(e.cleared_at_s.has_value()) << at;
    EXPECT_EQ(dds[i]["cleared_at_s"].as<double>(), *e.cleared_at_s) << at;
    if (e.detected_at_s) {
      ++detected;
      EXPECT_EQ(dds[i]["detected_at_s"].as<double>(), *e.detected_at_s) << at;
    } else {
      EXPECT_TRUE(dds[i]["detected_at_s"].IsNull()) << at;
    }
  }
  EXPECT_GE(detected, 3);  // the nan, the stuck fin and the pulse at least (docs/faults.md)
}

// lmpc with the actuator limits on, through the four processes: number for number the in-process
// loop (its wall-clock budget is off in lockstep), and every applied deflection within travel.
TEST(BenchGolden, LmpcWithActuatorLimitsEqualsInProcessLoop) {
  const auto ref =
      goldenCompare({"mpc.controller=lmpc", "actuator.fin.travel_limit=true", "actuator.cavitator.travel_limit=true",
                     "actuator.fin.rate_limit=true", "actuator.cavitator.rate_limit=true"},
                    "golden-lmpc", 207);
  ASSERT_FALSE(ref.empty());
  for (const auto& t : ref) {
    EXPECT_FALSE(t.actuator.travel_saturated[0] || t.actuator.travel_saturated[1]) << "t = " << t.t;
    EXPECT_FALSE(t.actuator.rate_saturated[0] || t.actuator.rate_saturated[1]) << "t = " << t.t;
  }
}

// The controllers on real actuators (docs/constrained.md) through the four processes, on
// hil-step.yaml (travel, rate and the servo lag): the constrained lmi-fcv (rate form) and nmpc
// (Ipopt) are the in-process loop number for number, and the actuator never clips a command.
TEST(BenchGolden, ConstrainedControllersOnHilStepEqualInProcessLoop) {
  for (const auto& [controller, domain] : {std::pair<std::string, int>{"lmi-fcv", 171}, {"nmpc", 172}}) {
    const auto ref =
        goldenCompare({"mpc.controller=" + controller}, "golden-hil-" + controller, domain, "hil-step.yaml");
    ASSERT_FALSE(ref.empty()) << controller;
    for (const auto& t : ref) {
      EXPECT_FALSE(t.actuator.travel_saturated[0] || t.actuator.travel_saturated[1]) << controller << " t = " << t.t;
      EXPECT_FALSE(t.actuator.rate_saturated[0] || t.actuator.rate_saturated[1]) << controller << " t = " << t.t;
    }
  }
}
