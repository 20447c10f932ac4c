#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "scv/faults/fault_spec.hpp"

using namespace scv::faults;

namespace {
FaultSpec spec(const std::string& kind, const std::string& target, std::map<std::string, double> p = {}) {
  FaultSpec s;
  s.id = "f1";
  s.kind = kind;
  s.target = target;
  s.start_s = 1.0;
  s.params = std::move(p);
  return s;
}
std::string errorOf(const FaultSpec& s, std::string* field = nullptr) {
  try {
    normalizeFault(s);
  } catch (const FaultError& e) {
    if (field) *field = e.field;
    return e.what();
  }
  return "";
}
}  // namespace

TEST(FaultRegistry, HasEveryKindOfTheIssueWithTargetsAndDocumentation) {
  const std::vector<std::string> expected{
      "sensor.bias",       "sensor.drift",        "sensor.noise_scale", "sensor.stuck",
      "sensor.dropout",    "sensor.spikes",       "sensor.nan",         "sensor.latency",
      "comm.drop",         "comm.delay",          "comm.duplicate",     "comm.reorder",
      "actuator.stuck",    "actuator.rate_limit", "actuator.travel",    "actuator.can_tx_failure",
      "plant.radius_step", "plant.radius_ramp",   "plant.speed",        "plant.force_pulse",
      "process.kill",      "process.pause",       "compute.mpc_delay"};
  EXPECT_EQ(kindNames(), expected);
  for (const auto& k : faultKinds()) {
    EXPECT_FALSE(k.targets.empty()) << k.name;
    EXPECT_FALSE(k.description.empty()) << k.name;
    EXPECT_FALSE(k.detection.empty()) << k.name;
    EXPECT_FALSE(k.detected_by.empty()) << k.name;
    for (const auto& p : k.params) {
      EXPECT_LE(p.min, p.max) << k.name << "." << p.name;
      if (p.default_value) {
        EXPECT_GE(*p.default_value, p.min) << k.name << "." << p.name;
        EXPECT_LE(*p.default_value, p.max) << k.name << "." << p.name;
      }
      EXPECT_FALSE(p.unit.empty()) << k.name << "." << p.name;
    }
  }
  EXPECT_EQ(findKind("sensor.bias")->targets, (std::vector<std::string>{"z", "w", "theta", "q"}));
  EXPECT_EQ(findKind("comm.delay")->targets, (std::vector<std::string>{"truth", "sensor", "command", "actuator"}));
  EXPECT_EQ(findKind("actuator.can_tx_failure")->targets, (std::vector<std::string>{"can"}));
  EXPECT_EQ(findKind("process.kill")->targets,
            (std::vector<std::string>{"plant", "sensor-emulator", "mpc", "actuator-gateway"}));
}

TEST(FaultValidation, UnknownKindListsEveryValidKind) {
  std::string field;
  const std::string msg = errorOf(spec("sensor.bogus", "z"), &field);
  EXPECT_EQ(field, "kind");
  EXPECT_NE(msg.find("unknown fault kind 'sensor.bogus'"), std::string::npos) << msg;
  for (const auto& k : kindNames()) EXPECT_NE(msg.find(k), std::string::npos) << k << " missing in: " << msg;
}

TEST(FaultValidation, UnknownTargetListsTheKindsTargets) {
  std::string field;
  const std::string msg = errorOf(spec("sensor.bias", "depth"), &field);
  EXPECT_EQ(field, "target");
  EXPECT_NE(msg.find("invalid target 'depth' for fault kind sensor.bias; valid targets: z, w, theta, q"),
            std::string::npos)
      << msg;
  EXPECT_NE(errorOf(spec("comm.drop", "z")).find("valid targets: truth, sensor, command, actuator"), std::string::npos);
}

TEST(FaultValidation, UnknownParameterListsTheValidOnes) {
  std::string field;
  const std::string msg = errorOf(spec("sensor.spikes", "q", {{"amp", 1.0}}), &field);
  EXPECT_EQ(field, "params.amp");
  EXPECT_NE(msg.find("unknown parameter 'amp' for fault kind sensor.spikes; valid parameters: probability, amplitude"),
            std::string::npos)
      << msg;
  EXPECT_NE(errorOf(spec("process.pause", "mpc", {{"x", 1.0}})).find("takes no parameters"), std::string::npos);
}

TEST(FaultValidation, ParameterOutOfRangeOrNotAllowedIsRejected) {
  std::string field;
  EXPECT_NE(errorOf(spec("comm.drop", "sensor", {{"probability", 1.5}}), &field).find("outside [0, 1]"),
            std::string::npos);
  EXPECT_EQ(field, "params.probability");
  EXPECT_NE(errorOf(spec("sensor.bias", "z", {{"offset", std::nan("")}})).find("outside"), std::string::npos);
  EXPECT_NE(errorOf(spec("process.kill", "mpc", {{"signal", 11}})).find("allowed values: 9, 15"), std::string::npos);
  EXPECT_EQ(errorOf(spec("process.kill", "mpc", {{"signal", 15}})), "");
}

TEST(FaultValidation, StartAndDurationAndIdAreChecked) {
  FaultSpec s = spec("sensor.nan", "z");
  s.start_s = -1.0;
  std::string field;
  errorOf(s, &field);
  EXPECT_EQ(field, "start_s");
  s.start_s = 0.0;
  s.duration_s = 0.0;
  errorOf(s, &field);
  EXPECT_EQ(field, "duration_s");
  s.duration_s.reset();
  s.id = "a b";
  errorOf(s, &field);
  EXPECT_EQ(field, "id");
}

TEST(FaultValidation, DefaultsAreFilledAndOptionalParametersStayAbsent) {
  const FaultSpec n = normalizeFault(spec("sensor.spikes", "w", {{"amplitude", 3.0}}));
  EXPECT_DOUBLE_EQ(n.params.at("probability"), 0.05);
  EXPECT_DOUBLE_EQ(n.params.at("amplitude"), 3.0);
  const FaultSpec stuck = normalizeFault(spec("sensor.stuck", "z"));
  EXPECT_EQ(stuck.params.count("value"), 0u);  // absent = hold the last reading
  const FaultSpec pulse = normalizeFault(spec("plant.force_pulse", "plant"));
  ASSERT_TRUE(pulse.duration_s);
  EXPECT_DOUBLE_EQ(*pulse.duration_s, 0.05);  // a pulse has a default length
  EXPECT_FALSE(normalizeFault(spec("sensor.bias", "z")).duration_s);
}

TEST(FaultValidation, ShortKindNamesResolveByTarget) {
  EXPECT_EQ(normalizeFault(spec("stuck", "fin")).kind, "actuator.stuck");
  EXPECT_EQ(normalizeFault(spec("stuck", "theta")).kind, "sensor.stuck");
  EXPECT_EQ(normalizeFault(spec("bias", "z")).kind, "sensor.bias");
  EXPECT_EQ(normalizeFault(spec("kill", "mpc")).kind, "process.kill");
  std::string field;
  const std::string msg = errorOf(spec("stuck", "command"), &field);
  EXPECT_EQ(field, "target");
  EXPECT_NE(msg.find("invalid target 'command' for fault kind 'stuck'; valid targets: sensor.stuck: z, w, theta, q; "
                     "actuator.stuck: fin, cavitator"),
            std::string::npos)
      << msg;
}

TEST(FaultOwners, EachFaultIsAppliedByExactlyTheRightService) {
  EXPECT_EQ(ownerOf(normalizeFault(spec("sensor.bias", "z"))), FaultOwner::kSensorEmulator);
  EXPECT_EQ(ownerOf(normalizeFault(spec("comm.delay", "truth"))), FaultOwner::kPlant);
  EXPECT_EQ(ownerOf(normalizeFault(spec("comm.delay", "sensor"))), FaultOwner::kSensorEmulator);
  EXPECT_EQ(ownerOf(normalizeFault(spec("comm.delay", "command"))), FaultOwner::kMpc);
  EXPECT_EQ(ownerOf(normalizeFault(spec("comm.delay", "actuator"))), FaultOwner::kActuatorGateway);
  EXPECT_EQ(ownerOf(normalizeFault(spec("actuator.can_tx_failure", "can"))), FaultOwner::kActuatorGateway);
  EXPECT_EQ(ownerOf(normalizeFault(spec("plant.speed", "plant"))), FaultOwner::kPlant);
  EXPECT_EQ(ownerOf(normalizeFault(spec("process.kill", "plant"))), FaultOwner::kSupervisor);
  EXPECT_EQ(ownerOf(normalizeFault(spec("compute.mpc_delay", "mpc"))), FaultOwner::kMpc);
}

TEST(FaultDescribe, NamesKindTargetIdTimesAndParameters) {
  FaultSpec s = normalizeFault(spec("sensor.bias", "z", {{"offset", 0.25}}));
  s.duration_s = 2.0;
  EXPECT_EQ(describe(s), "sensor.bias on z [id f1] from 1 s for 2 s (offset=0.25)");
}
