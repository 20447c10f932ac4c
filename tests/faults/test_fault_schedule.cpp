#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <set>

#include "scv/common/config.hpp"
#include "scv/faults/fault_schedule.hpp"

using namespace scv::faults;

namespace {
FaultSpec spec(const std::string& id, const std::string& kind, const std::string& target, double start,
               std::optional<double> dur = std::nullopt, std::map<std::string, double> p = {}) {
  FaultSpec s;
  s.id = id;
  s.kind = kind;
  s.target = target;
  s.start_s = start;
  s.duration_s = dur;
  s.params = std::move(p);
  return s;
}
std::vector<std::string> ids(const std::vector<const ScheduledFault*>& v) {
  std::vector<std::string> r;
  for (auto* f : v) r.push_back(f->spec.id);
  return r;
}
scv::common::ConfigError parseError(const std::string& yaml) {
  try {
    parseFaults(YAML::Load(yaml)["faults"], "scn.yaml");
  } catch (const scv::common::ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for:\n" << yaml;
  return scv::common::ConfigError("", "", 0, "");
}
}  // namespace

TEST(FaultSchedule, ActiveOnHalfOpenIntervalFromStartForDuration) {
  FaultSchedule s({spec("a", "sensor.bias", "z", 1.0, 0.5), spec("b", "sensor.nan", "w", 1.2)});
  EXPECT_TRUE(s.activeAt(0.999).empty());
  EXPECT_EQ(ids(s.activeAt(1.0)), (std::vector<std::string>{"a"}));
  EXPECT_EQ(ids(s.activeAt(1.3)), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(ids(s.activeAt(1.5)), (std::vector<std::string>{"b"}));  // a ends at 1.5 (exclusive)
  EXPECT_EQ(ids(s.activeAt(1e6)), (std::vector<std::string>{"b"}));  // no duration: until cleared
}

TEST(FaultSchedule, AdvanceEmitsEachTransitionOnceStampedWithTheTickThatAppliedIt) {
  FaultSchedule s({spec("a", "sensor.bias", "z", 0.010, 0.020)});
  EXPECT_TRUE(s.advance(0.008).empty());
  auto e = s.advance(0.016);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].type, FaultEvent::Type::kInjected);
  EXPECT_DOUBLE_EQ(e[0].t_s, 0.016);
  EXPECT_EQ(e[0].origin, "scenario");
  EXPECT_TRUE(s.advance(0.024).empty());
  e = s.advance(0.032);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].type, FaultEvent::Type::kCleared);
  EXPECT_EQ(e[0].reason, "duration elapsed");
  EXPECT_DOUBLE_EQ(e[0].t_s, 0.032);
  EXPECT_TRUE(s.advance(1.0).empty());
}

TEST(FaultSchedule, FaultShorterThanATickYieldsBothEventsInOrder) {
  FaultSchedule s({spec("b", "sensor.bias", "z", 0.011, 0.001), spec("a", "sensor.nan", "z", 0.009, 0.001)});
  const auto e = s.advance(0.016);
  ASSERT_EQ(e.size(), 4u);
  EXPECT_EQ(e[0].spec.id, "a");
  EXPECT_EQ(e[0].type, FaultEvent::Type::kInjected);
  EXPECT_EQ(e[1].spec.id, "a");
  EXPECT_EQ(e[1].type, FaultEvent::Type::kCleared);
  EXPECT_EQ(e[2].spec.id, "b");
  EXPECT_EQ(e[3].spec.id, "b");
}

TEST(FaultSchedule, LiveFaultStartsWhenReceivedAndLastsItsDuration) {
  FaultSchedule s;
  FaultSpec live = spec("live-1", "sensor.bias", "z", 0.0, 0.1);
  ASSERT_TRUE(s.inject(live, 2.5));
  EXPECT_DOUBLE_EQ(s.faults()[0].spec.start_s, 2.5);
  EXPECT_EQ(s.faults()[0].origin, "live");
  EXPECT_TRUE(s.activeAt(2.55).size() == 1);
  EXPECT_TRUE(s.activeAt(2.6).empty());
  // a start_s later than the receipt time is honoured
  ASSERT_TRUE(s.inject(spec("live-2", "sensor.bias", "q", 4.0), 3.0));
  EXPECT_DOUBLE_EQ(s.faults()[1].spec.start_s, 4.0);
  // ids are unique
  EXPECT_THROW(s.inject(spec("live-1", "sensor.nan", "z", 0.0), 5.0), FaultError);
}

TEST(FaultSchedule, ClearEndsActiveFaultsAndDropsPendingOnes) {
  FaultSchedule s(
      {spec("a", "sensor.bias", "z", 1.0), spec("b", "sensor.bias", "w", 5.0), spec("c", "sensor.bias", "q", 1.0)});
  s.advance(2.0);
  EXPECT_EQ(s.clear("a", 2.0), 1);
  EXPECT_EQ(ids(s.activeAt(2.0)), (std::vector<std::string>{"c"}));
  auto e = s.advance(2.0);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].reason, "cleared by command");
  EXPECT_EQ(s.clear("nope", 2.0), 0);
  EXPECT_EQ(s.clear("", 3.0), 2);  // c ends, b (not started) is removed
  EXPECT_FALSE(s.contains("b"));
  e = s.advance(6.0);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].spec.id, "c");
  EXPECT_DOUBLE_EQ(e[0].t_s, 6.0);
}

TEST(FaultSchedule, FilterKeepsOnlyTheOwnersFaultsAndHandleReportsIt) {
  const std::vector<FaultSpec> all{spec("s", "sensor.bias", "z", 0.0), spec("c", "comm.delay", "command", 0.0),
                                   spec("k", "process.kill", "mpc", 1.0, 0.5)};
  FaultSchedule mpc(all, ownedBy(FaultOwner::kMpc));
  ASSERT_EQ(mpc.faults().size(), 1u);
  EXPECT_EQ(mpc.faults()[0].spec.id, "c");
  FaultCommand cmd;
  cmd.spec = spec("x", "sensor.nan", "z", 0.0);
  EXPECT_EQ(mpc.handle(cmd, 1.0).status, CommandResult::Status::kNotMine);
  cmd.spec = spec("y", "compute.mpc_delay", "mpc", 0.0);
  EXPECT_EQ(mpc.handle(cmd, 1.0).status, CommandResult::Status::kAccepted);
  cmd.spec = spec("z", "compute.mpc_delay", "mpc", 0.0, std::nullopt, {{"delay_s", 9.0}});
  const auto r = mpc.handle(cmd, 1.0);
  EXPECT_EQ(r.status, CommandResult::Status::kRejected);
  EXPECT_NE(r.message.find("outside [0, 1]"), std::string::npos) << r.message;
  FaultCommand clear;
  clear.action = FaultCommand::Action::kClear;
  clear.spec.id = "y";
  EXPECT_EQ(mpc.handle(clear, 2.0).status, CommandResult::Status::kAccepted);
  EXPECT_THROW(FaultSchedule({spec("a", "sensor.bias", "z", 0), spec("a", "sensor.nan", "z", 0)}), FaultError);
}

TEST(FaultEventText, RoundTripsThroughBenchEventText) {
  FaultSchedule s({spec("f1", "sensor.spikes", "theta", 0.1, 0.3, {{"amplitude", 0.123456789012345}})});
  auto e = s.advance(0.5);
  ASSERT_EQ(e.size(), 2u);
  for (const auto& ev : e) {
    const auto back = FaultEvent::fromBenchEvent(ev.benchKind(), ev.benchText(), ev.t_s);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->type, ev.type);
    EXPECT_EQ(back->spec.id, "f1");
    EXPECT_EQ(back->spec.kind, "sensor.spikes");
    EXPECT_EQ(back->spec.target, "theta");
    EXPECT_EQ(back->spec.params, ev.spec.params);  // exact: %.17g
    EXPECT_EQ(back->spec.duration_s, ev.spec.duration_s);
    EXPECT_EQ(back->origin, "scenario");
    EXPECT_EQ(back->reason, ev.reason);
  }
  EXPECT_LE(e[1].benchText().size(), 256u);  // fits BenchEvent.text
  EXPECT_FALSE(FaultEvent::fromBenchEvent("run_started", "x", 0.0));
  EXPECT_THROW(FaultEvent::fromBenchEvent("fault_injected", "id=f1 kind=x", 0.0), FaultError);
  EXPECT_THROW(FaultEvent::fromBenchEvent("fault_injected", "id=f1 kind=x target=z start=abc", 0.0), FaultError);
}

TEST(FaultCommandParams, KeyValuesRoundTripExactlyAndRejectNonNumbers) {
  const std::map<std::string, double> p{{"a", 0.1}, {"b", -1e-300}, {"c", 1.0 / 3.0}};
  std::vector<std::pair<std::string, std::string>> kv = paramsToKeyValues(p);
  EXPECT_EQ(paramsFromKeyValues(kv), p);
  kv.push_back({"d", "0.1x"});
  try {
    paramsFromKeyValues(kv);
    FAIL();
  } catch (const FaultError& e) {
    EXPECT_EQ(e.field, "params.d");
  }
  EXPECT_FALSE(durationFromIdl(0.0));
  EXPECT_EQ(durationFromIdl(2.0), 2.0);
}

TEST(FaultYaml, ParsesAListWithDefaultsAndIds) {
  const auto faults = parseFaults(YAML::Load(R"(
faults:
  - {kind: sensor.bias, target: z, start_s: 0.5, duration_s: 1.0, params: {offset: 0.2}}
  - kind: stuck
    target: fin
    start_s: 1
  - {id: kill-mpc, kind: process.kill, target: mpc, start_s: 2, duration_s: 0.5}
)")["faults"],
                                  "scn.yaml");
  ASSERT_EQ(faults.size(), 3u);
  EXPECT_EQ(faults[0].id, "f1");
  EXPECT_DOUBLE_EQ(faults[0].params.at("offset"), 0.2);
  EXPECT_EQ(faults[1].id, "f2");
  EXPECT_EQ(faults[1].kind, "actuator.stuck");
  EXPECT_FALSE(faults[1].duration_s);
  EXPECT_EQ(faults[2].id, "kill-mpc");
  EXPECT_DOUBLE_EQ(faults[2].params.at("signal"), 9.0);
  EXPECT_TRUE(parseFaults(YAML::Load("a: 1")["faults"], "scn.yaml").empty());
}

TEST(FaultYaml, ErrorsNameFileKeyAndLineAndListValidNames) {
  auto e = parseError("faults:\n  - {kind: sensor.bias, target: z}\n  - {kind: sensor.wobble, target: z}\n");
  EXPECT_EQ(e.file, "scn.yaml");
  EXPECT_EQ(e.key, "faults[1].kind");
  EXPECT_EQ(e.line, 3);
  EXPECT_NE(e.reason.find("valid kinds: sensor.bias, sensor.drift"), std::string::npos) << e.what();

  e = parseError("faults:\n  - kind: sensor.bias\n    target: depth\n");
  EXPECT_EQ(e.key, "faults[0].target");
  EXPECT_EQ(e.line, 3);
  EXPECT_NE(e.reason.find("valid targets: z, w, theta, q"), std::string::npos) << e.what();

  e = parseError("faults:\n  - kind: comm.drop\n    target: sensor\n    params:\n      prob: 0.5\n");
  EXPECT_EQ(e.key, "faults[0].params.prob");
  EXPECT_EQ(e.line, 5);
  EXPECT_NE(e.reason.find("valid parameters: probability"), std::string::npos) << e.what();

  e = parseError("faults:\n  - kind: comm.drop\n    target: sensor\n    params: {probability: lots}\n");
  EXPECT_EQ(e.key, "faults[0].params.probability");
  EXPECT_NE(e.reason.find("number"), std::string::npos);

  e = parseError("faults:\n  - {kind: comm.drop, target: sensor, start: 1}\n");  // typo: start
  EXPECT_EQ(e.key, "faults[0].start");

  e = parseError("faults:\n  - {kind: comm.drop, target: sensor, duration_s: -1}\n");
  EXPECT_EQ(e.key, "faults[0].duration_s");

  e = parseError(
      "faults:\n  - {id: a, kind: comm.drop, target: sensor}\n  - {id: a, kind: comm.drop, target: truth}\n");
  EXPECT_EQ(e.key, "faults[1].id");
  EXPECT_NE(e.reason.find("duplicate"), std::string::npos);

  e = parseError("faults: {kind: comm.drop}\n");
  EXPECT_EQ(e.key, "faults");

  e = parseError("faults:\n  - {target: z}\n");
  EXPECT_EQ(e.key, "faults[0].kind");
}

TEST(FaultYaml, DemoScenarioFaultsValidateAndCoverTheRequiredClasses) {
  const auto faults = loadScenarioFaults(std::string(SCV_CONFIG_DIR) + "/scenarios/faults-demo.yaml");
  std::set<FaultClass> classes;
  bool comm_delay = false, kill_mpc = false;
  for (const auto& f : faults) {
    classes.insert(classOf(f));
    comm_delay |= f.kind == "comm.delay";
    kill_mpc |= f.kind == "process.kill" && f.target == "mpc";
  }
  EXPECT_TRUE(classes.count(FaultClass::kSensor));
  EXPECT_TRUE(classes.count(FaultClass::kActuator));
  EXPECT_TRUE(comm_delay);
  EXPECT_TRUE(kill_mpc);
  EXPECT_NO_THROW(FaultSchedule{faults});  // unique ids
}
