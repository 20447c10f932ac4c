// The gateway link's error handling on a scripted socket: interface missing/down and recovery,
// full transmit queue, foreign/malformed frames, CRC and counter errors, injected transmit failure.
#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cmath>

#include <fstream>

#include "fakes.hpp"
#include "scv/can/gateway_link.hpp"
#include "scv/can/socketcan_detail.hpp"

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
  EXPECT_NE(j.find("\"iface_recoveries\": 1,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"rx_dropped_overflow\": 0,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"bus_off\": 0,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"bus_state\": \"error-active\"}"), std::string::npos) << j;
  // valid JSON (YAML reads JSON): every key once
  const YAML::Node n = YAML::Load(j);
  EXPECT_EQ(n["tx_dropped_enobufs"].as<int>(), 3);
  EXPECT_EQ(n["bus_state"].as<std::string>(), "error-active");
  EXPECT_EQ(j.front(), '{');
}

TEST(GatewayLinkConfig, BadKeysNameFileLineAndKey) {
  const auto err = [](const std::string& yaml) { return canConfigError(yaml); };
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

// The gateway's socket queues only ACT_FB (CAN_RAW_FILTER) and the error frames
// (CAN_RAW_ERR_FILTER); CAN FD only with can.fd, which then sends every frame as FD with BRS.
TEST(GatewayLink, KernelFiltersErrorFramesAndFdModeOnTheSocket) {
  {
    LinkRig r;
    ASSERT_EQ(r.bus.options.size(), 1u);
    const CanSocketOptions& o = r.bus.options[0];
    ASSERT_EQ(o.filters.size(), 1u);
    EXPECT_EQ(o.filters[0].first, 0x210u);
    EXPECT_EQ(o.filters[0].second, 0x7FFu | 0x80000000u);  // CAN_SFF_MASK | CAN_EFF_FLAG: standard 0x210 only
    EXPECT_TRUE(o.error_frames);
    EXPECT_FALSE(o.fd);
    r.link->sendFinCommand(0, Vec2(0.1, 0));
    ASSERT_EQ(r.bus.sent.size(), 1u);
    EXPECT_FALSE(r.bus.sent[0].fd);
  }
  EXPECT_EQ(exactIdFilter(0x1ABCDE01, true), std::make_pair(0x1ABCDE01u | 0x80000000u, 0x1FFFFFFFu | 0x80000000u));
  CanLinkConfig c = config();
  c.fd = true;
  c.heartbeat_period_s = 0.1;
  LinkRig r(c);
  EXPECT_TRUE(r.bus.options[0].fd);
  r.link->sendFinCommand(0, Vec2(0.1, 0));
  ASSERT_EQ(r.bus.sent.size(), 2u);  // command + heartbeat
  for (const auto& f : r.bus.sent) {
    EXPECT_TRUE(f.fd);
    EXPECT_EQ(f.fd_flags, CanFrame::kFdBrs);
    EXPECT_EQ(f.dlc, 8);
  }
  FrameCheck chk;
  CanFrame plain = r.bus.sent[0];
  plain.fd = false;
  plain.fd_flags = 0;
  EXPECT_EQ(r.p().decodeFinCommand(plain, &chk).counter, 0);
  EXPECT_TRUE(chk.ok());
  // FD feedback is taken like classic feedback
  CanFrame fb = r.feedback(0.2, -0.1, 0);
  fb.fd = true;
  r.bus.rx = {{0, fb}};
  const auto got = r.link->poll();
  ASSERT_EQ(got.feedback.size(), 1u);
  EXPECT_NEAR(got.feedback[0].values.measured[0], 0.2, 0.5e-4);
}

// Received frames are logged with the kernel's receive stamp (hardware when there is one), not the
// time the link read them.
TEST(GatewayLink, ReceivedFramesAreLoggedWithTheirReceiveStamp) {
  const std::string path = ::testing::TempDir() + "/stamp-link-" + std::to_string(getpid()) + ".log";
  unlink(path.c_str());
  {
    LinkRig r(config(), path);
    RxInfo sw;
    sw.has_stamp = true;
    sw.sec = 1700000000;
    sw.nsec = 5000999;
    RxInfo hw = sw;
    hw.hardware = true;
    hw.sec = 1700000001;
    hw.nsec = 7000;
    r.bus.rx = {{0, r.feedback(0.05, -0.01, 0)}, {0, r.feedback(0.05, -0.01, 1)}};
    r.bus.rx_info = {sw, hw};
    r.link->poll();
    EXPECT_EQ(r.link->stats().rx_hw_timestamps, 1u);
  }
  const auto log = readCanLog(path);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log[0].sec, 1700000000);
  EXPECT_EQ(log[0].usec, 5000);
  EXPECT_EQ(log[1].sec, 1700000001);
  EXPECT_EQ(log[1].usec, 7);
  unlink(path.c_str());
}

// SO_RXQ_OVFL: the socket's running drop total comes with each frame; the link counts the
// increments, writes candump's DROPCOUNT line, reports them in the heartbeat (RxOverflow, state
// degraded) and starts over on a new socket.
TEST(GatewayLink, ReceiveQueueDropsAreCountedLoggedAndInTheHeartbeat) {
  const std::string path = ::testing::TempDir() + "/drops-link-" + std::to_string(getpid()) + ".log";
  unlink(path.c_str());
  CanLinkConfig c = config();
  c.heartbeat_period_s = 0.1;
  {
    LinkRig r(c, path);
    r.link->sendFinCommand(0, Vec2(0.1, 0));  // first heartbeat: running
    auto drops = [](uint32_t n) {
      RxInfo i;
      i.has_drops = true;
      i.drops = n;
      return i;
    };
    r.bus.rx = {{0, r.feedback(0, 0, 0)}, {0, r.feedback(0, 0, 1)}, {0, r.feedback(0, 0, 2)}, {0, r.feedback(0, 0, 3)}};
    r.bus.rx_info = {drops(0), drops(3), drops(3), drops(10)};
    r.link->poll();
    EXPECT_EQ(r.link->stats().rx_dropped_overflow, 10u);
    r.link->sendFinCommand(0.1, Vec2(0.1, 0));
    FrameCheck chk;
    ASSERT_EQ(r.bus.sent.back().id, 0x710u);
    const Heartbeat hb = r.p().decodeHeartbeat(r.bus.sent.back(), &chk);
    EXPECT_TRUE(chk.ok());
    EXPECT_EQ(hb.rx_overflow, 10u);
    EXPECT_EQ(hb.state, 2);
    EXPECT_NE(statsJson(r.link->stats()).find("\"rx_dropped_overflow\": 10,"), std::string::npos);
    // interface lost and back: the new socket's counter starts at 0
    r.bus.rx = {{ENETDOWN, CanFrame{}}};
    r.link->poll();
    r.clock.t += 1.0;
    r.bus.rx = {{0, r.feedback(0, 0, 4)}};
    r.bus.rx_info = {drops(2)};
    r.link->poll();
    EXPECT_EQ(r.link->stats().iface_recoveries, 1u);
    EXPECT_EQ(r.link->stats().rx_dropped_overflow, 12u);
  }
  CanLogInfo info;
  readCanLog(path, &info);
  EXPECT_EQ(info.dropcount_lines, 3u);
  EXPECT_EQ(info.dropped_frames, 12u);
  unlink(path.c_str());
}

// Error frames (linux/can/error.h) move the bus state: warning, passive, bus-off, restarted; each
// transition counted, logged as candump does (CAN_ERR_FLAG in the id), the heartbeat degraded.
TEST(GatewayLink, ErrorFramesAreCountedLoggedAndSetTheBusState) {
  const std::string path = ::testing::TempDir() + "/err-link-" + std::to_string(getpid()) + ".log";
  unlink(path.c_str());
  auto err = [](uint32_t cls, uint8_t d1) {
    CanFrame f;
    f.error = true;
    f.id = cls;
    f.dlc = 8;
    f.data[1] = d1;
    return f;
  };
  CanLinkConfig c = config();
  c.heartbeat_period_s = 0.1;
  {
    LinkRig r(c, path);
    r.bus.rx = {{0, err(0x004, 0x08)}};  // controller: tx warning
    r.link->poll();
    EXPECT_EQ(r.link->stats().bus_state, "error-warning");
    r.bus.rx = {{0, err(0x004, 0x20)}, {0, err(0x004, 0x20)}, {0, err(0x088, 0)}};  // tx passive (twice), protocol
    r.link->poll();
    EXPECT_EQ(r.link->stats().bus_state, "error-passive");
    r.link->sendFinCommand(0, Vec2(0.1, 0));
    FrameCheck chk;
    EXPECT_EQ(r.p().decodeHeartbeat(r.bus.sent.back(), &chk).state, 2);
    r.bus.rx = {{0, err(0x040, 0)}};  // bus-off
    r.link->poll();
    EXPECT_EQ(r.link->stats().bus_state, "bus-off");
    r.bus.rx = {{0, err(0x100, 0)}};  // restarted
    r.link->poll();
    const CanLinkStats& s = r.link->stats();
    EXPECT_EQ(s.bus_state, "error-active");
    EXPECT_EQ(s.rx_error_frames, 6u);
    EXPECT_EQ(s.bus_error_warning, 1u);
    EXPECT_EQ(s.bus_error_passive, 1u);  // transitions, not frames
    EXPECT_EQ(s.bus_off, 1u);
    EXPECT_EQ(s.bus_restarts, 1u);
    EXPECT_EQ(s.bus_errors, 1u);
    EXPECT_EQ(s.rx_feedback, 0u);
    EXPECT_EQ(s.rx_malformed, 0u);
    r.bus.rx = {{0, err(0x004, 0x40)}};  // back to error-active (CAN_ERR_CRTL_ACTIVE)
    r.link->poll();
  }
  const auto log = readCanLog(path);
  ASSERT_EQ(log.size(), 9u);  // seven error frames, the command and the heartbeat sent
  EXPECT_EQ(formatFrame(log[0].frame), "20000004#0008000000000000");
  EXPECT_TRUE(log.back().frame.error);
  unlink(path.c_str());
}

TEST(GatewayLinkConfig, FdBitrateRestartKeysAndTheIpLinkSetUp) {
  const YAML::Node n = YAML::Load(
      "can:\n  enabled: true\n  iface: can0\n  fd: true\n  bitrate: 500000\n  data_bitrate: 2000000\n"
      "  restart_ms: 100\n");
  const CanLinkConfig c = parseCanLinkConfig(n["can"], "s.yaml", "/repo");
  EXPECT_TRUE(c.fd);
  EXPECT_EQ(c.bitrate, 500000);
  EXPECT_EQ(c.data_bitrate, 2000000);
  EXPECT_EQ(c.restart_ms, 100);
  const auto cmds = ipLinkSetupCommands(c, "/usr/sbin/ip");
  ASSERT_EQ(cmds.size(), 3u);
  auto join = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& a : v) s += (s.empty() ? "" : " ") + a;
    return s;
  };
  EXPECT_EQ(join(cmds[0]), "/usr/sbin/ip link set dev can0 down");
  EXPECT_EQ(join(cmds[1]),
            "/usr/sbin/ip link set dev can0 type can bitrate 500000 dbitrate 2000000 fd on restart-ms 100");
  EXPECT_EQ(join(cmds[2]), "/usr/sbin/ip link set dev can0 up");
  CanLinkConfig classic;
  classic.iface = "can1";
  classic.bitrate = 250000;
  EXPECT_EQ(join(ipLinkSetupCommands(classic)[1]), "ip link set dev can1 type can bitrate 250000 fd off");
  classic.bitrate = 0;
  classic.restart_ms = 0;
  EXPECT_EQ(join(ipLinkSetupCommands(classic)[1]), "ip link set dev can1 type can restart-ms 0");
  EXPECT_TRUE(ipLinkSetupCommands(CanLinkConfig{}).empty());  // nothing asked: the interface is left alone
  const CanLinkConfig dflt = parseCanLinkConfig(YAML::Load("{enabled: true}"), "s.yaml", "/r");
  EXPECT_FALSE(dflt.fd);  // classic CAN is the default
  EXPECT_EQ(dflt.bitrate, 0);
  EXPECT_EQ(dflt.restart_ms, -1);
  const auto err = [](const std::string& yaml) { return canConfigError(yaml); };
  EXPECT_EQ(err("can:\n  fd: yes please\n"), "s.yaml:2: can.fd: expected true or false");
  EXPECT_EQ(err("can:\n  bitrate: 500k\n"), "s.yaml:2: can.bitrate: expected a number");
  EXPECT_EQ(err("can:\n  bitrate: 100\n"),
            "s.yaml:2: can.bitrate: must be an integer bit rate in 1000..15000000 bit/s");
  EXPECT_EQ(err("can:\n  restart_ms: 1.5\n"),
            "s.yaml:2: can.restart_ms: must be an integer in 0..60000 ms (0: no automatic restart)");
  EXPECT_EQ(err("can:\n  bitrate: 500000\n  data_bitrate: 2000000\n"),
            "s.yaml:3: can.data_bitrate: needs can.fd: true");
  EXPECT_EQ(err("can:\n  fd: true\n  data_bitrate: 2000000\n"),
            "s.yaml:3: can.data_bitrate: needs can.bitrate (the arbitration bit rate)");
}

// recvmsg's control messages as the kernel builds them: the software stamp (SCM_TIMESTAMPNS), the
// hardware stamp (SCM_TIMESTAMPING ts[2], preferred) and the drop counter (SO_RXQ_OVFL).
TEST(SocketCan, ReceiveControlMessagesGiveTheStampAndTheDropCounter) {
  alignas(cmsghdr) char buf[512] = {};
  msghdr msg{};
  msg.msg_control = buf;
  msg.msg_controllen = sizeof buf;
  size_t used = 0;
  auto add = [&](int type, const void* data, size_t n) {
    cmsghdr* c = reinterpret_cast<cmsghdr*>(buf + used);
    c->cmsg_level = SOL_SOCKET;
    c->cmsg_type = type;
    c->cmsg_len = CMSG_LEN(n);
    std::memcpy(CMSG_DATA(c), data, n);
    used += CMSG_SPACE(n);
    msg.msg_controllen = used;
  };
  const timespec sw{1700000000, 123456789};
  add(SO_TIMESTAMPNS, &sw, sizeof sw);
  const uint32_t drops = 42;
  add(SO_RXQ_OVFL, &drops, sizeof drops);
  RxInfo info;
  parseRxControl(msg, info);
  EXPECT_TRUE(info.has_stamp);
  EXPECT_FALSE(info.hardware);
  EXPECT_EQ(info.sec, 1700000000);
  EXPECT_EQ(info.nsec, 123456789);
  EXPECT_TRUE(info.has_drops);
  EXPECT_EQ(info.drops, 42u);
  timespec ts3[3] = {{0, 0}, {0, 0}, {1700000005, 5}};
  add(SO_TIMESTAMPING, ts3, sizeof ts3);
  parseRxControl(msg, info);
  EXPECT_TRUE(info.hardware);
  EXPECT_EQ(info.sec, 1700000005);
  EXPECT_EQ(info.nsec, 5);
  msg.msg_controllen = 0;
  parseRxControl(msg, info);
  EXPECT_FALSE(info.has_stamp);
  EXPECT_FALSE(info.has_drops);
}
