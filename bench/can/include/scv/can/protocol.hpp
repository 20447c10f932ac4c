#pragma once
// The bench's fin-servo protocol on top of the DBC: fin command (gateway -> servo), actuator
// feedback (servo -> gateway) and gateway heartbeat. Message and signal names are fixed here; ids,
// layout and scaling come from the DBC. Every frame carries a 4-bit AliveCounter and a Crc8 byte:
// CRC-8 SAE J1850 over the message's 16-bit E2EDataID (DBC attribute; low byte, then high byte; not
// transmitted) and then all other data bytes in order (end-to-end protection, e2e.hpp).
#include <Eigen/Dense>
#include <cstdint>
#include <string>

#include "scv/can/codec.hpp"
#include "scv/can/dbc.hpp"
#include "scv/can/e2e.hpp"
#include "scv/can/frame.hpp"

namespace scv::can {

using Vec2 = Eigen::Vector2d;  // [delta_f, delta_c], rad (same type as scv::model::Vec2)

inline constexpr const char* kFinCommandMessage = "FIN_CMD";
inline constexpr const char* kFeedbackMessage = "ACT_FB";
inline constexpr const char* kHeartbeatMessage = "GW_HEARTBEAT";

struct FinCommand {
  Vec2 deflection = Vec2::Zero();  // rad, as encoded (after saturation and quantisation)
  bool saturated_flag = false;     // CmdSaturated signal
  uint8_t counter = 0;
};

struct ServoStatus {
  bool fin_travel_limit = false, cav_travel_limit = false;
  bool fin_rate_limit = false, cav_rate_limit = false;
  bool cmd_timeout = false, cmd_rejected = false, servo_fault = false;
};

struct ActuatorFeedbackValues {
  Vec2 measured = Vec2::Zero();  // rad
  ServoStatus status;
  uint8_t counter = 0;
  uint8_t cmd_counter_echo = 0;                  // AliveCounter of the last valid FIN_CMD the servo applied
  E2EReason cmd_reject_reason = E2EReason::kOk;  // why the servo rejected the last rejected command
};

struct Heartbeat {
  int state = 0;  // 0 init, 1 running, 2 degraded
  uint8_t counter = 0;
  uint32_t tx_dropped = 0;  // saturates at the signal maximum
  uint32_t rx_errors = 0;
  uint32_t rx_overflow = 0;  // frames dropped on the receive socket (SO_RXQ_OVFL); saturates
};

// What a received frame's checks found (checks 1-4 of e2e.hpp; the counter is the receiver's).
struct FrameCheck {
  bool length_ok = true;    // dlc equals the DBC's and the frame is not RTR
  bool crc_ok = true;       // Crc8 matches (over the data ID and the other bytes)
  bool reserved_ok = true;  // every bit no signal covers is 0
  bool in_range = true;     // every decoded value inside the DBC's [min, max]
  bool ok() const { return length_ok && crc_ok && reserved_ok && in_range; }
  // The first failing check, in the order above (kOk when all pass).
  E2EReason reason() const {
    return !length_ok     ? E2EReason::kDlc
           : !crc_ok      ? E2EReason::kCrc
           : !reserved_ok ? E2EReason::kReserved
           : !in_range    ? E2EReason::kRange
                          : E2EReason::kOk;
  }
};

struct EncodeFlags {
  bool saturated_f = false, saturated_c = false;
  bool invalid = false;  // a NaN/Inf input (the caller must not send such a frame)
};

class CanProtocol {
 public:
  // Throws CanConfigError (naming the DBC file) if a message or signal the protocol needs is missing
  // or if a Crc8/AliveCounter signal has the wrong shape.
  explicit CanProtocol(const Dbc& dbc);

  uint32_t finCommandId() const { return cmd_.def().id; }
  uint32_t feedbackId() const { return fb_.def().id; }
  uint32_t heartbeatId() const { return hb_.def().id; }
  const Dbc& dbc() const { return dbc_; }
  // The messages' E2EDataID (DBC attribute), folded into their Crc8.
  uint16_t finCommandDataId() const { return cmd_id_; }
  uint16_t feedbackDataId() const { return fb_id_; }
  uint16_t heartbeatDataId() const { return hb_id_; }

  CanFrame encodeFinCommand(const Vec2& deflection, uint8_t counter, EncodeFlags* flags = nullptr) const;
  FinCommand decodeFinCommand(const CanFrame& frame, FrameCheck* check) const;

  CanFrame encodeFeedback(const ActuatorFeedbackValues& fb, EncodeFlags* flags = nullptr) const;
  ActuatorFeedbackValues decodeFeedback(const CanFrame& frame, FrameCheck* check) const;

  CanFrame encodeHeartbeat(const Heartbeat& hb) const;
  Heartbeat decodeHeartbeat(const CanFrame& frame, FrameCheck* check) const;

  // Recomputes and stores the Crc8 of a frame of one of the three messages (for tests and tools).
  void sealCrc(CanFrame& frame) const;

 private:
  const MessageCodec& codecFor(const CanFrame& f) const;
  FrameCheck check(const MessageCodec& codec, const CanFrame& frame) const;

  uint16_t dataIdOf(const MessageCodec& c) const;

  Dbc dbc_;
  MessageCodec cmd_, fb_, hb_;
  uint16_t cmd_id_ = 0, fb_id_ = 0, hb_id_ = 0;
  uint64_t cmd_reserved_ = 0, fb_reserved_ = 0, hb_reserved_ = 0;  // reserved bits (bit i = byte i/8, bit i%8)
};

// The CRC of the protocol: CRC-8 SAE J1850 over data_id (low, high byte) then `n` bytes.
uint8_t e2eCrc(uint16_t data_id, const uint8_t* bytes, size_t n);

// Counter continuity: a frame is in sequence if its counter is the previous one + 1 (mod 16).
inline bool counterInSequence(uint8_t previous, uint8_t current) { return current == ((previous + 1) & 0x0F); }

}  // namespace scv::can
