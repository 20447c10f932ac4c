// End-to-end protection (e2e.hpp): the CRC with the data ID checked against a bitwise CRC-8 written
// here (not the codec's table), each rejection reason of a frame, the counter rule (wrap-around,
// repeated, stale, skipped, resynchronisation), the rate-limited report, and both ends' use of it:
// the gateway link never uses rejected feedback and counts each reason.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <vector>

#include "fakes.hpp"
#include "scv/can/e2e.hpp"
#include "scv/can/gateway_link.hpp"
#include "scv/can/protocol.hpp"

using namespace scv::can;
using namespace scv::can::test;

namespace {

const Dbc& projectDbc() {
  static const Dbc dbc = loadDbc(std::string(SCV_CONFIG_DIR) + "/can/supercav.dbc");
  return dbc;
}

// CRC-8 SAE J1850 bit by bit: polynomial 0x1D, init 0xFF, no reflection, final XOR 0xFF.
uint8_t bitwiseCrc8(const std::vector<uint8_t>& bytes) {
  uint8_t crc = 0xFF;
  for (uint8_t b : bytes) {
    crc ^= b;
    for (int i = 0; i < 8; ++i)
      crc = (crc & 0x80) ? static_cast<uint8_t>((crc << 1) ^ 0x1D) : static_cast<uint8_t>(crc << 1);
  }
  return crc ^ 0xFF;
}

// The protocol's rule written out: data ID low byte, high byte, then bytes 0..6.
uint8_t expectedCrc(uint16_t data_id, const CanFrame& f) {
  std::vector<uint8_t> b = {static_cast<uint8_t>(data_id & 0xFF), static_cast<uint8_t>(data_id >> 8)};
  for (int i = 0; i < 7; ++i) b.push_back(f.data[i]);
  return bitwiseCrc8(b);
}

CanFrame feedbackFrame(const CanProtocol& p, double pos, uint8_t counter) {
  ActuatorFeedbackValues v;
  v.measured = Vec2(pos, 0.0);
  v.counter = counter;
  return p.encodeFeedback(v);
}

}  // namespace

TEST(E2ECrc, BitwiseReferenceMatchesTheStandardCheckValue) {
  EXPECT_EQ(bitwiseCrc8({'1', '2', '3', '4', '5', '6', '7', '8', '9'}), 0x4B);
  EXPECT_EQ(bitwiseCrc8({0x00, 0x00, 0x00, 0x00}), 0x59);
}

TEST(E2ECrc, EveryMessageCrcCoversItsDataIdThenThePayload) {
  const CanProtocol p(projectDbc());
  EXPECT_EQ(p.finCommandDataId(), 0x1110);
  EXPECT_EQ(p.feedbackDataId(), 0x1120);
  EXPECT_EQ(p.heartbeatDataId(), 0x1170);
  for (int k = 0; k < 40; ++k) {
    const CanFrame cmd = p.encodeFinCommand(Vec2(0.01 * k - 0.2, -0.005 * k), static_cast<uint8_t>(k));
    EXPECT_EQ(cmd.data[7], expectedCrc(0x1110, cmd)) << k;
    const CanFrame fb = feedbackFrame(p, 0.02 * k - 0.4, static_cast<uint8_t>(k));
    EXPECT_EQ(fb.data[7], expectedCrc(0x1120, fb)) << k;
    Heartbeat hb;
    hb.state = k % 3;
    hb.counter = static_cast<uint8_t>(k);
    hb.rx_errors = static_cast<uint32_t>(k * 37);
    const CanFrame hf = p.encodeHeartbeat(hb);
    EXPECT_EQ(hf.data[7], expectedCrc(0x1170, hf)) << k;
  }
}

// The payload of one message sent under another message's id fails the CRC even where the layouts
// would decode: the data IDs differ. So does a frame sealed with the wrong data ID.
TEST(E2ECrc, DataIdMismatchIsACrcRejection) {
  const CanProtocol p(projectDbc());
  CanFrame fb = feedbackFrame(p, 0.1, 3);
  CanFrame as_cmd = fb;
  as_cmd.id = p.finCommandId();
  FrameCheck chk;
  p.decodeFinCommand(as_cmd, &chk);
  EXPECT_FALSE(chk.crc_ok);
  EXPECT_EQ(chk.reason(), E2EReason::kCrc);
  // Sealed with ACT_FB's data ID by a bitwise CRC: passes as ACT_FB, not as FIN_CMD.
  CanFrame cmd = p.encodeFinCommand(Vec2(0.1, 0.0), 4);
  cmd.data[7] = expectedCrc(0x1120, cmd);
  p.decodeFinCommand(cmd, &chk);
  EXPECT_EQ(chk.reason(), E2EReason::kCrc);
  cmd.data[7] = expectedCrc(0x1110, cmd);
  p.decodeFinCommand(cmd, &chk);
  EXPECT_EQ(chk.reason(), E2EReason::kOk);
  // Without the data ID (the old CRC over bytes 0..6 only) the frame is rejected too.
  cmd.data[7] =
      bitwiseCrc8({cmd.data[0], cmd.data[1], cmd.data[2], cmd.data[3], cmd.data[4], cmd.data[5], cmd.data[6]});
  p.decodeFinCommand(cmd, &chk);
  EXPECT_EQ(chk.reason(), E2EReason::kCrc);
}

TEST(E2EFrame, EachStaticReason) {
  const CanProtocol p(projectDbc());
  FrameCheck chk;
  CanFrame f = p.encodeFinCommand(Vec2(0.1, 0.0), 1);
  p.decodeFinCommand(f, &chk);
  EXPECT_EQ(chk.reason(), E2EReason::kOk);
  CanFrame shorter = f;
  shorter.dlc = 7;
  p.decodeFinCommand(shorter, &chk);
  EXPECT_EQ(chk.reason(), E2EReason::kDlc);
  CanFrame rtr = f;
  rtr.rtr = true;
  p.decodeFinCommand(rtr, &chk);
  EXPECT_EQ(chk.reason(), E2EReason::kDlc);
  CanFrame flipped = f;
  flipped.data[2] ^= 0x04;
  p.decodeFinCommand(flipped, &chk);
  EXPECT_EQ(chk.reason(), E2EReason::kCrc);
  // raw 0x7FFF = 3.2767 rad with a valid CRC: beyond the DBC's [-1, 1]
  CanFrame wild = f;
  wild.data[0] = 0xFF;
  wild.data[1] = 0x7F;
  wild.data[7] = expectedCrc(0x1110, wild);
  p.decodeFinCommand(wild, &chk);
  EXPECT_TRUE(chk.crc_ok);
  EXPECT_EQ(chk.reason(), E2EReason::kRange);
  // ACT_FB.CmdRejectReason (4 bits, [0|7]): 8..15 are out of range
  CanFrame fb = feedbackFrame(p, 0.0, 0);
  fb.data[5] |= 0x80;
  fb.data[7] = expectedCrc(0x1120, fb);
  p.decodeFeedback(fb, &chk);
  EXPECT_EQ(chk.reason(), E2EReason::kRange);
}

// Every bit no DBC signal covers, set alone and sealed with a valid CRC, is a reserved-bit rejection;
// every other bit is a signal's. FIN_CMD: 33..47 and 52..55; ACT_FB: 39 and 52..55.
TEST(E2EFrame, EveryReservedBitIsRejected) {
  const CanProtocol p(projectDbc());
  auto reserved = [](int lo, int hi, std::vector<int> more = {}) {
    std::vector<int> v;
    for (int b = lo; b <= hi; ++b) v.push_back(b);
    v.insert(v.end(), more.begin(), more.end());
    return v;
  };
  const std::vector<int> cmd_reserved = reserved(33, 47, {52, 53, 54, 55});
  const std::vector<int> fb_reserved = {39, 52, 53, 54, 55};
  int cmd_hits = 0, fb_hits = 0;
  for (int bit = 0; bit < 56; ++bit) {
    CanFrame c = p.encodeFinCommand(Vec2::Zero(), 0);
    c.data[bit / 8] ^= static_cast<uint8_t>(1U << (bit % 8));
    c.data[7] = expectedCrc(0x1110, c);
    FrameCheck chk;
    p.decodeFinCommand(c, &chk);
    const bool is_reserved = std::find(cmd_reserved.begin(), cmd_reserved.end(), bit) != cmd_reserved.end();
    EXPECT_EQ(chk.reason() == E2EReason::kReserved, is_reserved) << "FIN_CMD bit " << bit;
    cmd_hits += chk.reason() == E2EReason::kReserved;
    CanFrame f = feedbackFrame(p, 0.0, 0);
    f.data[bit / 8] ^= static_cast<uint8_t>(1U << (bit % 8));
    f.data[7] = expectedCrc(0x1120, f);
    p.decodeFeedback(f, &chk);
    const bool fb_is_reserved = std::find(fb_reserved.begin(), fb_reserved.end(), bit) != fb_reserved.end();
    EXPECT_EQ(chk.reason() == E2EReason::kReserved, fb_is_reserved) << "ACT_FB bit " << bit;
    fb_hits += chk.reason() == E2EReason::kReserved;
  }
  EXPECT_EQ(cmd_hits, 19);
  EXPECT_EQ(fb_hits, 5);
}

TEST(E2ECounter, InSequenceAcrossTheWrapAround) {
  E2ECounterCheck c;
  for (int k = 0; k < 40; ++k) EXPECT_EQ(c.check(static_cast<uint8_t>((k + 13) & 0x0F)), E2EReason::kOk) << k;
  EXPECT_EQ(c.check(static_cast<uint8_t>((40 + 13) & 0x0F)), E2EReason::kOk);
}

TEST(E2ECounter, RepeatedStaleAndSkippedAreRejectedAndDoNotMoveTheReference) {
  E2ECounterCheck c;                             // max_delta 2, resync 3
  EXPECT_EQ(c.check(14), E2EReason::kOk);        // first frame: the reference
  EXPECT_EQ(c.check(14), E2EReason::kRepeated);  // delta 0
  EXPECT_EQ(c.check(13), E2EReason::kStale);     // delta 15: one behind
  EXPECT_EQ(c.check(7), E2EReason::kStale);      // delta 9
  EXPECT_EQ(c.check(6), E2EReason::kSkipped);    // delta 8
  EXPECT_EQ(c.check(1), E2EReason::kSkipped);    // delta 3 > max_delta
  EXPECT_EQ(*c.reference(), 14);
  EXPECT_EQ(c.check(0), E2EReason::kOk);  // delta 2 across the wrap: accepted, one lost
  EXPECT_EQ(c.lastLost(), 1);
  EXPECT_EQ(c.check(1), E2EReason::kOk);
  EXPECT_EQ(c.lastLost(), 0);
}

TEST(E2ECounter, MaxDeltaIsConfigurable) {
  E2ECounterCheck c(E2EConfig{4, 3});
  EXPECT_EQ(c.check(0), E2EReason::kOk);
  EXPECT_EQ(c.check(4), E2EReason::kOk);  // delta 4: three lost
  EXPECT_EQ(c.lastLost(), 3);
  EXPECT_EQ(c.check(9), E2EReason::kSkipped);
  E2ECounterCheck strict(E2EConfig{1, 2});
  EXPECT_EQ(strict.check(0), E2EReason::kOk);
  EXPECT_EQ(strict.check(2), E2EReason::kSkipped);
}

// A restarted sender is accepted again after resync_frames consecutive frames in sequence with each
// other; single stale frames between good ones never resynchronise.
TEST(E2ECounter, ResynchronisesAfterNFramesOfANewSequenceOnly) {
  E2ECounterCheck c;  // resync 3
  for (uint8_t k = 0; k < 10; ++k) ASSERT_EQ(c.check(k), E2EReason::kOk);
  EXPECT_EQ(c.check(0), E2EReason::kSkipped);  // the sender restarted at 0: delta 7 from 9
  EXPECT_EQ(c.check(1), E2EReason::kSkipped);  // delta 8; second of the new sequence
  EXPECT_EQ(c.check(1), E2EReason::kSkipped);  // repeated within it: neither breaks nor extends the chain
  EXPECT_EQ(c.check(2), E2EReason::kOk);       // third of the new sequence (delta 9): resynchronised
  EXPECT_TRUE(c.lastWasResync());
  EXPECT_EQ(c.check(3), E2EReason::kOk);
  EXPECT_FALSE(c.lastWasResync());
  // Replayed old frames (three behind) interleaved with the live sequence: rejected every time.
  uint8_t live = 4;
  for (int k = 0; k < 40; ++k) {
    EXPECT_EQ(c.check(static_cast<uint8_t>((live - 4) & 0x0F)), E2EReason::kStale) << k;
    EXPECT_EQ(c.check(live), E2EReason::kOk) << k;
    live = (live + 1) & 0x0F;
  }
  // Two out-of-sequence frames are not enough; an accepted frame breaks the chain.
  EXPECT_EQ(c.check(static_cast<uint8_t>((live + 5) & 0x0F)), E2EReason::kSkipped);
  EXPECT_EQ(c.check(static_cast<uint8_t>((live + 6) & 0x0F)), E2EReason::kSkipped);
  EXPECT_EQ(c.check(live), E2EReason::kOk);
  EXPECT_EQ(c.check(static_cast<uint8_t>((live + 7) & 0x0F)), E2EReason::kSkipped);
  c.reset();
  EXPECT_EQ(c.check(9), E2EReason::kOk);  // no reference: the next frame starts one
}

TEST(E2EReport, FirstRejectionAtOnceThenAtMostOncePerPeriodWithTheCount) {
  RejectionReporter r(1.0);
  auto l1 = r.onReject(10.0, "CAN ACT_FB", E2EReason::kStale, 1);
  ASSERT_TRUE(l1);
  EXPECT_EQ(*l1, "CAN ACT_FB rejected (stale); 1 rejected so far");
  EXPECT_FALSE(r.onReject(10.2, "CAN ACT_FB", E2EReason::kCrc, 2));
  EXPECT_FALSE(r.onReject(10.9, "CAN ACT_FB", E2EReason::kCrc, 3));
  auto l2 = r.onReject(11.1, "CAN ACT_FB", E2EReason::kRange, 4);
  ASSERT_TRUE(l2);
  EXPECT_EQ(*l2, "CAN ACT_FB rejected (range); 4 rejected so far, 2 since the last report");
}

namespace {
struct Rig {
  FakeClock clock;
  FakeBus bus;
  std::unique_ptr<GatewayCanLink> link;
  Rig() {
    CanLinkConfig c;
    c.enabled = true;
    c.dbc_path = std::string(SCV_CONFIG_DIR) + "/can/supercav.dbc";
    c.heartbeat_period_s = 0.1;
    bus.clock = &clock;
    link = std::make_unique<GatewayCanLink>(c, "", std::make_unique<FakeCanSocket>(bus), &clock);
  }
};
}  // namespace

// The gateway: a rejected ACT_FB is never the latest feedback (the last accepted one stays), each
// reason is counted, the heartbeat's RxErrors includes them, one report line is produced.
TEST(E2EGateway, RejectedFeedbackIsNeverUsedAndCountedPerReason) {
  Rig r;
  const CanProtocol& p = r.link->protocol();
  CanFrame wild = feedbackFrame(p, 0.0, 2);
  wild.data[0] = 0xFF;
  wild.data[1] = 0x7F;  // 3.28 rad
  wild.data[7] = expectedCrc(0x1120, wild);
  CanFrame reserved = feedbackFrame(p, 0.9, 2);
  reserved.data[6] |= 0x10;  // bit 52
  reserved.data[7] = expectedCrc(0x1120, reserved);
  CanFrame other_id = p.encodeFinCommand(Vec2(0.5, 0.0), 2);  // a FIN_CMD payload under ACT_FB's id
  other_id.id = p.feedbackId();
  CanFrame short_fb = feedbackFrame(p, 0.9, 2);
  short_fb.dlc = 4;
  r.bus.rx = {{0, feedbackFrame(p, 0.10, 0)},
              {0, feedbackFrame(p, 0.11, 1)},
              {0, feedbackFrame(p, 0.9, 1)},  // repeated
              {0, feedbackFrame(p, 0.9, 0)},  // stale
              {0, feedbackFrame(p, 0.9, 5)},  // skipped
              {0, wild},
              {0, reserved},
              {0, other_id},
              {0, short_fb},
              {0, feedbackFrame(p, 0.12, 2)}};
  const CanPollResult pr = r.link->poll();
  ASSERT_EQ(pr.feedback.size(), 9u);  // the short one is not decoded
  const std::vector<E2EReason> want = {E2EReason::kOk,       E2EReason::kOk,      E2EReason::kRepeated,
                                       E2EReason::kStale,    E2EReason::kSkipped, E2EReason::kRange,
                                       E2EReason::kReserved, E2EReason::kCrc,     E2EReason::kOk};
  for (size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(pr.feedback[i].reason, want[i]) << i;
    EXPECT_EQ(pr.feedback[i].usable(), want[i] == E2EReason::kOk) << i;
  }
  ASSERT_TRUE(r.link->latestFeedback());
  EXPECT_NEAR(r.link->latestFeedback()->values.measured[0], 0.12, 0.5e-4);
  const CanLinkStats& s = r.link->stats();
  EXPECT_EQ(s.rx_rejected, 7u);
  EXPECT_EQ(s.rx_rejected_dlc, 1u);
  EXPECT_EQ(s.rx_rejected_crc, 1u);
  EXPECT_EQ(s.rx_rejected_reserved, 1u);
  EXPECT_EQ(s.rx_rejected_range, 1u);
  EXPECT_EQ(s.rx_rejected_repeated, 1u);
  EXPECT_EQ(s.rx_rejected_stale, 1u);
  EXPECT_EQ(s.rx_rejected_skipped, 1u);
  EXPECT_EQ(s.rx_out_of_range, 1u);
  EXPECT_EQ(s.rx_crc_errors, 1u);
  const std::string j = statsJson(s);
  for (const char* k : {"\"rx_rejected\": 7", "\"rx_rejected_dlc\": 1", "\"rx_rejected_crc\": 1",
                        "\"rx_rejected_reserved\": 1", "\"rx_rejected_range\": 1", "\"rx_rejected_repeated\": 1",
                        "\"rx_rejected_stale\": 1", "\"rx_rejected_skipped\": 1", "\"rx_resyncs\": 0"})
    EXPECT_NE(j.find(k), std::string::npos) << k << " in " << j;
  // One report line at once, the rest rate-limited.
  const auto reports = r.link->takeReports();
  ASSERT_EQ(reports.size(), 1u);
  EXPECT_EQ(reports[0], "CAN ACT_FB rejected (repeated); 1 rejected so far; the last accepted feedback is kept");
  EXPECT_TRUE(r.link->takeReports().empty());
  // The heartbeat says degraded and counts them in RxErrors.
  r.link->sendFinCommand(0.0, Vec2::Zero());
  ASSERT_EQ(r.bus.sent.back().id, 0x710u);
  FrameCheck chk;
  const Heartbeat hb = p.decodeHeartbeat(r.bus.sent.back(), &chk);
  EXPECT_EQ(hb.state, 2);
  EXPECT_GE(hb.rx_errors, 6u);  // dlc, crc, reserved, range, repeated and stale/skipped (counter errors)
}

// Lockstep: a rejected answer that echoes this very command's counter (a replayed frame, a range
// violation) is not taken: the link keeps waiting and, without a good one, times out (the gateway
// then holds the last applied state).
TEST(E2EGateway, AwaitCommandAnswerIgnoresRejectedAnswers) {
  Rig r;
  const CanProtocol& p = r.link->protocol();
  auto answer = [&](double pos, uint8_t echo, uint8_t counter) {
    ActuatorFeedbackValues v;
    v.measured = Vec2(pos, 0);
    v.cmd_counter_echo = echo;
    v.counter = counter;
    return p.encodeFeedback(v);
  };
  r.link->sendFinCommand(0, Vec2(0.1, 0));  // counter 0
  r.bus.rx = {{0, answer(0.1, 0, 0)}};
  ASSERT_TRUE(r.link->awaitCommandAnswer(0.05));
  r.link->sendFinCommand(0.008, Vec2(0.2, 0));  // counter 1
  r.bus.rx = {{0, answer(0.7, 1, 0)}};          // echoes 1, but its own counter repeats: rejected
  EXPECT_FALSE(r.link->awaitCommandAnswer(0.05));
  EXPECT_EQ(r.link->stats().feedback_timeouts, 1u);
  EXPECT_NEAR(r.link->latestFeedback()->values.measured[0], 0.1, 0.5e-4);
  r.link->sendFinCommand(0.016, Vec2(0.2, 0));  // counter 2
  r.bus.rx = {{0, answer(0.2, 2, 1)}};
  auto fb = r.link->awaitCommandAnswer(0.05);
  ASSERT_TRUE(fb);
  EXPECT_NEAR(fb->values.measured[0], 0.2, 0.5e-4);
}

// The servo's rejections as its answers report them (CmdRejected, CmdRejectReason) are counted per
// reason in the gateway's stats, from accepted feedback only.
TEST(E2EGateway, RejectionsReportedByTheServoAreCountedPerReason) {
  Rig r;
  const CanProtocol& p = r.link->protocol();
  auto answer = [&](uint8_t counter, bool rejected, E2EReason why) {
    ActuatorFeedbackValues v;
    v.counter = counter;
    v.status.cmd_rejected = rejected;
    v.cmd_reject_reason = why;
    return p.encodeFeedback(v);
  };
  CanFrame corrupt = answer(3, true, E2EReason::kRange);
  corrupt.data[0] ^= 0x01;  // not accepted itself: not counted
  r.bus.rx = {{0, answer(0, false, E2EReason::kOk)},      {0, answer(1, true, E2EReason::kStale)},
              {0, answer(2, true, E2EReason::kStale)},    {0, corrupt},
              {0, answer(3, true, E2EReason::kReserved)}, {0, answer(4, false, E2EReason::kOk)}};
  r.link->poll();
  const CanLinkStats& s = r.link->stats();
  EXPECT_EQ(s.servo_rejected, 3u);
  EXPECT_EQ(s.servo_rejected_by_reason[static_cast<int>(E2EReason::kStale)], 2u);
  EXPECT_EQ(s.servo_rejected_by_reason[static_cast<int>(E2EReason::kReserved)], 1u);
  const std::string j = statsJson(s);
  for (const char* k : {"\"servo_rejected\": 3", "\"servo_rejected_stale\": 2", "\"servo_rejected_reserved\": 1",
                        "\"servo_rejected_range\": 0"})
    EXPECT_NE(j.find(k), std::string::npos) << k << " in " << j;
  const auto reports = r.link->takeReports();
  ASSERT_EQ(reports.size(), 2u);  // the servo's first report, the corrupt frame's own rejection
  EXPECT_EQ(
      reports[0],
      "CAN FIN_CMD (reported by the servo) rejected (stale); 1 rejected so far; the servo keeps its last accepted "
      "command");
  EXPECT_EQ(reports[1], "CAN ACT_FB rejected (crc); 1 rejected so far; the last accepted feedback is kept");
}

TEST(E2EConfigKeys, ParsedAndCheckedWithFileLineAndKey) {
  const CanLinkConfig c =
      parseCanLinkConfig(YAML::Load("can:\n  e2e: {max_delta_counter: 3, resync_frames: 4}\n")["can"], "s.yaml", "/r");
  EXPECT_EQ(c.e2e.max_delta, 3);
  EXPECT_EQ(c.e2e.resync_frames, 4);
  EXPECT_EQ(CanLinkConfig{}.e2e.max_delta, 2);
  EXPECT_EQ(CanLinkConfig{}.e2e.resync_frames, 3);
  const auto err = [](const std::string& yaml) { return canConfigError(yaml); };
  EXPECT_EQ(err("can:\n  e2e:\n    max_delta_counter: 8\n"),
            "s.yaml:3: can.e2e.max_delta_counter: must be an integer in 1..7");
  EXPECT_EQ(err("can:\n  e2e:\n    resync_frames: 1\n"),
            "s.yaml:3: can.e2e.resync_frames: must be an integer in 2..15");
  EXPECT_EQ(err("can:\n  e2e:\n    max_delta: 2\n"),
            "s.yaml:3: can.e2e.max_delta: unknown key (valid: max_delta_counter, resync_frames)");
  EXPECT_EQ(err("can:\n  e2e: 2\n"), "s.yaml:2: can.e2e: must be a map {max_delta_counter, resync_frames}");
}

// The protocol refuses a DBC without data IDs, or with two messages sharing one.
TEST(E2EConfigKeys, DbcDataIdsAreRequiredAndDistinct) {
  Dbc d = projectDbc();
  d.messages[1].attributes.erase("E2EDataID");
  try {
    CanProtocol p(d);
    FAIL();
  } catch (const CanConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("message ACT_FB needs an E2EDataID attribute"), std::string::npos) << e.what();
  }
  Dbc d2 = projectDbc();
  d2.messages[1].attributes["E2EDataID"] = d2.messages[0].attributes["E2EDataID"];
  try {
    CanProtocol p(d2);
    FAIL();
  } catch (const CanConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("must differ"), std::string::npos) << e.what();
  }
}
