// The gateway link's error handling on a scripted socket: interface missing/down and recovery,
// full transmit queue, foreign/malformed frames, CRC and counter errors, injected transmit failure.
#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cmath>

#include "fakes.hpp"
#include "scv/can/gateway_link.hpp"

using namespace scv::can;
using namespace scv::can::test;

namespace {

CanLinkConfig config() {
  CanLinkConfig c;
  c.enabled = true;
  c.iface = "vcan0";
  c.dbc_path = std::string(SCV_CONFIG_DIR) + "/can/supercav.dbc";
  c.max_tx_retries = 3;
  c.tx_retry_backoff_s = 0.0002;
  c.reopen_period_s = 0.2;
  c.heartbeat_period_s = 0;  // off unless a test wants it
  return c;
}

struct LinkRig {
  FakeClock clock;
  FakeBus bus;
  std::unique_ptr<GatewayCanLink> link;
  explicit LinkRig(CanLinkConfig c = config(), const std::string& log = "") {
    bus.clock = &clock;
    link = std::make_unique<GatewayCanLink>(c, log, std::make_unique<FakeCanSocket>(bus), &clock);
  }
  const CanProtocol& p() const { return link->protocol(); }
  CanFrame feedback(double f, double c, uint8_t counter) const {
    ActuatorFeedbackValues v;
    v.measured = Vec2(f, c);
    v.counter = counter;
    return p().encodeFeedback(v);
  }
};

}  // namespace

TEST(GatewayLink, SentCommandDecodesToTheCommandedValues) {
  LinkRig r;
  EXPECT_TRUE(r.link->ifaceUp());
  EXPECT_EQ(r.bus.opened, std::vector<std::string>{"vcan0"});
  for (int k = 0; k < 20; ++k) {
    const Vec2 u(0.099326 + 0.001 * k, -0.032135);
    const SendResult res = r.link->sendFinCommand(0.008 * k, u);
    ASSERT_TRUE(res.sent);
    FrameCheck chk;
    const FinCommand cmd = r.p().decodeFinCommand(r.bus.sent.back(), &chk);
    EXPECT_TRUE(chk.ok());
    EXPECT_NEAR(cmd.deflection[0], u[0], 0.5e-4);
    EXPECT_NEAR(cmd.deflection[1], u[1], 0.5e-4);
    EXPECT_EQ(cmd.counter, k % 16);
  }
  EXPECT_EQ(r.link->stats().tx_commands, 20u);
  EXPECT_EQ(r.link->stats().tx_frames, 20u);
}

TEST(GatewayLink, SaturationAndNanAreCountedNotSentRaw) {
  LinkRig r;
  SendResult res = r.link->sendFinCommand(0, Vec2(0.1, 2.5));
  EXPECT_TRUE(res.flags.saturated_c);
  EXPECT_EQ(r.link->stats().commands_saturated, 1u);
  res = r.link->sendFinCommand(0.008, Vec2(std::nan(""), 0.0));
  EXPECT_TRUE(res.flags.invalid);
  EXPECT_TRUE(res.sent);
  EXPECT_EQ(r.link->stats().commands_invalid, 1u);
  FrameCheck chk;
  const FinCommand held = r.p().decodeFinCommand(r.bus.sent.back(), &chk);
  EXPECT_NEAR(held.deflection[0], 0.1, 0.5e-4);  // the last valid command, re-sent
  EXPECT_DOUBLE_EQ(held.deflection[1], 1.0);
}

TEST(GatewayLink, MissingInterfaceIsReportedRetriedAndRecovered) {
  FakeClock clock;
  FakeBus bus;
  bus.clock = &clock;
  bus.open_results = {ENODEV, ENODEV};
  GatewayCanLink link(config(), "", std::make_unique<FakeCanSocket>(bus), &clock);  // must not throw
  EXPECT_FALSE(link.ifaceUp());
  EXPECT_EQ(link.lastError(), "CAN interface vcan0: no such interface (open); retrying every 0.2 s");
  EXPECT_EQ(link.stats().iface_down_events, 1u);
  // Within the reopen period: no new open attempt, sends fail fast.
  clock.t += 0.1;
  EXPECT_FALSE(link.sendFinCommand(0, Vec2(0.1, 0)).sent);
  EXPECT_EQ(bus.open_calls, 1);
  EXPECT_EQ(link.stats().tx_failed_down, 1u);
  clock.t += 0.15;  // past the period: one attempt, still missing
  EXPECT_FALSE(link.sendFinCommand(0.008, Vec2(0.1, 0)).sent);
  EXPECT_EQ(bus.open_calls, 2);
  EXPECT_EQ(link.stats().iface_down_events, 1u);  // one event, not one per attempt
  clock.t += 0.25;                                // back
  EXPECT_TRUE(link.sendFinCommand(0.016, Vec2(0.1, 0)).sent);
  EXPECT_TRUE(link.ifaceUp());
  EXPECT_EQ(link.lastError(), "");
  EXPECT_EQ(link.stats().iface_recoveries, 1u);
  EXPECT_EQ(bus.sent.size(), 1u);
}

TEST(GatewayLink, InterfaceGoingDownMidRunIsSurvived) {
  LinkRig r;
  ASSERT_TRUE(r.link->sendFinCommand(0, Vec2(0.1, 0)).sent);
  r.bus.send_results = {ENETDOWN};
  r.bus.open_results = {ENETDOWN};
  EXPECT_FALSE(r.link->sendFinCommand(0.008, Vec2(0.1, 0)).sent);
  EXPECT_FALSE(r.link->ifaceUp());
  EXPECT_EQ(r.link->lastError(), "CAN interface vcan0: interface is down (send); retrying every 0.2 s");
  EXPECT_EQ(r.link->stats().iface_down_events, 1u);
  r.clock.t += 0.21;
  EXPECT_FALSE(r.link->sendFinCommand(0.016, Vec2(0.1, 0)).sent);  // reopen fails: still down
  r.clock.t += 0.21;
  EXPECT_TRUE(r.link->sendFinCommand(0.024, Vec2(0.1, 0)).sent);
  EXPECT_EQ(r.link->stats().iface_recoveries, 1u);
  EXPECT_EQ(r.link->stats().tx_failed_down, 2u);
  // A receive error (the kernel reports ENETDOWN on the socket) takes the same path.
  r.bus.rx.push_back({ENETDOWN, {}});
  const CanPollResult pr = r.link->poll();
  EXPECT_FALSE(pr.iface_up);
  EXPECT_EQ(r.link->stats().iface_down_events, 2u);
}

TEST(GatewayLink, FullQueueRetriesBoundedThenDropsWithoutStalling) {
  LinkRig r;
  r.bus.send_results = {ENOBUFS, 0};  // recovers on the first retry
  EXPECT_TRUE(r.link->sendFinCommand(0, Vec2(0.1, 0)).sent);
  EXPECT_EQ(r.link->stats().tx_retries, 1u);
  r.bus.send_results = {ENOBUFS, ENOBUFS, EAGAIN, ENOBUFS};  // 1 + 3 retries, all full
  const double t0 = r.clock.t;
  const SendResult res = r.link->sendFinCommand(0.008, Vec2(0.1, 0));
  EXPECT_FALSE(res.sent);
  EXPECT_EQ(res.error, ENOBUFS);
  EXPECT_EQ(r.link->stats().tx_dropped_enobufs, 1u);
  EXPECT_EQ(r.link->stats().tx_retries, 4u);
  EXPECT_NEAR(r.clock.t - t0, 3 * 0.0002, 1e-12);  // the loop is held at most retries * backoff
  EXPECT_TRUE(r.link->ifaceUp());                  // a full queue is not a down interface
  EXPECT_TRUE(r.link->sendFinCommand(0.016, Vec2(0.1, 0)).sent);
  // The counter advanced past the dropped frame: the receiver sees the gap.
  FrameCheck chk;
  EXPECT_EQ(r.p().decodeFinCommand(r.bus.sent.back(), &chk).counter, 2);
}

TEST(GatewayLink, ForeignAndMalformedFramesAreIgnoredAndCounted) {
  LinkRig r;
  CanFrame foreign;
  foreign.id = 0x123;
  foreign.dlc = 2;
  CanFrame ext = r.feedback(0.1, 0, 0);
  ext.extended = true;  // same number, 29-bit: another message
  CanFrame short_fb = r.feedback(0.1, 0, 0);
  short_fb.dlc = 6;
  CanFrame rtr_fb = r.feedback(0.1, 0, 0);
  rtr_fb.rtr = true;
  r.bus.rx = {{0, foreign}, {0, ext}, {0, short_fb}, {0, rtr_fb}, {EBADMSG, {}}, {0, r.feedback(0.2, -0.1, 0)}};
  const CanPollResult pr = r.link->poll();
  ASSERT_EQ(pr.feedback.size(), 1u);
  EXPECT_NEAR(pr.feedback[0].values.measured[0], 0.2, 0.5e-4);
  const CanLinkStats& s = r.link->stats();
  EXPECT_EQ(s.rx_frames, 6u);
  EXPECT_EQ(s.rx_foreign, 2u);
  EXPECT_EQ(s.rx_malformed, 3u);
  EXPECT_EQ(s.rx_feedback, 1u);
  EXPECT_TRUE(pr.iface_up);
}

TEST(GatewayLink, CrcErrorsAndRepeatedCountersAreNotUsedLostFramesAreFlagged) {
  LinkRig r;
  CanFrame bad = r.feedback(0.3, 0, 1);
  bad.data[0] ^= 0x01;
  r.bus.rx = {{0, r.feedback(0.1, 0, 0)},
              {0, bad},
              {0, r.feedback(0.11, 0, 1)},
              {0, r.feedback(0.12, 0, 3)},
              {0, r.feedback(0.13, 0, 3)}};
  const CanPollResult pr = r.link->poll();
  ASSERT_EQ(pr.feedback.size(), 5u);
  EXPECT_TRUE(pr.feedback[0].crc_ok && pr.feedback[0].counter_ok);
  EXPECT_FALSE(pr.feedback[1].crc_ok);
  EXPECT_FALSE(pr.feedback[1].usable());
  EXPECT_TRUE(pr.feedback[2].counter_ok);   // 0 -> 1: the CRC-bad frame did not move the sequence
  EXPECT_FALSE(pr.feedback[3].counter_ok);  // 1 -> 3: one lost (accepted: delta 2 <= max_delta)
  EXPECT_TRUE(pr.feedback[3].usable());
  EXPECT_FALSE(pr.feedback[4].counter_ok);  // 3 -> 3: repeated, rejected
  EXPECT_EQ(pr.feedback[4].reason, E2EReason::kRepeated);
  EXPECT_EQ(r.link->stats().rx_crc_errors, 1u);
  EXPECT_EQ(r.link->stats().rx_counter_errors, 2u);
  EXPECT_EQ(r.link->stats().rx_lost, 1u);
  ASSERT_TRUE(r.link->latestFeedback());
  EXPECT_NEAR(r.link->latestFeedback()->values.measured[0], 0.12, 0.5e-4);  // newest accepted
}

TEST(GatewayLink, PollWaitsForFeedbackAndCountsATimeout) {
  LinkRig r;
  const double t0 = r.clock.t;
  CanPollResult pr = r.link->poll(0.05);
  EXPECT_TRUE(pr.feedback.empty());
  EXPECT_EQ(r.link->stats().feedback_timeouts, 1u);
  EXPECT_NEAR(r.clock.t - t0, 0.05, 1.5e-3);  // waited the timeout (ms granularity), not longer
  r.bus.rx = {{0, r.feedback(0.1, 0, 0)}};
  pr = r.link->poll(0.05);
  EXPECT_EQ(pr.feedback.size(), 1u);
  EXPECT_EQ(r.link->stats().feedback_timeouts, 1u);
}

TEST(GatewayLink, AwaitCommandAnswerSkipsLateAnswersToOlderCommands) {
  LinkRig r;
  auto answer = [&](double pos, uint8_t echo, uint8_t counter) {
    ActuatorFeedbackValues v;
    v.measured = Vec2(pos, 0);
    v.cmd_counter_echo = echo;
    v.counter = counter;
    return r.p().encodeFeedback(v);
  };
  r.link->sendFinCommand(0, Vec2(0.1, 0));      // counter 0
  r.link->sendFinCommand(0.008, Vec2(0.2, 0));  // counter 1
  CanFrame corrupt = answer(0.9, 1, 1);
  corrupt.data[0] ^= 0x10;
  // The late answer to command 0 and a corrupt answer to command 1 come first, then the real one.
  r.bus.rx = {{0, answer(0.11, 0, 0)}, {0, corrupt}, {0, answer(0.21, 1, 2)}};
  auto fb = r.link->awaitCommandAnswer(0.05);
  ASSERT_TRUE(fb);
  EXPECT_NEAR(fb->values.measured[0], 0.21, 0.5e-4);
  EXPECT_EQ(r.link->stats().feedback_timeouts, 0u);
  // No answer: a timeout, counted once.
  r.link->sendFinCommand(0.016, Vec2(0.3, 0));
  r.bus.rx = {{0, answer(0.22, 1, 3)}};  // still the answer to command 1
  EXPECT_FALSE(r.link->awaitCommandAnswer(0.05));
  EXPECT_EQ(r.link->stats().feedback_timeouts, 1u);
  // A command that was not sent has no answer to wait for.
  r.link->setTransmitFailure(true);
  r.link->sendFinCommand(0.024, Vec2(0.3, 0));
  EXPECT_FALSE(r.link->awaitCommandAnswer(0.05));
  EXPECT_EQ(r.link->stats().feedback_timeouts, 2u);
}

TEST(GatewayLink, TransmitFailureSwitchBlocksSending) {
  LinkRig r;
  r.link->setTransmitFailure(true);
  const SendResult res = r.link->sendFinCommand(0, Vec2(0.1, 0));
  EXPECT_FALSE(res.sent);
  EXPECT_EQ(res.error, ECANCELED);
  EXPECT_EQ(r.link->stats().tx_failed_injected, 1u);
  EXPECT_TRUE(r.bus.sent.empty());
  r.link->setTransmitFailure(false);
  EXPECT_TRUE(r.link->sendFinCommand(0.008, Vec2(0.1, 0)).sent);
}

TEST(GatewayLink, HeartbeatEveryPeriodOfBenchTime) {
  CanLinkConfig c = config();
  c.heartbeat_period_s = 0.1;
  LinkRig r(c);
  for (int k = 0; k < 50; ++k) r.link->sendFinCommand(0.008 * k, Vec2(0.1, 0));  // t = 0 .. 0.392
  int heartbeats = 0;
  for (const auto& f : r.bus.sent) heartbeats += f.id == 0x710;
  EXPECT_EQ(heartbeats, 4);  // t = 0, 0.104, 0.2, 0.304 (first command at or after each 0.1 s mark)
  EXPECT_EQ(r.link->stats().tx_heartbeats, 4u);
  FrameCheck chk;
  auto lastHeartbeat = [&] {
    for (auto it = r.bus.sent.rbegin(); it != r.bus.sent.rend(); ++it)
      if (it->id == 0x710) return r.p().decodeHeartbeat(*it, &chk);
    ADD_FAILURE() << "no heartbeat";
    return Heartbeat{};
  };
  EXPECT_EQ(lastHeartbeat().state, 1);  // running
  // A dropped frame makes the next heartbeat "degraded" (2), the one after "running" again.
  r.bus.send_results = {ENOBUFS, ENOBUFS, ENOBUFS, ENOBUFS};
  r.link->sendFinCommand(0.4, Vec2(0.1, 0));  // command dropped, heartbeat sent
  ASSERT_EQ(r.bus.sent.back().id, 0x710u);
  Heartbeat hb = lastHeartbeat();
  EXPECT_EQ(hb.state, 2);
  EXPECT_EQ(hb.tx_dropped, 1u);
  r.link->sendFinCommand(0.5, Vec2(0.1, 0));
  ASSERT_EQ(r.bus.sent.back().id, 0x710u);
  EXPECT_EQ(lastHeartbeat().state, 1);
}

TEST(GatewayLink, EveryFrameSentOrReceivedIsLogged) {
  const std::string path = ::testing::TempDir() + "/link-" + std::to_string(getpid()) + ".log";
  unlink(path.c_str());
  {
    LinkRig r(config(), path);
    r.link->sendFinCommand(0, Vec2(0.1, -0.03));
    r.bus.rx = {{0, r.feedback(0.05, -0.01, 0)}};
    r.link->poll();
  }
  const auto log = readCanLog(path);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log[0].iface, "vcan0");
  EXPECT_EQ(log[0].frame.id, 0x110u);
  EXPECT_EQ(log[1].frame.id, 0x210u);
  unlink(path.c_str());
}

TEST(GatewayLinkConfig, ParsesTheCanSection) {
  const YAML::Node n = YAML::Load(
      "can:\n  enabled: true\n  iface: vcan3\n  dbc: config/can/supercav.dbc\n  feedback_timeout_s: 0.02\n"
      "  max_tx_retries: 2\n  servo: {time_constant_s: 0.01}\n");
  const CanLinkConfig c = parseCanLinkConfig(n["can"], "s.yaml", "/repo");
  EXPECT_TRUE(c.enabled);
  EXPECT_EQ(c.iface, "vcan3");
  EXPECT_EQ(c.dbc_path, "/repo/config/can/supercav.dbc");
  EXPECT_DOUBLE_EQ(c.feedback_timeout_s, 0.02);
  EXPECT_EQ(c.max_tx_retries, 2);
  EXPECT_EQ(c.actuator_source, "model");
  EXPECT_EQ(parseCanLinkConfig(YAML::Load("{enabled: true, actuator_source: can}"), "s.yaml", "/r").actuator_source,
            "can");
}

TEST(GatewayLinkConfig, StatsAsJson) {
  CanLinkStats s;
  s.tx_dropped_enobufs = 3;
  s.iface_recoveries = 1;
  const std::string j = statsJson(s);
  EXPECT_NE(j.find("\"tx_dropped_enobufs\": 3,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"iface_recoveries\": 1}"), std::string::npos) << j;
  EXPECT_EQ(j.front(), '{');
}

TEST(GatewayLinkConfig, BadKeysNameFileLineAndKey) {
  auto err = [](const std::string& yaml) {
    try {
      parseCanLinkConfig(YAML::Load(yaml)["can"], "s.yaml", "/repo");
    } catch (const CanConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(err("can:\n  enabled: true\n  ifac: vcan0\n").substr(0, 26), "s.yaml:3: can.ifac: unknow");
  EXPECT_EQ(err("can:\n  feedback_timeout_s: soon\n"), "s.yaml:2: can.feedback_timeout_s: expected a number");
  EXPECT_EQ(err("can:\n  max_tx_retries: 1.5\n"), "s.yaml:2: can.max_tx_retries: must be an integer in 0..100");
  EXPECT_EQ(err("can:\n  reopen_period_s: -1\n"), "s.yaml:2: can.reopen_period_s: must be a finite number >= 0");
  EXPECT_EQ(err("can:\n  enabled: maybe\n"), "s.yaml:2: can.enabled: expected true or false");
  EXPECT_EQ(err("can:\n  enabled: true\n  actuator_source: servo\n"),
            "s.yaml:3: can.actuator_source: must be model or can, not 'servo'");
  EXPECT_EQ(err("can:\n  actuator_source: can\n"), "s.yaml:2: can.actuator_source: 'can' needs can.enabled: true");
  EXPECT_EQ(err("can:\n  max_tx_retries: 10\n  tx_retry_backoff_s: 0.001\n"),
            "s.yaml:2: can.max_tx_retries: times can.tx_retry_backoff_s exceeds 4 ms (half a control period)");
  EXPECT_EQ(err("can:\n  enabled: true\n  tx_retry_backoff_s: 0.01\n"),
            "s.yaml:3: can.max_tx_retries: times can.tx_retry_backoff_s exceeds 4 ms (half a control period)");
  try {
    parseCanLinkConfig(YAML::Load("can:\n  heartbeat_period_s: x\n")["can"], "s.yaml", "/repo");
  } catch (const CanConfigError& e) {  // structured, for the services' ConfigError
    EXPECT_EQ(e.file, "s.yaml");
    EXPECT_EQ(e.line, 2);
    EXPECT_EQ(e.key, "can.heartbeat_period_s");
    EXPECT_EQ(e.reason, "expected a number");
  }
}
