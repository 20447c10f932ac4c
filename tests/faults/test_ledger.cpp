#include <gtest/gtest.h>

#include "scv/faults/appliers.hpp"
#include "scv/faults/ledger.hpp"

using namespace scv::faults;

namespace {
FaultSpec spec(const std::string& id, const std::string& kind, const std::string& target, double start,
               std::optional<double> dur = std::nullopt, std::map<std::string, double> p = {}) {
  return normalizeFault(FaultSpec{id, kind, target, start, dur, std::move(p)});
}
FaultEvent injected(const FaultSpec& s, double t) {
  FaultEvent e;
  e.type = FaultEvent::Type::kInjected;
  e.t_s = t;
  e.spec = s;
  e.origin = "scenario";
  return e;
}
FaultEvent cleared(const FaultSpec& s, double t) {
  FaultEvent e = injected(s, t);
  e.type = FaultEvent::Type::kCleared;
  return e;
}
}  // namespace

TEST(FaultExplains, MatchesSignalAndRelatedSubjectOnly) {
  const auto nan_theta = spec("a", "sensor.nan", "theta", 0);
  EXPECT_TRUE(explains(nan_theta, {0, DetectionSignal::kSampleRejected, "theta", ""}));
  EXPECT_FALSE(explains(nan_theta, {0, DetectionSignal::kSampleRejected, "z", ""}));
  EXPECT_FALSE(explains(nan_theta, {0, DetectionSignal::kCommandTimeout, "command", ""}));
  EXPECT_TRUE(explains(nan_theta, {0, DetectionSignal::kSampleRejected, "", ""}));  // no subject: any
  const auto kill_mpc = spec("k", "process.kill", "mpc", 0);
  EXPECT_TRUE(explains(kill_mpc, {0, DetectionSignal::kCommandTimeout, "command", ""}));
  EXPECT_TRUE(explains(kill_mpc, {0, DetectionSignal::kLivelinessLost, "mpc", ""}));
  EXPECT_FALSE(explains(kill_mpc, {0, DetectionSignal::kLivelinessLost, "plant", ""}));
  const auto kill_sensor = spec("ks", "process.kill", "sensor-emulator", 0);
  EXPECT_TRUE(explains(kill_sensor, {0, DetectionSignal::kSampleStale, "sensor", ""}));
  EXPECT_TRUE(explains(kill_sensor, {0, DetectionSignal::kDeadlineMissed, "command", ""}));  // downstream
  const auto drop_truth = spec("d", "comm.drop", "truth", 0);
  EXPECT_TRUE(explains(drop_truth, {0, DetectionSignal::kSequenceGap, "truth", ""}));
  EXPECT_FALSE(explains(drop_truth, {0, DetectionSignal::kSequenceGap, "command", ""}));
  const auto radius = spec("r", "plant.radius_step", "plant", 0);
  EXPECT_TRUE(explains(radius, {0, DetectionSignal::kModelResidual, "z", ""}));
}

TEST(FaultLedger, RecordsInjectionClearanceFirstDetectionAndDistinctReactions) {
  FaultLedger l(0.5);
  const auto nan_theta = spec("nan-theta", "sensor.nan", "theta", 0.4, 0.024);
  const auto kill = spec("kill-mpc", "process.kill", "mpc", 3.0, 0.3);
  const auto bias = spec("bias-z", "sensor.bias", "z", 1.0, 0.5, {{"offset", 0.05}});
  l.onEvent(injected(nan_theta, 0.4));
  l.onEvent(injected(nan_theta, 0.4));  // duplicate delivery of the bench event is harmless
  EXPECT_EQ(l.onDetection({0.4, DetectionSignal::kSampleRejected, "theta", "mpc: sample rejected (nan on theta)"}),
            (std::vector<std::string>{"nan-theta"}));
  l.onDetection({0.408, DetectionSignal::kSampleRejected, "theta", "mpc: sample rejected (nan on theta)"});
  l.onEvent(cleared(nan_theta, 0.424));
  l.onEvent(injected(bias, 1.0));
  l.onEvent(cleared(bias, 1.5));
  l.onEvent(injected(kill, 3.0));
  l.onDetection({3.024, DetectionSignal::kCommandTimeout, "command", "gateway: fail-safe hold"});
  l.onDetection({3.1, DetectionSignal::kLivelinessLost, "mpc", "bench: mpc liveliness lost"});
  l.onEvent(cleared(kill, 3.3));
  // a fault active at the time takes a detection; a recently cleared one that fits does not then
  const auto delay = spec("cmd-delay", "comm.delay", "command", 3.5);
  l.onEvent(injected(delay, 3.5));
  EXPECT_EQ(l.onDetection({3.52, DetectionSignal::kCommandTimeout, "command", "gateway: fail-safe hold"}),
            (std::vector<std::string>{"cmd-delay"}));
  l.onEvent(cleared(delay, 3.6));
  // too late for the grace window of the kill, after the delay's: unattributed
  EXPECT_EQ(l.onDetection({3.9, DetectionSignal::kCommandTimeout, "command", "y"}),
            (std::vector<std::string>{"cmd-delay"}));  // 0.3 s after the delay ended: its after-effect
  EXPECT_TRUE(l.onDetection({4.7, DetectionSignal::kCommandTimeout, "command", "x"}).empty());
  EXPECT_EQ(l.unattributed().size(), 1u);

  ASSERT_EQ(l.entries().size(), 4u);
  EXPECT_EQ(l.entries()[3].reacted, (std::vector<std::string>{"gateway: fail-safe hold", "y"}));
  const auto& e0 = l.entries()[0];
  EXPECT_DOUBLE_EQ(*e0.detected_at_s, 0.4);
  EXPECT_EQ(e0.reacted, (std::vector<std::string>{"mpc: sample rejected (nan on theta)"}));
  EXPECT_FALSE(l.entries()[1].detected_at_s);  // the bias went unnoticed
  EXPECT_EQ(l.entries()[2].reacted,
            (std::vector<std::string>{"gateway: fail-safe hold", "bench: mpc liveliness lost"}));

  const std::string json = l.toJson().dump(0);
  EXPECT_EQ(json.substr(0, 1), "[");
  EXPECT_NE(
      json.find(R"x({"id":"nan-theta","kind":"sensor.nan","target":"theta","origin":"scenario",)x"
                R"x("params":{"probability":1},"injected_at_s":0.4,"cleared_at_s":0.424,)x"
                R"x("detected_at_s":0.4,"detection_latency_s":0,"reacted":["mpc: sample rejected (nan on theta)"]})x"),
      std::string::npos)
      << json;
  EXPECT_NE(json.find(R"("id":"bias-z")"), std::string::npos);
  EXPECT_NE(json.find(R"("cleared_at_s":1.5,"detected_at_s":null,"detection_latency_s":null,"reacted":[])"),
            std::string::npos)
      << json;
  EXPECT_NE(json.find(R"("detected_at_s":3.024)"), std::string::npos) << json;
}

TEST(FaultLedger, StillActiveFaultHasNullClearedAt) {
  FaultLedger l;
  l.onEvent(injected(spec("d", "comm.delay", "command", 1.0), 1.0));
  const std::string json = l.toJson().dump(0);
  EXPECT_NE(json.find(R"("cleared_at_s":null)"), std::string::npos) << json;
}

TEST(FaultLedger, BuildsFromBenchEventTextsAsTheSupervisorReceivesThem) {
  // What the services would publish: their schedules' events and their detectors' detections.
  SensorFaultApplier sensor({spec("nan-theta", "sensor.nan", "theta", 0.016, 0.016)}, 1);
  FaultLedger l;
  for (int k = 0; k < 6; ++k) {
    const double t = k * 0.008;
    for (const auto& e : sensor.advance(t)) l.onBenchEvent(e.benchKind(), e.benchText(), e.t_s);
  }
  const Detection d{0.024, DetectionSignal::kSampleRejected, "theta", "mpc: sample rejected (nan on theta)"};
  const auto back = Detection::fromBenchEvent(Detection::kBenchKind, d.benchText(), d.t_s);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->signal, d.signal);
  EXPECT_EQ(back->subject, "theta");
  EXPECT_EQ(back->reaction, d.reaction);
  l.onBenchEvent(Detection::kBenchKind, d.benchText(), d.t_s);
  l.onBenchEvent("run_started", "whatever", 0.0);  // not a fault event: ignored
  ASSERT_EQ(l.entries().size(), 1u);
  EXPECT_DOUBLE_EQ(l.entries()[0].injected_at_s, 0.016);
  EXPECT_DOUBLE_EQ(*l.entries()[0].cleared_at_s, 0.032);
  EXPECT_DOUBLE_EQ(*l.entries()[0].detected_at_s, 0.024);
  EXPECT_THROW(Detection::fromBenchEvent(Detection::kBenchKind, "signal=nope subject=z | x", 0), FaultError);
}

// The signals of the detection wiring (docs/faults.md "Detection and fail-safe"): a DDS deadline
// miss names the topic, a CAN transmit error "can", a residual any channel.
TEST(FaultExplains, DeadlineCanTransmitAndResidualSignalsOfTheWiredDetectors) {
  const Detection deadline_command{0, DetectionSignal::kDeadlineMissed, "command", ""};
  EXPECT_TRUE(explains(spec("p", "process.pause", "mpc", 0), deadline_command));
  EXPECT_TRUE(explains(spec("c", "compute.mpc_delay", "mpc", 0), deadline_command));
  EXPECT_TRUE(explains(spec("d", "comm.drop", "command", 0), deadline_command));
  EXPECT_FALSE(explains(spec("d", "comm.drop", "actuator", 0), deadline_command));
  EXPECT_FALSE(explains(spec("g", "process.pause", "actuator-gateway", 0), deadline_command));
  EXPECT_TRUE(explains(spec("pp", "process.pause", "plant", 0), {0, DetectionSignal::kDeadlineMissed, "truth", ""}));
  const auto can = spec("t", "actuator.can_tx_failure", "can", 0);
  EXPECT_TRUE(explains(can, {0, DetectionSignal::kCanTxError, "can", ""}));
  EXPECT_FALSE(explains(spec("s", "actuator.stuck", "fin", 0), {0, DetectionSignal::kCanTxError, "can", ""}));
  for (const char* k : {"plant.radius_ramp", "plant.speed", "plant.force_pulse"})
    EXPECT_TRUE(explains(spec("pl", k, "plant", 0), {0, DetectionSignal::kModelResidual, "w", ""})) << k;
  EXPECT_FALSE(explains(spec("pl", "plant.force_pulse", "plant", 0), deadline_command));
}

// The structured residual's sensor_residual names the channel of a sensor step: it goes to a
// sensor fault on that channel only, never to a plant fault (which can explain any channel's
// model_residual) nor to the faults upstream of the sensor path; a model_residual is no sensor
// bias's.
TEST(FaultExplains, SensorResidualGoesToTheSensorFaultOnItsChannelOnly) {
  const Detection on_z{1.016, DetectionSignal::kSensorResidual, "z", "mpc: sensor step on z"};
  EXPECT_TRUE(explains(spec("b", "sensor.bias", "z", 1.0), on_z));
  EXPECT_FALSE(explains(spec("b", "sensor.bias", "theta", 1.0), on_z));
  for (const char* k : {"plant.radius_step", "plant.radius_ramp", "plant.speed", "plant.force_pulse"})
    EXPECT_FALSE(explains(spec("pl", k, "plant", 0), on_z)) << k;
  EXPECT_FALSE(explains(spec("d", "comm.drop", "sensor", 0), on_z));
  EXPECT_FALSE(explains(spec("k", "process.kill", "sensor-emulator", 0), on_z));
  EXPECT_FALSE(explains(spec("b", "sensor.bias", "z", 1.0), {1.0, DetectionSignal::kModelResidual, "z", ""}));
  FaultLedger l;
  l.onEvent({FaultEvent::Type::kInjected, 1.0, spec("bias-z", "sensor.bias", "z", 1.0, 0.5), "scenario", ""});
  l.onEvent({FaultEvent::Type::kInjected, 1.0, spec("pulse", "plant.force_pulse", "plant", 1.0, 0.05), "scenario", ""});
  EXPECT_EQ(l.onDetection(on_z), std::vector<std::string>{"bias-z"});
  EXPECT_EQ(l.onDetection({1.024, DetectionSignal::kModelResidual, "w", "mpc: model residual on w"}),
            std::vector<std::string>{"pulse"});
  EXPECT_NEAR(*l.entries()[0].detected_at_s, 1.016, 1e-12);
}
