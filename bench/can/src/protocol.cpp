#include "scv/can/protocol.hpp"

#include <algorithm>
#include <cmath>

namespace scv::can {

namespace {

const MessageDef& requireMessage(const Dbc& dbc, const char* name) {
  const MessageDef* m = dbc.findMessage(name);
  if (!m) throw CanConfigError(dbc.file + ": the protocol needs message " + name + ", not defined");
  return *m;
}

void requireSignals(const Dbc& dbc, const MessageDef& m, std::initializer_list<const char*> names) {
  for (const char* n : names)
    if (!m.findSignal(n))
      throw CanConfigError(dbc.file + ":" + std::to_string(m.line) + ": message " + m.name + " needs signal " + n);
  const SignalDef* crc = m.findSignal("Crc8");
  if (crc->length != 8 || !crc->little_endian || crc->is_signed || crc->start_bit % 8 != 0 || crc->factor != 1.0 ||
      crc->offset != 0.0)
    throw CanConfigError(dbc.file + ":" + std::to_string(crc->line) + ": " + m.name +
                         ".Crc8 must be one whole unsigned byte (start multiple of 8, 8|@1+, factor 1, offset 0)");
  const SignalDef* ctr = m.findSignal("AliveCounter");
  if (ctr->length != 4 || ctr->is_signed || ctr->factor != 1.0 || ctr->offset != 0.0)
    throw CanConfigError(dbc.file + ":" + std::to_string(ctr->line) + ": " + m.name + ".AliveCounter must be 4-bit unsigned, factor 1, offset 0");
}

uint8_t crcOf(const MessageDef& m, const CanFrame& f) {
  const int crc_byte = m.findSignal("Crc8")->start_bit / 8;
  uint8_t buf[8];
  size_t n = 0;
  for (int i = 0; i < f.dlc && i < 8; ++i)
    if (i != crc_byte) buf[n++] = f.data[i];
  return crc8SaeJ1850(buf, n);
}

double get(const MessageDef& m, const CanFrame& f, const char* name) { return decodeSignal(f.data.data(), *m.findSignal(name)); }
bool getBit(const MessageDef& m, const CanFrame& f, const char* name) { return get(m, f, name) != 0.0; }

}  // namespace

CanProtocol::CanProtocol(const Dbc& dbc)
    : dbc_(dbc),
      cmd_(requireMessage(dbc, kFinCommandMessage)),
      fb_(requireMessage(dbc, kFeedbackMessage)),
      hb_(requireMessage(dbc, kHeartbeatMessage)) {
  requireSignals(dbc, cmd_.def(), {"FinDeflectionCmd", "CavitatorDeflectionCmd", "CmdSaturated", "AliveCounter", "Crc8"});
  requireSignals(dbc, fb_.def(),
                 {"FinPositionMeas", "CavitatorPositionMeas", "FinTravelLimit", "CavTravelLimit", "FinRateLimit",
                  "CavRateLimit", "CmdTimeout", "CmdRejected", "ServoFault", "CmdCounterEcho", "AliveCounter", "Crc8"});
  requireSignals(dbc, hb_.def(), {"GatewayState", "AliveCounter", "TxDropped", "RxErrors", "Crc8"});
}

const MessageCodec& CanProtocol::codecFor(const CanFrame& f) const {
  if (f.id == cmd_.def().id && f.extended == cmd_.def().extended) return cmd_;
  if (f.id == fb_.def().id && f.extended == fb_.def().extended) return fb_;
  if (f.id == hb_.def().id && f.extended == hb_.def().extended) return hb_;
  throw std::invalid_argument("frame id " + std::to_string(f.id) + " is not a protocol message");
}

void CanProtocol::sealCrc(CanFrame& frame) const {
  const MessageCodec& c = codecFor(frame);
  insertRaw(frame.data.data(), *c.def().findSignal("Crc8"), crcOf(c.def(), frame));
}

FrameCheck CanProtocol::check(const MessageCodec& codec, const CanFrame& frame) const {
  FrameCheck chk;
  const MessageDef& m = codec.def();
  chk.length_ok = !frame.rtr && frame.dlc == m.dlc;
  if (!chk.length_ok) {
    chk.crc_ok = false;
    return chk;
  }
  chk.crc_ok = static_cast<uint8_t>(get(m, frame, "Crc8")) == crcOf(m, frame);
  for (const auto& s : m.signals) {
    const double v = decodeSignal(frame.data.data(), s);
    auto [lo, hi] = physicalRange(s);
    if (v < lo - 1e-9 * std::max(1.0, std::abs(lo)) || v > hi + 1e-9 * std::max(1.0, std::abs(hi))) chk.in_range = false;
  }
  return chk;
}

CanFrame CanProtocol::encodeFinCommand(const Vec2& deflection, uint8_t counter, EncodeFlags* flags) const {
  const MessageDef& m = cmd_.def();
  CanFrame f;
  f.id = m.id;
  f.extended = m.extended;
  f.dlc = static_cast<uint8_t>(m.dlc);
  const EncodedSignal ef = encodeSignal(f.data.data(), *m.findSignal("FinDeflectionCmd"), deflection[0]);
  const EncodedSignal ec = encodeSignal(f.data.data(), *m.findSignal("CavitatorDeflectionCmd"), deflection[1]);
  encodeSignal(f.data.data(), *m.findSignal("CmdSaturated"), (ef.saturated || ec.saturated) ? 1.0 : 0.0);
  encodeSignal(f.data.data(), *m.findSignal("AliveCounter"), counter & 0x0F);
  sealCrc(f);
  if (flags) {
    flags->saturated_f = ef.saturated;
    flags->saturated_c = ec.saturated;
    flags->invalid = ef.invalid || ec.invalid;
  }
  return f;
}

FinCommand CanProtocol::decodeFinCommand(const CanFrame& frame, FrameCheck* chk) const {
  const MessageDef& m = cmd_.def();
  FrameCheck c = check(cmd_, frame);
  if (chk) *chk = c;
  FinCommand out;
  if (!c.length_ok) return out;
  out.deflection = Vec2(get(m, frame, "FinDeflectionCmd"), get(m, frame, "CavitatorDeflectionCmd"));
  out.saturated_flag = getBit(m, frame, "CmdSaturated");
  out.counter = static_cast<uint8_t>(get(m, frame, "AliveCounter"));
  return out;
}

CanFrame CanProtocol::encodeFeedback(const ActuatorFeedbackValues& fb, EncodeFlags* flags) const {
  const MessageDef& m = fb_.def();
  CanFrame f;
  f.id = m.id;
  f.extended = m.extended;
  f.dlc = static_cast<uint8_t>(m.dlc);
  uint8_t* d = f.data.data();
  const EncodedSignal ef = encodeSignal(d, *m.findSignal("FinPositionMeas"), fb.measured[0]);
  const EncodedSignal ec = encodeSignal(d, *m.findSignal("CavitatorPositionMeas"), fb.measured[1]);
  const ServoStatus& s = fb.status;
  encodeSignal(d, *m.findSignal("FinTravelLimit"), s.fin_travel_limit);
  encodeSignal(d, *m.findSignal("CavTravelLimit"), s.cav_travel_limit);
  encodeSignal(d, *m.findSignal("FinRateLimit"), s.fin_rate_limit);
  encodeSignal(d, *m.findSignal("CavRateLimit"), s.cav_rate_limit);
  encodeSignal(d, *m.findSignal("CmdTimeout"), s.cmd_timeout);
  encodeSignal(d, *m.findSignal("CmdRejected"), s.cmd_rejected);
  encodeSignal(d, *m.findSignal("ServoFault"), s.servo_fault);
  encodeSignal(d, *m.findSignal("CmdCounterEcho"), fb.cmd_counter_echo & 0x0F);
  encodeSignal(d, *m.findSignal("AliveCounter"), fb.counter & 0x0F);
  sealCrc(f);
  if (flags) {
    flags->saturated_f = ef.saturated;
    flags->saturated_c = ec.saturated;
    flags->invalid = ef.invalid || ec.invalid;
  }
  return f;
}

ActuatorFeedbackValues CanProtocol::decodeFeedback(const CanFrame& frame, FrameCheck* chk) const {
  const MessageDef& m = fb_.def();
  FrameCheck c = check(fb_, frame);
  if (chk) *chk = c;
  ActuatorFeedbackValues out;
  if (!c.length_ok) return out;
  auto [fmin, fmax] = physicalRange(*m.findSignal("FinPositionMeas"));
  auto [cmin, cmax] = physicalRange(*m.findSignal("CavitatorPositionMeas"));
  // Out-of-range values (a faulty sender) are saturated to the DBC range, and flagged in the check.
  out.measured = Vec2(std::clamp(get(m, frame, "FinPositionMeas"), fmin, fmax),
                      std::clamp(get(m, frame, "CavitatorPositionMeas"), cmin, cmax));
  ServoStatus& s = out.status;
  s.fin_travel_limit = getBit(m, frame, "FinTravelLimit");
  s.cav_travel_limit = getBit(m, frame, "CavTravelLimit");
  s.fin_rate_limit = getBit(m, frame, "FinRateLimit");
  s.cav_rate_limit = getBit(m, frame, "CavRateLimit");
  s.cmd_timeout = getBit(m, frame, "CmdTimeout");
  s.cmd_rejected = getBit(m, frame, "CmdRejected");
  s.servo_fault = getBit(m, frame, "ServoFault");
  out.cmd_counter_echo = static_cast<uint8_t>(get(m, frame, "CmdCounterEcho"));
  out.counter = static_cast<uint8_t>(get(m, frame, "AliveCounter"));
  return out;
}

CanFrame CanProtocol::encodeHeartbeat(const Heartbeat& hb) const {
  const MessageDef& m = hb_.def();
  CanFrame f;
  f.id = m.id;
  f.extended = m.extended;
  f.dlc = static_cast<uint8_t>(m.dlc);
  uint8_t* d = f.data.data();
  encodeSignal(d, *m.findSignal("GatewayState"), hb.state);
  encodeSignal(d, *m.findSignal("AliveCounter"), hb.counter & 0x0F);
  encodeSignal(d, *m.findSignal("TxDropped"), static_cast<double>(hb.tx_dropped));
  encodeSignal(d, *m.findSignal("RxErrors"), static_cast<double>(hb.rx_errors));
  sealCrc(f);
  return f;
}

Heartbeat CanProtocol::decodeHeartbeat(const CanFrame& frame, FrameCheck* chk) const {
  const MessageDef& m = hb_.def();
  FrameCheck c = check(hb_, frame);
  if (chk) *chk = c;
  Heartbeat hb;
  if (!c.length_ok) return hb;
  hb.state = static_cast<int>(get(m, frame, "GatewayState"));
  hb.counter = static_cast<uint8_t>(get(m, frame, "AliveCounter"));
  hb.tx_dropped = static_cast<uint32_t>(get(m, frame, "TxDropped"));
  hb.rx_errors = static_cast<uint32_t>(get(m, frame, "RxErrors"));
  return hb;
}

}  // namespace scv::can
