#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "scv/can/protocol.hpp"

using namespace scv::can;

namespace {
const Dbc& projectDbc() {
  static const Dbc dbc = loadDbc(std::string(SCV_CONFIG_DIR) + "/can/supercav.dbc");
  return dbc;
}
constexpr double kHalfLsb = 0.5e-4;  // the deflections' factor is 1e-4 rad
}  // namespace

TEST(Protocol, FinCommandRoundTripWithinHalfAnLsb) {
  const CanProtocol p(projectDbc());
  for (double f : {0.0, 0.099326, -0.2, -0.613762, 0.99995}) {
    for (double c : {0.0, -0.032135, 0.3}) {
      EncodeFlags flags;
      const CanFrame frame = p.encodeFinCommand(Vec2(f, c), 7, &flags);
      EXPECT_EQ(frame.id, 0x110u);
      EXPECT_EQ(frame.dlc, 8);
      EXPECT_FALSE(flags.saturated_f || flags.saturated_c);
      FrameCheck chk;
      const FinCommand cmd = p.decodeFinCommand(frame, &chk);
      EXPECT_TRUE(chk.ok());
      EXPECT_NEAR(cmd.deflection[0], f, kHalfLsb);
      EXPECT_NEAR(cmd.deflection[1], c, kHalfLsb);
      EXPECT_EQ(cmd.counter, 7);
      EXPECT_FALSE(cmd.saturated_flag);
    }
  }
}

TEST(Protocol, SaturatedCommandIsFlaggedOnTheWire) {
  const CanProtocol p(projectDbc());
  EncodeFlags flags;
  const CanFrame frame = p.encodeFinCommand(Vec2(1.2, -0.1), 0, &flags);
  EXPECT_TRUE(flags.saturated_f);
  EXPECT_FALSE(flags.saturated_c);
  FrameCheck chk;
  const FinCommand cmd = p.decodeFinCommand(frame, &chk);
  EXPECT_TRUE(chk.ok());
  EXPECT_DOUBLE_EQ(cmd.deflection[0], 1.0);
  EXPECT_TRUE(cmd.saturated_flag);
}

TEST(Protocol, CrcIsSaeJ1850OverTheDataIdAndBytesZeroToSix) {
  const CanProtocol p(projectDbc());
  const CanFrame f = p.encodeFinCommand(Vec2(0.1, -0.032), 3);
  // 110#E803C0FE000003 + CRC over FIN_CMD's data ID 0x1110 (10 11) and the seven bytes.
  const uint8_t expected_payload[7] = {0xE8, 0x03, 0xC0, 0xFE, 0x00, 0x00, 0x03};
  for (int i = 0; i < 7; ++i) EXPECT_EQ(f.data[i], expected_payload[i]) << i;
  const uint8_t with_id[9] = {0x10, 0x11, 0xE8, 0x03, 0xC0, 0xFE, 0x00, 0x00, 0x03};
  EXPECT_EQ(f.data[7], crc8SaeJ1850(with_id, 9));
  EXPECT_EQ(f.data[7], 0x0C);  // as docs/can.md's example 110#E803C0FE0000030C
}

TEST(Protocol, EverySingleBitFlipIsDetected) {
  const CanProtocol p(projectDbc());
  ActuatorFeedbackValues v;
  v.measured = Vec2(0.05, -0.01);
  v.status.fin_rate_limit = true;
  v.counter = 9;
  const CanFrame good = p.encodeFeedback(v);
  for (int bit = 0; bit < 64; ++bit) {
    CanFrame bad = good;
    bad.data[bit / 8] ^= static_cast<uint8_t>(1U << (bit % 8));
    FrameCheck chk;
    p.decodeFeedback(bad, &chk);
    EXPECT_FALSE(chk.crc_ok) << "bit " << bit;
  }
}

TEST(Protocol, FeedbackStatusBitsAndRange) {
  const CanProtocol p(projectDbc());
  ActuatorFeedbackValues v;
  v.measured = Vec2(-0.3, 0.2);
  v.status.cav_travel_limit = true;
  v.status.cmd_timeout = true;
  v.status.servo_fault = true;
  v.counter = 15;
  v.cmd_counter_echo = 9;
  FrameCheck chk;
  const ActuatorFeedbackValues d = p.decodeFeedback(p.encodeFeedback(v), &chk);
  EXPECT_TRUE(chk.ok());
  EXPECT_NEAR(d.measured[0], -0.3, kHalfLsb);
  EXPECT_NEAR(d.measured[1], 0.2, kHalfLsb);
  EXPECT_FALSE(d.status.fin_travel_limit);
  EXPECT_TRUE(d.status.cav_travel_limit);
  EXPECT_FALSE(d.status.fin_rate_limit);
  EXPECT_FALSE(d.status.cmd_rejected);
  EXPECT_TRUE(d.status.cmd_timeout);
  EXPECT_TRUE(d.status.servo_fault);
  EXPECT_EQ(d.counter, 15);
  EXPECT_EQ(d.cmd_counter_echo, 9);

  // A sender writing a raw value beyond the DBC range (2.0 rad): flagged, saturated to the range.
  CanFrame wild = p.encodeFeedback(v);
  wild.data[0] = 0x20;  // raw 20000 = 0x4E20
  wild.data[1] = 0x4E;
  p.sealCrc(wild);
  const ActuatorFeedbackValues w = p.decodeFeedback(wild, &chk);
  EXPECT_TRUE(chk.crc_ok);
  EXPECT_FALSE(chk.in_range);
  EXPECT_EQ(chk.reason(), E2EReason::kRange);
  EXPECT_DOUBLE_EQ(w.measured[0], 1.0);
}

TEST(Protocol, WrongLengthAndRtrAreMalformed) {
  const CanProtocol p(projectDbc());
  CanFrame f = p.encodeFeedback({});
  f.dlc = 7;
  FrameCheck chk;
  p.decodeFeedback(f, &chk);
  EXPECT_FALSE(chk.length_ok);
  f.dlc = 8;
  f.rtr = true;
  p.decodeFeedback(f, &chk);
  EXPECT_FALSE(chk.length_ok);
}

TEST(Protocol, HeartbeatRoundTripSaturatesCounters) {
  const CanProtocol p(projectDbc());
  Heartbeat hb;
  hb.state = 2;
  hb.counter = 4;
  hb.tx_dropped = 70000;  // beyond the 16-bit signal: saturates at 65535
  hb.rx_errors = 12;
  FrameCheck chk;
  const Heartbeat d = p.decodeHeartbeat(p.encodeHeartbeat(hb), &chk);
  EXPECT_TRUE(chk.crc_ok);
  EXPECT_EQ(d.state, 2);
  EXPECT_EQ(d.counter, 4);
  EXPECT_EQ(d.tx_dropped, 65535u);
  EXPECT_EQ(d.rx_errors, 12u);
  EXPECT_EQ(p.heartbeatId(), 0x710u);
}

TEST(Protocol, CounterSequenceWrapsAtSixteen) {
  EXPECT_TRUE(counterInSequence(14, 15));
  EXPECT_TRUE(counterInSequence(15, 0));
  EXPECT_FALSE(counterInSequence(15, 15));  // repeated: frozen sender
  EXPECT_FALSE(counterInSequence(3, 5));    // one lost
}

TEST(Protocol, MissingMessageOrBadCrcSignalIsAConfigError) {
  Dbc d = projectDbc();
  d.messages.erase(d.messages.begin() + 2);
  try {
    CanProtocol p(d);
    FAIL();
  } catch (const CanConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("needs message GW_HEARTBEAT"), std::string::npos) << e.what();
  }
  Dbc d2 = projectDbc();
  for (auto& s : d2.messages[0].signals)
    if (s.name == "Crc8") s.start_bit = 57;
  EXPECT_THROW(CanProtocol{d2}, CanConfigError);
}

// Every payload byte of the feedback and heartbeat frames against the DBC layout worked out by hand
// (supercav.dbc: little-endian signals, deflections 16 bit signed at 1e-4 rad, status bits 32..38,
// CmdCounterEcho 40|4, AliveCounter 48|4; heartbeat GatewayState 0|4, AliveCounter 8|4, TxDropped
// 16|16, RxErrors 32|16), the CRC over bytes 0..6; and back.
TEST(Protocol, FeedbackAndHeartbeatBytesFollowTheDbcLayout) {
  const CanProtocol p(projectDbc());
  ActuatorFeedbackValues v;
  v.measured = Vec2(0.05, -0.01);  // raw 500 = 0x01F4, -100 = 0xFF9C
  v.status.fin_travel_limit = true;
  v.status.cav_rate_limit = true;
  v.status.servo_fault = true;  // bits 32, 35, 38: 0x49
  v.cmd_counter_echo = 0x1A;    // 4 bits: 0xA
  v.counter = 0x15;             // 4 bits: 0x5
  const CanFrame fb = p.encodeFeedback(v);
  const uint8_t fb_payload[7] = {0xF4, 0x01, 0x9C, 0xFF, 0x49, 0x0A, 0x05};
  EXPECT_EQ(fb.id, 0x210u);
  EXPECT_EQ(fb.dlc, 8);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(fb.data[i], fb_payload[i]) << "feedback byte " << i;
  EXPECT_EQ(fb.data[7], e2eCrc(0x1120, fb_payload, 7));
  FrameCheck chk;
  const ActuatorFeedbackValues d = p.decodeFeedback(fb, &chk);
  EXPECT_TRUE(chk.ok());
  EXPECT_DOUBLE_EQ(d.measured[0], 0.05);
  EXPECT_DOUBLE_EQ(d.measured[1], -0.01);
  EXPECT_TRUE(d.status.fin_travel_limit && d.status.cav_rate_limit && d.status.servo_fault);
  EXPECT_FALSE(d.status.cav_travel_limit || d.status.fin_rate_limit || d.status.cmd_timeout || d.status.cmd_rejected);
  EXPECT_EQ(d.cmd_counter_echo, 0xA);
  EXPECT_EQ(d.counter, 0x5);

  Heartbeat hb;
  hb.state = 2;
  hb.counter = 9;
  hb.tx_dropped = 70000;  // saturates: 0xFFFF
  hb.rx_errors = 0x1234;
  const CanFrame hf = p.encodeHeartbeat(hb);
  const uint8_t hb_payload[7] = {0x02, 0x09, 0xFF, 0xFF, 0x34, 0x12, 0x00};
  EXPECT_EQ(hf.id, 0x710u);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(hf.data[i], hb_payload[i]) << "heartbeat byte " << i;
  EXPECT_EQ(hf.data[7], e2eCrc(0x1170, hb_payload, 7));
}

// A non-finite deflection is flagged invalid (the caller must not send the frame), on either channel
// and in the feedback too; the other channel is still encoded.
TEST(Protocol, NonFiniteDeflectionIsFlaggedInvalid) {
  const CanProtocol p(projectDbc());
  EncodeFlags flags;
  CanFrame f = p.encodeFinCommand(Vec2(0.1, std::nan("")), 1, &flags);
  EXPECT_TRUE(flags.invalid);
  EXPECT_FALSE(flags.saturated_f);
  FrameCheck chk;
  EXPECT_NEAR(p.decodeFinCommand(f, &chk).deflection[0], 0.1, kHalfLsb);
  p.encodeFinCommand(Vec2(std::numeric_limits<double>::infinity(), 0.0), 1, &flags);
  EXPECT_TRUE(flags.invalid);
  p.encodeFinCommand(Vec2(0.0, 0.0), 1, &flags);
  EXPECT_FALSE(flags.invalid);
  ActuatorFeedbackValues v;
  v.measured = Vec2(std::nan(""), 0.0);
  p.encodeFeedback(v, &flags);
  EXPECT_TRUE(flags.invalid);
  v.measured = Vec2(0.0, 1.5);
  p.encodeFeedback(v, &flags);
  EXPECT_FALSE(flags.invalid);
  EXPECT_TRUE(flags.saturated_c);
  EXPECT_FALSE(flags.saturated_f);
}
