#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include "scv/common/config.hpp"
#include "scv/faults/detectors.hpp"
#include "scv/hil/closed_loop_run.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/hil/verdict.hpp"

using scv::hil::InProcessLoop;
using scv::hil::loadScenario;
using scv::hil::TickRecord;

namespace {
std::string scenarioPath(const std::string& name) { return std::string(SCV_CONFIG_DIR) + "/scenarios/" + name; }

// Every deterministic number of a tick (solve_time_ms is wall time and left out).
std::vector<double> flatten(const TickRecord& r) {
  std::vector<double> v = {static_cast<double>(r.tick),
                           r.t,
                           r.planing_force_N,
                           double(r.contact),
                           double(r.control_step),
                           static_cast<double>(r.control_index),
                           r.command.u[0],
                           r.command.u[1],
                           static_cast<double>(r.command.status),
                           r.actuator.applied[0],
                           r.actuator.applied[1]};
  for (int i = 0; i < 4; ++i) {
    v.push_back(r.truth[i]);
    v.push_back(r.sensor.value[i]);
    v.push_back(r.sensor.valid[i]);
    v.push_back(r.reference[i]);
  }
  return v;
}
std::vector<std::vector<double>> record(const scv::hil::Scenario& s) {
  std::vector<std::vector<double>> rows;
  InProcessLoop loop(s);
  loop.run([&](const TickRecord& r) { rows.push_back(flatten(r)); });
  return rows;
}
bool bitEqual(const std::vector<std::vector<double>>& a, const std::vector<std::vector<double>>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < a[i].size(); ++j)
      if (!(a[i][j] == b[i][j] || (std::isnan(a[i][j]) && std::isnan(b[i][j])))) return false;
  return true;
}
}  // namespace

TEST(InProcessLoop, StepScenarioSettlesInTheTwoPercentBand) {
  const auto s = loadScenario(scenarioPath("step.yaml"));
  InProcessLoop loop(s);
  double last_z = 0;
  loop.run([&](const TickRecord& r) {
    ASSERT_TRUE(r.truth.allFinite()) << "t=" << r.t;
    ASSERT_TRUE(r.command.u.allFinite()) << "t=" << r.t;
    last_z = r.truth[0];
  });
  EXPECT_EQ(loop.ticksDone(), 125);
  const auto sum = loop.summary();
  EXPECT_EQ(sum.control_steps, 125);
  ASSERT_TRUE(sum.settling_time_s.has_value()) << "never settled; final z = " << last_z;
  EXPECT_LT(*sum.settling_time_s, 0.9);  // settled with margin before the end of the 1 s run
  EXPECT_NEAR(last_z, 1.0, 0.02);
  EXPECT_EQ(sum.status_counts.at("invalid_input"), 0);
  EXPECT_EQ(sum.status_counts.at("not_ready"), 3);  // the first d = 3 steps
}

TEST(InProcessLoop, TwoRunsAreIdentical) {
  // With sensor noise so that the seed matters.
  const auto s = loadScenario(scenarioPath("step.yaml"),
                              {"sensors.z.noise_std=0.002", "sensors.q.noise_std=0.01", "duration_s=0.4"});
  const auto a = record(s), b = record(s);
  ASSERT_EQ(a.size(), 50u);
  EXPECT_TRUE(bitEqual(a, b));
  const auto c =
      record(loadScenario(scenarioPath("step.yaml"),
                          {"sensors.z.noise_std=0.002", "sensors.q.noise_std=0.01", "duration_s=0.4", "seed=2"}));
  EXPECT_FALSE(bitEqual(a, c));  // and the seed is really used
}

TEST(InProcessLoop, OrderOfOperationsOfATick) {
  // The command of tick k is computed from the sample of truth(k) and applied (no lag) during
  // [t_k, t_k+1]; truth(0) is the initial state; the first command reaches the plant in tick 0.
  const auto s = loadScenario(scenarioPath("step.yaml"), {"duration_s=0.04"});
  std::vector<TickRecord> recs;
  InProcessLoop loop(s);
  loop.run([&](const TickRecord& r) { recs.push_back(r); });
  ASSERT_EQ(recs.size(), 5u);
  EXPECT_EQ(recs[0].truth, s.initial_state);
  for (const auto& r : recs) {
    EXPECT_EQ(r.t, 0.008 * r.tick);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(r.sensor.value[i], r.truth[i]);  // ideal sensors
    EXPECT_EQ(r.actuator.applied, r.command.u);                            // ideal actuators
    EXPECT_TRUE(r.control_step);
    EXPECT_EQ(r.control_index, r.tick);
  }
  EXPECT_NE(recs[1].truth, recs[0].truth);  // the step command moved the plant during tick 0
}

TEST(InProcessLoop, DecimationRunsTheControllerEveryNthTick) {
  const auto s = loadScenario(scenarioPath("step.yaml"), {"sensor_decimation=4", "duration_s=0.032"});
  std::vector<TickRecord> recs;
  InProcessLoop loop(s);
  loop.run([&](const TickRecord& r) { recs.push_back(r); });
  ASSERT_EQ(recs.size(), 16u);  // 0.032 s at 2 ms
  for (const auto& r : recs) {
    EXPECT_EQ(r.control_step, r.tick % 4 == 0);
    EXPECT_EQ(r.control_index, r.tick / 4);
    if (!r.control_step) {
      EXPECT_EQ(r.command.u, recs[r.tick - r.tick % 4].command.u);  // held
    }
  }
  EXPECT_EQ(loop.summary().control_steps, 4);
}

TEST(InProcessLoop, DeadDepthSensorHoldsTheCommand) {
  const auto s = loadScenario(scenarioPath("step.yaml"), {"sensors.z.enabled=false", "duration_s=0.04"});
  InProcessLoop loop(s);
  loop.run([&](const TickRecord& r) {
    EXPECT_EQ(r.command.status, scv::control::ControllerStatus::kInvalidInput);
    EXPECT_TRUE(r.command.u.allFinite());
  });
  EXPECT_EQ(loop.summary().status_counts.at("invalid_input"), 5);
}

// ---- the mpc's sample validator in the loop (the rule of services/mpc) ----

// A dropped channel: the controller gets the last accepted sample while it is at most hold_max_s
// (0.04 s by default) old; after that the estimate is stale, the controller does not step and the
// last command is held with status kInvalidInput; the next complete sample recovers. The rule is
// re-derived here from the recorded readings and checked against the loop, and the commands are
// checked against a second controller fed the estimates this test computes.
TEST(InProcessLoop, DroppedChannelIsHeldThenStaleAsInTheMpcService) {
  const auto s =
      loadScenario(scenarioPath("step.yaml"), {"sensors.theta.dropout_probability=0.6", "seed=5", "duration_s=0.6"});
  const double hold_max_s = scv::faults::SampleValidatorConfig{}.hold_max_s;
  ASSERT_EQ(scv::hil::sampleValidatorConfig(s).hold_max_s, hold_max_s);
  InProcessLoop loop(s);
  auto reference = scv::control::makeController(s.controllerName(), s.mpc, scv::hil::controllerContext(s),
                                                scv::hil::kVirtualTimeController);
  reference->reset();
  scv::control::ControlOutput expected;
  expected.u = scv::hil::controllerContext(s).model.u_trim;
  bool have_good = false;
  std::array<double, 4> last_good{};
  double last_good_t = 0.0;
  int held = 0, stale = 0, accepted = 0;
  loop.run([&](const TickRecord& r) {
    const auto& rd = r.sensor;
    const bool complete = rd.valid[0] && rd.valid[1] && rd.valid[2] && rd.valid[3];
    bool usable = true;
    if (complete) {
      ++accepted;
      have_good = true;
      last_good = rd.value;
      last_good_t = r.t;
      EXPECT_EQ(r.estimate.state, scv::faults::EstimateState::kValid) << "t = " << r.t;
      EXPECT_TRUE(r.estimate.accepted);
    } else if (have_good && r.t - last_good_t <= hold_max_s + 1e-9) {
      ++held;
      EXPECT_EQ(r.estimate.state, scv::faults::EstimateState::kHolding) << "t = " << r.t;
      EXPECT_EQ(r.estimate.reason, "invalid theta");
    } else {
      ++stale;
      usable = false;
      EXPECT_EQ(r.estimate.state, have_good ? scv::faults::EstimateState::kStale : scv::faults::EstimateState::kNoData)
          << "t = " << r.t;
    }
    if (usable) {
      for (int i = 0; i < 4; ++i) EXPECT_EQ(r.estimate.x[i], last_good[i]) << "channel " << i << ", t = " << r.t;
      scv::control::ControlInput in;
      in.step = r.control_index;
      in.t = r.t;
      in.x = scv::hil::Vec4(last_good[0], last_good[1], last_good[2], last_good[3]);
      in.x_ref = r.reference;
      expected = reference->step(in);
      EXPECT_NE(r.command.status, scv::control::ControllerStatus::kInvalidInput) << "t = " << r.t;
    } else {
      expected.status = scv::control::ControllerStatus::kInvalidInput;
      EXPECT_EQ(r.command.status, scv::control::ControllerStatus::kInvalidInput) << "t = " << r.t;
    }
    EXPECT_EQ(r.command.u[0], expected.u[0]) << "t = " << r.t;
    EXPECT_EQ(r.command.u[1], expected.u[1]) << "t = " << r.t;
    EXPECT_TRUE(r.command.u.allFinite());
  });
  // the seed gives all three cases (so each branch above was exercised)
  EXPECT_GT(accepted, 10);
  EXPECT_GT(held, 10);
  EXPECT_GT(stale, 0);
  EXPECT_EQ(loop.summary().status_counts.at("invalid_input"), stale);
}

// The validator's bounds come from the scenario's bench.validation, as for the mpc service: a
// depth bound below the step's 1 m rejects every sample beyond it (held, then stale).
TEST(InProcessLoop, BenchValidationBoundsApply) {
  const auto s = loadScenario(scenarioPath("step.yaml"), {"bench.validation.bounds.z=[-0.5, 0.5]", "duration_s=1.0"});
  EXPECT_EQ(scv::hil::sampleValidatorConfig(s).max[0], 0.5);
  InProcessLoop loop(s);
  int rejected = 0;
  loop.run([&](const TickRecord& r) {
    if (r.sensor.value[0] > 0.5) {
      ++rejected;
      EXPECT_FALSE(r.estimate.accepted) << "t = " << r.t;
      EXPECT_NE(r.estimate.reason.find("outside [-0.5, 0.5]"), std::string::npos) << r.estimate.reason;
    }
  });
  EXPECT_GT(rejected, 0);
}

TEST(InProcessLoop, BadBenchValidationIsAConfigErrorNamingTheKey) {
  for (const std::string& set :
       {std::string("bench.validation.hold_max_s=-1"), std::string("bench.validation.holdmax=1")}) {
    try {
      // loading reads bench.validation already (initial_state must be within its bounds)
      const auto s = loadScenario(scenarioPath("step.yaml"), {set});
      InProcessLoop loop(s);
      ADD_FAILURE() << set << " accepted";
    } catch (const scv::common::ConfigError& e) {
      const std::string key = set.substr(0, set.find('='));
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("step.yaml"), std::string::npos) << e.what();
    }
  }
}

// The wall-clock solve budget is the controller's to report, and virtual time switches it off: the
// in-process loop (and the lockstep mpc) build their controller with kVirtualTimeController; in
// real time the configured budget stays.
TEST(InProcessLoop, ControllersRunWithoutTheirWallClockBudgetInVirtualTime) {
  for (const std::string controller : {"lmi-fcv", "sfc"}) {
    const auto s = loadScenario(scenarioPath("step.yaml"),
                                {"mpc.controller=" + controller, "mpc.lmi.time_budget_ms=3.5", "duration_s=0.016"});
    InProcessLoop loop(s);
    EXPECT_EQ(loop.controller().wallClockBudgetMs(), 0.0) << controller;
    const auto real_time = scv::control::makeController(s.controllerName(), s.mpc, scv::hil::controllerContext(s),
                                                        {.virtual_time = false});
    EXPECT_EQ(real_time->wallClockBudgetMs(), 3.5) << controller;
  }
  const auto s = loadScenario(scenarioPath("step.yaml"), {"duration_s=0.016"});  // baseline: no budget at all
  EXPECT_EQ(
      scv::control::makeController(s.controllerName(), s.mpc, scv::hil::controllerContext(s))->wallClockBudgetMs(),
      0.0);
}

// The scenario's sensor faults act in the loop (SensorTick, as in the sensor-emulator service): a
// bias of 0.05 m on z offsets exactly the ticks of its window against the fault-free run (ideal
// sensors in step.yaml, so the offset is the whole difference), and the ledger has its life span.
TEST(InProcessLoop, ScenarioSensorFaultActsInItsWindowAndIsInTheLedger) {
  const std::string bias =
      "faults=[{id: b, kind: sensor.bias, target: z, start_s: 0.2, duration_s: 0.1, params: {offset: 0.05}}]";
  std::vector<TickRecord> clean, faulty;
  InProcessLoop a(loadScenario(scenarioPath("step.yaml"), {"duration_s=0.4"}));
  a.run([&](const TickRecord& r) { clean.push_back(r); });
  InProcessLoop b(loadScenario(scenarioPath("step.yaml"), {"duration_s=0.4", bias}));
  b.run([&](const TickRecord& r) { faulty.push_back(r); });
  ASSERT_EQ(clean.size(), faulty.size());
  int biased = 0;
  for (std::size_t k = 0; k < clean.size(); ++k) {
    const double t = clean[k].t;
    if (t < 0.2 - 1e-9) {  // before the fault the runs are the same numbers
      EXPECT_EQ(faulty[k].sensor.value[0], clean[k].sensor.value[0]) << "t = " << t;
      EXPECT_EQ(faulty[k].truth[0], clean[k].truth[0]) << "t = " << t;
    } else if (t < 0.3 - 1e-9) {  // in the window: the reading is the truth + 0.05 m
      EXPECT_DOUBLE_EQ(faulty[k].sensor.value[0], faulty[k].truth[0] + 0.05) << "t = " << t;
      ++biased;
    } else {  // after it, the reading is the truth again
      EXPECT_EQ(faulty[k].sensor.value[0], faulty[k].truth[0]) << "t = " << t;
    }
  }
  EXPECT_EQ(biased, 13);  // 0.2 <= t < 0.3 at 8 ms: ticks 25 .. 37
  const auto& entries = b.faultLedger().entries();
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].spec.id, "b");
  EXPECT_DOUBLE_EQ(entries[0].injected_at_s, 0.2);
  ASSERT_TRUE(entries[0].cleared_at_s.has_value());
  EXPECT_NEAR(*entries[0].cleared_at_s, 0.3, 0.008 + 1e-9);  // on the tick grid
}

// Faults on topics, processes or compute timing need the DDS bench: the loop refuses the scenario
// (exit 2 in scvbench closed-loop) naming the fault's key and line instead of running without them.
TEST(InProcessLoop, CommProcessAndComputeFaultsAreRefusedNamingTheKey) {
  for (const std::string kind : {"comm.drop", "process.kill", "compute.mpc_delay"}) {
    const std::string target = kind == "comm.drop" ? "command" : "mpc";
    const std::string params = kind == "compute.mpc_delay" ? ", params: {delay_s: 0.01}" : "";
    const auto s = loadScenario(scenarioPath("step.yaml"),
                                {"faults=[{kind: sensor.bias, target: z, params: {offset: 0.1}}, {kind: " + kind +
                                 ", target: " + target + params + "}]"});
    try {
      InProcessLoop loop(s);
      ADD_FAILURE() << kind << " accepted";
    } catch (const scv::common::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("faults[1].kind"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("needs the DDS bench"), std::string::npos) << e.what();
    }
  }
}

// The verdict rule (scv/hil/verdict.hpp) that both summaries apply.
TEST(RunVerdict, OkDegradedAndFailed) {
  scv::hil::RunOutcome o;
  o.completed = true;
  o.control_steps = o.ticks_done = 125;
  EXPECT_EQ(scv::hil::judgeRun(o).verdict, "ok");
  EXPECT_TRUE(scv::hil::judgeRun(o).reasons.empty());
  o.deadline_misses = 88;
  o.control_steps = 17;
  scv::faults::Detection d;
  d.t_s = 0.5;
  d.signal = scv::faults::DetectionSignal::kLivelinessLost;
  d.subject = "mpc";
  scv::faults::Detection timeout = d, again = d;
  timeout.t_s = 0.6;
  timeout.signal = scv::faults::DetectionSignal::kCommandTimeout;
  timeout.subject = "command";
  again.t_s = 0.7;
  o.unattributed = {d, timeout, again};
  const auto degraded = scv::hil::judgeRun(o);
  EXPECT_EQ(degraded.verdict, "degraded");
  ASSERT_EQ(degraded.reasons.size(), 3u);
  EXPECT_EQ(degraded.reasons[0], "88 deadline misses");
  EXPECT_EQ(degraded.reasons[1], "only 17 of 125 control steps computed");
  // every kind named, in the order first seen
  EXPECT_EQ(degraded.reasons[2],
            "3 detection(s) no injected fault explains: liveliness_lost on mpc at 0.5 s (and 1 more), "
            "command_timeout on command at 0.6 s");
  EXPECT_TRUE(degraded.failure.empty());
  o.max_deadline_misses = 88;  // at the budget: still degraded
  EXPECT_EQ(scv::hil::judgeRun(o).verdict, "degraded");
  o.max_deadline_misses = 10;
  const auto over = scv::hil::judgeRun(o);
  EXPECT_EQ(over.verdict, "failed");
  EXPECT_EQ(over.failure, "88 deadline misses exceed bench.max_deadline_misses = 10");
  o.completed = false;
  o.failure = "service mpc exited with code 1";
  EXPECT_EQ(scv::hil::judgeRun(o).failure, "service mpc exited with code 1");
}

// closed-loop's summary carries the verdict: ok for the step, degraded where the validator rejects
// samples that no fault explains (bounds tighter than the step's own depth).
TEST(RunVerdict, ClosedLoopSummaryCarriesIt) {
  const std::string dir = ::testing::TempDir() + "/verdict-ok";
  const auto ok = scv::hil::runClosedLoop(loadScenario(scenarioPath("step.yaml")), dir);
  ASSERT_TRUE(ok.completed);
  std::ifstream f(dir + "/summary.json");
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"verdict\": \"ok\""), std::string::npos);
  const std::string dir2 = ::testing::TempDir() + "/verdict-degraded";
  scv::hil::runClosedLoop(loadScenario(scenarioPath("step.yaml"), {"bench.validation.bounds.z=[-0.5,0.5]"}), dir2);
  std::ifstream g(dir2 + "/summary.json");
  const std::string text2((std::istreambuf_iterator<char>(g)), std::istreambuf_iterator<char>());
  EXPECT_NE(text2.find("\"verdict\": \"degraded\""), std::string::npos) << text2.substr(0, 600);
  EXPECT_NE(text2.find("no injected fault explains: sample_rejected on z at "), std::string::npos);
}

// summary.json's command and actuator fields agree with what the ticks recorded: max |u| and
// max |u(k) - u(k-1)| / T of the commands (from trim), and the control steps with an actuator clip
// (the old baseline law against the limits of hil-step.yaml clips often; decimation 2: a control
// step counts once whichever of its ticks clipped).
TEST(InProcessLoop, CommandAndActuatorClipMetricsAgreeWithTheTicks) {
  for (const char* decimation : {"sensor_decimation=1", "sensor_decimation=2"}) {
    const auto s =
        loadScenario(scenarioPath("hil-step.yaml"), {"mpc.baseline.saturation=off", "duration_s=0.4", decimation});
    scv::hil::InProcessLoop loop(s);
    std::array<double, 2> max_u{}, max_rate{};
    Eigen::Vector2d prev = scv::hil::controllerContext(s).model.u_trim;
    std::set<long> clipped;
    loop.run([&](const scv::hil::TickRecord& r) {
      if (r.actuator.travel_saturated[0] || r.actuator.travel_saturated[1] || r.actuator.rate_saturated[0] ||
          r.actuator.rate_saturated[1])
        clipped.insert(r.tick / s.sensor_decimation);
      if (!r.control_step) return;
      for (int c = 0; c < 2; ++c) {
        max_u[c] = std::max(max_u[c], std::abs(r.command.u[c]));
        max_rate[c] = std::max(max_rate[c], std::abs(r.command.u[c] - prev[c]) / s.control_period_s);
      }
      prev = r.command.u;
    });
    const auto sum = loop.summary();
    ASSERT_TRUE(sum.max_abs_delta_rad && sum.max_abs_delta_rate_rad_s);
    for (int c = 0; c < 2; ++c) {
      EXPECT_EQ((*sum.max_abs_delta_rad)[c], max_u[c]);
      EXPECT_EQ((*sum.max_abs_delta_rate_rad_s)[c], max_rate[c]);
    }
    EXPECT_GT(max_u[0], 0.5);  // past the travel: the actuator had to clip
    EXPECT_GT(static_cast<long>(clipped.size()), 5);
    EXPECT_EQ(sum.actuator_clipped_steps, static_cast<long>(clipped.size())) << decimation;
  }
  // the saturation-aware baseline never makes the actuator clip
  scv::hil::InProcessLoop aware(loadScenario(scenarioPath("hil-step.yaml")));
  aware.run();
  EXPECT_EQ(aware.summary().actuator_clipped_steps, 0);
  EXPECT_LE((*aware.summary().max_abs_delta_rate_rad_s)[0], 10.0 * (1 + 1e-9));
}
