#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "scv/hil/inprocess_loop.hpp"
#include "scv/supervisor/bench_map.hpp"
#include "scv/supervisor/live_bench.hpp"
#include "scv/supervisor/summary.hpp"

namespace sup = scv::supervisor;

TEST(BenchMap, EveryServiceReadsWhatAnotherPublishes) {
  std::set<std::string> published, read;
  for (const auto& w : sup::kWiring) {
    published.insert(w.publishes);
    read.insert(w.reads);
  }
  EXPECT_EQ(published, read);
  EXPECT_EQ(published, std::set<std::string>(sup::kDataTopics.begin(), sup::kDataTopics.end()));
  EXPECT_STREQ(sup::wiringOf("mpc").publishes, "command");
  EXPECT_STREQ(sup::wiringOf("mpc").reads, "sensor");
  EXPECT_TRUE(sup::wiringOf("mpc").every_control_period);
  EXPECT_THROW(sup::wiringOf("supervisor"), std::out_of_range);
}

TEST(LiveBench, FaultCommandSurvivesTheWire) {
  scv::faults::FaultCommand cmd;
  cmd.action = scv::faults::FaultCommand::Action::kInject;
  cmd.spec = {"live-1", "sensor.bias", "z", 0.25, 1.5, {{"offset", 0.1}}};
  const auto back = sup::fromIdl(sup::toIdl(cmd));
  EXPECT_EQ(back.action, cmd.action);
  EXPECT_EQ(back.spec.id, "live-1");
  EXPECT_EQ(back.spec.kind, "sensor.bias");
  EXPECT_EQ(back.spec.target, "z");
  EXPECT_EQ(back.spec.start_s, 0.25);
  EXPECT_EQ(back.spec.duration_s, 1.5);
  EXPECT_EQ(back.spec.params, cmd.spec.params);

  cmd.action = scv::faults::FaultCommand::Action::kClear;
  cmd.spec.duration_s.reset();  // until cleared
  const auto clear = sup::fromIdl(sup::toIdl(cmd));
  EXPECT_EQ(clear.action, cmd.action);
  EXPECT_FALSE(clear.spec.duration_s);
}

// A communication fault may duplicate samples (same seq) or deliver them out of order: the
// summary counts each once, in seq order.
TEST(Summary, DuplicatedAndReorderedSamplesCountOnce) {
  const auto scenario = scv::hil::loadScenario(std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml");
  std::vector<scv::dds::PlantTruth> truths;
  std::vector<scv::dds::ControlCommand> cmds;
  for (int k = 0; k < 20; ++k) {
    scv::dds::PlantTruth t;
    t.header().seq(k);
    t.header().tick(k);
    t.header().t_s(k * scenario.tickPeriod());
    t.z_m(0.01 * k);
    truths.push_back(t);
    scv::dds::ControlCommand c;
    c.header().seq(k);
    c.header().tick(k);
    c.header().t_s(k * scenario.tickPeriod());
    c.computed(k % 2 == 0);
    c.deadline_missed(k == 4);
    cmds.push_back(c);
  }
  using scv::dds::Mode;
  const auto clean = scv::hil::summaryToJson(sup::computeSummary(scenario, Mode::kLockstep, truths, cmds));
  auto faulty_truths = truths;
  auto faulty_cmds = cmds;
  faulty_truths.push_back(truths[3]);
  faulty_cmds.push_back(cmds[4]);
  std::swap(faulty_cmds[1], faulty_cmds[7]);
  const auto faulty =
      scv::hil::summaryToJson(sup::computeSummary(scenario, Mode::kLockstep, faulty_truths, faulty_cmds));
  EXPECT_EQ(faulty.dump(), clean.dump());
  EXPECT_EQ(sup::computeSummary(scenario, Mode::kLockstep, truths, cmds).control_steps, 10);
  EXPECT_EQ(sup::computeSummary(scenario, Mode::kLockstep, faulty_truths, faulty_cmds).deadline_misses, 1);
}

// The actuator states' saturation flags reach the summary: the control steps (tick / decimation)
// with a travel or rate clip on any channel, each counted once (a duplicated sample too); the
// commanded deflections give max |u| and the rate from the trim.
TEST(Summary, ActuatorClipsAndCommandRatesFromTheRecording) {
  const auto scenario =
      scv::hil::loadScenario(std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml", {"sensor_decimation=2"});
  const auto trim = scv::hil::controllerContext(scenario).model.u_trim;
  std::vector<scv::dds::PlantTruth> truths;
  std::vector<scv::dds::ControlCommand> cmds;
  std::vector<scv::dds::ActuatorState> acts;
  for (int k = 0; k < 12; ++k) {
    scv::dds::PlantTruth t;
    t.header().seq(k);
    t.header().tick(k);
    t.header().t_s(k * scenario.tickPeriod());
    truths.push_back(t);
    scv::dds::ControlCommand c;
    c.header().seq(k);
    c.header().tick(k);
    c.header().t_s(k * scenario.tickPeriod());
    c.computed(k % 2 == 0);
    c.delta_f_rad(trim[0] + 0.01 * (k / 2));  // +0.01 rad per control step
    c.delta_c_rad(k == 6 ? -0.7 : trim[1]);
    cmds.push_back(c);
    scv::dds::ActuatorState a;
    a.header().seq(k);
    a.header().tick(k);
    if (k == 3) a.rate_saturated()[0] = true;    // control step 1 (its second tick)
    if (k == 6) a.travel_saturated()[1] = true;  // control step 3
    if (k == 7) a.rate_saturated()[1] = true;    // control step 3 again
    acts.push_back(a);
  }
  acts.push_back(acts[3]);  // a duplicate
  const auto s = sup::computeSummary(scenario, scv::dds::Mode::kLockstep, truths, cmds, acts);
  EXPECT_EQ(s.actuator_clipped_steps, 2);
  ASSERT_TRUE(s.max_abs_delta_rad && s.max_abs_delta_rate_rad_s);
  EXPECT_DOUBLE_EQ((*s.max_abs_delta_rad)[1], 0.7);
  EXPECT_NEAR((*s.max_abs_delta_rad)[0], std::max(std::abs(trim[0]), std::abs(trim[0] + 0.05)), 1e-15);
  EXPECT_NEAR((*s.max_abs_delta_rate_rad_s)[0], 0.01 / scenario.control_period_s, 1e-9);
  EXPECT_NEAR((*s.max_abs_delta_rate_rad_s)[1], std::abs(-0.7 - trim[1]) / scenario.control_period_s, 1e-9);
  EXPECT_EQ(sup::computeSummary(scenario, scv::dds::Mode::kLockstep, truths, cmds).actuator_clipped_steps, 0);
}

// A detection no injected fault explains is kept, not dropped: summary.json's
// unattributed_detections. Here a stale-estimate detection with no fault at all, and a rejected
// sample on z while only a fin fault is active; the detection the fin fault explains is its.
TEST(Summary, DetectionsNoFaultExplainsAreKeptAsUnattributed) {
  scv::faults::FaultSpec fin;
  fin.id = "stuck";
  fin.kind = "actuator.stuck";
  fin.target = "fin";
  fin.start_s = 0.5;
  scv::faults::FaultEvent injected;
  injected.spec = fin;
  injected.origin = "scenario";
  injected.t_s = 0.5;
  auto detection = [](double t, scv::faults::DetectionSignal s, const std::string& subject) {
    scv::faults::Detection d;
    d.t_s = t;
    d.signal = s;
    d.subject = subject;
    d.reaction = "test";
    return scv::dds::makeBenchEvent(1, scv::faults::Detection::kBenchKind, d.benchText(), t, 0);
  };
  std::vector<scv::dds::BenchEvent> events = {
      detection(0.2, scv::faults::DetectionSignal::kSampleStale, "z"),
      scv::dds::makeBenchEvent(1, injected.benchKind(), injected.benchText(), 0.5, 0),
      detection(0.6, scv::faults::DetectionSignal::kSampleRejected, "z"),
      detection(0.6, scv::faults::DetectionSignal::kActuatorTracking, "fin")};
  const scv::faults::FaultLedger ledger = sup::faultLedgerOf(events);
  ASSERT_EQ(ledger.unattributed().size(), 2u);
  EXPECT_EQ(ledger.unattributed()[0].t_s, 0.2);
  EXPECT_EQ(ledger.unattributed()[1].signal, scv::faults::DetectionSignal::kSampleRejected);
  ASSERT_EQ(ledger.entries().size(), 1u);
  EXPECT_EQ(ledger.entries()[0].detected_at_s, 0.6);
  const std::string json = ledger.unattributedJson().dump();
  EXPECT_NE(json.find("\"signal\": \"sample_stale\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"subject\": \"z\""), std::string::npos) << json;
}
