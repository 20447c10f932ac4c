#include "scv/can/protocol.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace scv::can {

namespace {

const MessageDef& requireMessage(const Dbc& dbc, const char* name) {
  const MessageDef* m = dbc.findMessage(name);
  if (!m) throw CanConfigError(dbc.file + ": the protocol needs message " + name + ", not defined");
  return *m;
}

void requireSignals(const Dbc& dbc, const MessageDef& m, const std::vector<const char*>& names) {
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
    throw CanConfigError(dbc.file + ":" + std::to_string(ctr->line) + ": " + m.name +
                         ".AliveCounter must be 4-bit unsigned, factor 1, offset 0");
}

uint8_t crcOf(const MessageDef& m, uint16_t data_id, const CanFrame& f) {
  const int crc_byte = m.findSignal("Crc8")->start_bit / 8;
  uint8_t buf[8];
  size_t n = 0;
  for (int i = 0; i < f.dlc && i < 8; ++i)
    if (i != crc_byte) buf[n++] = f.data[i];
  return e2eCrc(data_id, buf, n);
}

uint16_t requireDataId(const Dbc& dbc, const MessageDef& m) {
  const std::optional<double> id = m.attribute("E2EDataID");
  if (!id)
    throw CanConfigError(dbc.file + ":" + std::to_string(m.line) + ": message " + m.name +
                         " needs an E2EDataID attribute (BA_ \"E2EDataID\" BO_ " + std::to_string(m.id) +
                         " <0..65535>;)");
  return static_cast<uint16_t>(*id);
}

// Bits of the frame that no signal covers (bit b of byte i is bit 8 i + b).
uint64_t reservedBits(const MessageDef& m) {
  uint64_t used = 0;
  for (const auto& s : m.signals) {
    int pos = s.start_bit;
    for (int i = 0; i < s.length; ++i) {
      used |= uint64_t{1} << pos;
      pos = s.little_endian ? pos + 1 : ((pos % 8 == 0) ? pos + 15 : pos - 1);
    }
  }
  const uint64_t frame = m.dlc >= 8 ? ~uint64_t{0} : ((uint64_t{1} << (8 * m.dlc)) - 1);
  return frame & ~used;
}

double get(const MessageDef& m, const CanFrame& f, const char* name) {
  return decodeSignal(f.data.data(), *m.findSignal(name));
}

// ---- the three messages as tables: each signal and the member of the values struct it carries.
// One encoder and one decoder walk a table; the protocol's checks (length, CRC, range) and the
// Crc8/AliveCounter conventions are shared by all three messages.

// What encoding the deflection channels found so far (CmdSaturated is derived from it).
struct EncodeState {
  EncodedSignal deflection[2];
};

template <class Values>
struct SignalField {
  const char* signal;
  // the physical value to encode (state: the deflection channels already encoded, table order)
  double (*encoded)(const Values&, const EncodeState&);
  // stores a decoded physical value (sig: its definition, e.g. for the range)
  void (*decoded)(Values&, double, const SignalDef&);
  int deflection = -1;  // 0 / 1: a deflection channel, whose saturation and invalidity are reported
};

double bit(bool b) { return b ? 1.0 : 0.0; }
double counter4(uint8_t c) { return c & 0x0F; }

// FIN_CMD: FinCommand (the deflections are the encoder's input, the rest of the struct is decoded)
const std::vector<SignalField<FinCommand>>& finCommandFields() {
  static const std::vector<SignalField<FinCommand>> t = {
      {"FinDeflectionCmd", [](const FinCommand& v, const EncodeState&) { return v.deflection[0]; },
       [](FinCommand& v, double x, const SignalDef&) { v.deflection[0] = x; }, 0},
      {"CavitatorDeflectionCmd", [](const FinCommand& v, const EncodeState&) { return v.deflection[1]; },
       [](FinCommand& v, double x, const SignalDef&) { v.deflection[1] = x; }, 1},
      // set when either deflection was saturated on encoding
      {"CmdSaturated",
       [](const FinCommand&, const EncodeState& s) {
         return bit(s.deflection[0].saturated || s.deflection[1].saturated);
       },
       [](FinCommand& v, double x, const SignalDef&) { v.saturated_flag = x != 0.0; }},
      {"AliveCounter", [](const FinCommand& v, const EncodeState&) { return counter4(v.counter); },
       [](FinCommand& v, double x, const SignalDef&) { v.counter = static_cast<uint8_t>(x); }},
  };
  return t;
}

// ACT_FB: ActuatorFeedbackValues. Out-of-range positions (a faulty sender) are saturated to the
// DBC range on decoding, and flagged in the frame check.
#define SCV_STATUS_BIT(SIGNAL, MEMBER)                                                                \
  {                                                                                                   \
    SIGNAL, [](const ActuatorFeedbackValues& v, const EncodeState&) { return bit(v.status.MEMBER); }, \
        [](ActuatorFeedbackValues& v, double x, const SignalDef&) { v.status.MEMBER = x != 0.0; }     \
  }
const std::vector<SignalField<ActuatorFeedbackValues>>& feedbackFields() {
  static const std::vector<SignalField<ActuatorFeedbackValues>> t = {
      {"FinPositionMeas", [](const ActuatorFeedbackValues& v, const EncodeState&) { return v.measured[0]; },
       [](ActuatorFeedbackValues& v, double x, const SignalDef& s) {
         auto [lo, hi] = physicalRange(s);
         v.measured[0] = std::clamp(x, lo, hi);
       },
       0},
      {"CavitatorPositionMeas", [](const ActuatorFeedbackValues& v, const EncodeState&) { return v.measured[1]; },
       [](ActuatorFeedbackValues& v, double x, const SignalDef& s) {
         auto [lo, hi] = physicalRange(s);
         v.measured[1] = std::clamp(x, lo, hi);
       },
       1},
      SCV_STATUS_BIT("FinTravelLimit", fin_travel_limit),
      SCV_STATUS_BIT("CavTravelLimit", cav_travel_limit),
      SCV_STATUS_BIT("FinRateLimit", fin_rate_limit),
      SCV_STATUS_BIT("CavRateLimit", cav_rate_limit),
      SCV_STATUS_BIT("CmdTimeout", cmd_timeout),
      SCV_STATUS_BIT("CmdRejected", cmd_rejected),
      SCV_STATUS_BIT("ServoFault", servo_fault),
      {"CmdCounterEcho",
       [](const ActuatorFeedbackValues& v, const EncodeState&) { return counter4(v.cmd_counter_echo); },
       [](ActuatorFeedbackValues& v, double x, const SignalDef&) { v.cmd_counter_echo = static_cast<uint8_t>(x); }},
      {"CmdRejectReason",
       [](const ActuatorFeedbackValues& v, const EncodeState&) { return static_cast<double>(v.cmd_reject_reason); },
       [](ActuatorFeedbackValues& v, double x, const SignalDef&) {
         v.cmd_reject_reason =
             x >= 0 && x < kE2EReasonCount ? static_cast<E2EReason>(static_cast<int>(x)) : E2EReason::kOk;
       }},
      {"AliveCounter", [](const ActuatorFeedbackValues& v, const EncodeState&) { return counter4(v.counter); },
       [](ActuatorFeedbackValues& v, double x, const SignalDef&) { v.counter = static_cast<uint8_t>(x); }},
  };
  return t;
}
#undef SCV_STATUS_BIT

// GW_HEARTBEAT: Heartbeat (the error counters saturate at the signal maximum on encoding)
const std::vector<SignalField<Heartbeat>>& heartbeatFields() {
  static const std::vector<SignalField<Heartbeat>> t = {
      {"GatewayState", [](const Heartbeat& v, const EncodeState&) { return static_cast<double>(v.state); },
       [](Heartbeat& v, double x, const SignalDef&) { v.state = static_cast<int>(x); }},
      {"AliveCounter", [](const Heartbeat& v, const EncodeState&) { return counter4(v.counter); },
       [](Heartbeat& v, double x, const SignalDef&) { v.counter = static_cast<uint8_t>(x); }},
      {"TxDropped", [](const Heartbeat& v, const EncodeState&) { return static_cast<double>(v.tx_dropped); },
       [](Heartbeat& v, double x, const SignalDef&) { v.tx_dropped = static_cast<uint32_t>(x); }},
      {"RxErrors", [](const Heartbeat& v, const EncodeState&) { return static_cast<double>(v.rx_errors); },
       [](Heartbeat& v, double x, const SignalDef&) { v.rx_errors = static_cast<uint32_t>(x); }},
      {"RxOverflow", [](const Heartbeat& v, const EncodeState&) { return static_cast<double>(v.rx_overflow); },
       [](Heartbeat& v, double x, const SignalDef&) { v.rx_overflow = static_cast<uint32_t>(x); }},
  };
  return t;
}

// The signals a message needs: its table's, and the Crc8 byte.
template <class Values>
std::vector<const char*> signalsOf(const std::vector<SignalField<Values>>& fields) {
  std::vector<const char*> names;
  for (const auto& f : fields) names.push_back(f.signal);
  names.push_back("Crc8");
  return names;
}

// The frame of message m carrying `values` (Crc8 not yet sealed); `state` reports the deflections.
template <class Values>
CanFrame encodeFields(const MessageDef& m, const std::vector<SignalField<Values>>& fields, const Values& values,
                      EncodeState& state) {
  CanFrame f;
  f.id = m.id;
  f.extended = m.extended;
  f.dlc = static_cast<uint8_t>(m.dlc);
  for (const auto& field : fields) {
    const EncodedSignal e = encodeSignal(f.data.data(), *m.findSignal(field.signal), field.encoded(values, state));
    if (field.deflection >= 0) state.deflection[field.deflection] = e;
  }
  return f;
}

void report(const EncodeState& state, EncodeFlags* flags) {
  if (!flags) return;
  flags->saturated_f = state.deflection[0].saturated;
  flags->saturated_c = state.deflection[1].saturated;
  flags->invalid = state.deflection[0].invalid || state.deflection[1].invalid;
}

template <class Values>
Values decodeFields(const MessageDef& m, const std::vector<SignalField<Values>>& fields, const CanFrame& frame) {
  Values out;
  for (const auto& field : fields) {
    const SignalDef& s = *m.findSignal(field.signal);
    field.decoded(out, decodeSignal(frame.data.data(), s), s);
  }
  return out;
}

}  // namespace

CanProtocol::CanProtocol(const Dbc& dbc)
    : dbc_(dbc),
      cmd_(requireMessage(dbc, kFinCommandMessage)),
      fb_(requireMessage(dbc, kFeedbackMessage)),
      hb_(requireMessage(dbc, kHeartbeatMessage)) {
  requireSignals(dbc, cmd_.def(), signalsOf(finCommandFields()));
  requireSignals(dbc, fb_.def(), signalsOf(feedbackFields()));
  requireSignals(dbc, hb_.def(), signalsOf(heartbeatFields()));
  cmd_id_ = requireDataId(dbc, cmd_.def());
  fb_id_ = requireDataId(dbc, fb_.def());
  hb_id_ = requireDataId(dbc, hb_.def());
  if (cmd_id_ == fb_id_ || cmd_id_ == hb_id_ || fb_id_ == hb_id_)
    throw CanConfigError(dbc.file + ": the E2EDataID of FIN_CMD, ACT_FB and GW_HEARTBEAT must differ (" +
                         std::to_string(cmd_id_) + ", " + std::to_string(fb_id_) + ", " + std::to_string(hb_id_) + ")");
  cmd_reserved_ = reservedBits(cmd_.def());
  fb_reserved_ = reservedBits(fb_.def());
  hb_reserved_ = reservedBits(hb_.def());
}

uint16_t CanProtocol::dataIdOf(const MessageCodec& c) const {
  return &c == &cmd_ ? cmd_id_ : &c == &fb_ ? fb_id_ : hb_id_;
}

uint8_t e2eCrc(uint16_t data_id, const uint8_t* bytes, size_t n) {
  uint8_t buf[2 + 64];
  buf[0] = static_cast<uint8_t>(data_id & 0xFF);
  buf[1] = static_cast<uint8_t>(data_id >> 8);
  if (n > 64) n = 64;
  std::copy(bytes, bytes + n, buf + 2);
  return crc8SaeJ1850(buf, n + 2);
}

const MessageCodec& CanProtocol::codecFor(const CanFrame& f) const {
  if (f.id == cmd_.def().id && f.extended == cmd_.def().extended) return cmd_;
  if (f.id == fb_.def().id && f.extended == fb_.def().extended) return fb_;
  if (f.id == hb_.def().id && f.extended == hb_.def().extended) return hb_;
  throw std::invalid_argument("frame id " + std::to_string(f.id) + " is not a protocol message");
}

void CanProtocol::sealCrc(CanFrame& frame) const {
  const MessageCodec& c = codecFor(frame);
  insertRaw(frame.data.data(), *c.def().findSignal("Crc8"), crcOf(c.def(), dataIdOf(c), frame));
}

FrameCheck CanProtocol::check(const MessageCodec& codec, const CanFrame& frame) const {
  FrameCheck chk;
  const MessageDef& m = codec.def();
  chk.length_ok = !frame.rtr && frame.dlc == m.dlc;
  if (!chk.length_ok) {
    chk.crc_ok = false;
    return chk;
  }
  chk.crc_ok = static_cast<uint8_t>(get(m, frame, "Crc8")) == crcOf(m, dataIdOf(codec), frame);
  uint64_t bits = 0;
  for (int i = 0; i < frame.dlc && i < 8; ++i) bits |= uint64_t{frame.data[i]} << (8 * i);
  const uint64_t reserved = &codec == &cmd_ ? cmd_reserved_ : &codec == &fb_ ? fb_reserved_ : hb_reserved_;
  chk.reserved_ok = (bits & reserved) == 0;
  for (const auto& s : m.signals) {
    const double v = decodeSignal(frame.data.data(), s);
    auto [lo, hi] = physicalRange(s);
    if (v < lo - 1e-9 * std::max(1.0, std::abs(lo)) || v > hi + 1e-9 * std::max(1.0, std::abs(hi)))
      chk.in_range = false;
  }
  return chk;
}

CanFrame CanProtocol::encodeFinCommand(const Vec2& deflection, uint8_t counter, EncodeFlags* flags) const {
  FinCommand v;
  v.deflection = deflection;
  v.counter = counter;
  EncodeState state;
  CanFrame f = encodeFields(cmd_.def(), finCommandFields(), v, state);
  sealCrc(f);
  report(state, flags);
  return f;
}

FinCommand CanProtocol::decodeFinCommand(const CanFrame& frame, FrameCheck* chk) const {
  const FrameCheck c = check(cmd_, frame);
  if (chk) *chk = c;
  return c.length_ok ? decodeFields(cmd_.def(), finCommandFields(), frame) : FinCommand{};
}

CanFrame CanProtocol::encodeFeedback(const ActuatorFeedbackValues& fb, EncodeFlags* flags) const {
  EncodeState state;
  CanFrame f = encodeFields(fb_.def(), feedbackFields(), fb, state);
  sealCrc(f);
  report(state, flags);
  return f;
}

ActuatorFeedbackValues CanProtocol::decodeFeedback(const CanFrame& frame, FrameCheck* chk) const {
  const FrameCheck c = check(fb_, frame);
  if (chk) *chk = c;
  return c.length_ok ? decodeFields(fb_.def(), feedbackFields(), frame) : ActuatorFeedbackValues{};
}

CanFrame CanProtocol::encodeHeartbeat(const Heartbeat& hb) const {
  EncodeState state;
  CanFrame f = encodeFields(hb_.def(), heartbeatFields(), hb, state);
  sealCrc(f);
  return f;
}

Heartbeat CanProtocol::decodeHeartbeat(const CanFrame& frame, FrameCheck* chk) const {
  const FrameCheck c = check(hb_, frame);
  if (chk) *chk = c;
  return c.length_ok ? decodeFields(hb_.def(), heartbeatFields(), frame) : Heartbeat{};
}

}  // namespace scv::can
