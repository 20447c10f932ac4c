#pragma once
// Signal and message encoding from a DBC definition, and the CRC-8 the protocol uses.
// Physical values outside a signal's range saturate (clamped to [min, max] and to the raw range)
// with a flag; they never wrap.
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "scv/can/dbc.hpp"
#include "scv/can/frame.hpp"

namespace scv::can {

// CRC-8 SAE J1850: polynomial 0x1D, init 0xFF, final XOR 0xFF, not reflected.
// Check value: crc8SaeJ1850("123456789") == 0x4B.
uint8_t crc8SaeJ1850(const uint8_t* data, size_t n);

struct EncodedSignal {
  uint64_t raw = 0;        // the bits written (two's complement for signed signals, masked to length)
  bool saturated = false;  // the value was clamped to [min, max] or to the raw range
  bool invalid = false;    // NaN/Inf: nothing sensible can be encoded; raw encodes the clamp of 0
};

// Low-level bit access (Intel and Motorola numbering as in the DBC format).
uint64_t extractRaw(const uint8_t* data, const SignalDef& sig);
void insertRaw(uint8_t* data, const SignalDef& sig, uint64_t raw);

EncodedSignal encodeSignal(uint8_t* data, const SignalDef& sig, double physical);
double decodeSignal(const uint8_t* data, const SignalDef& sig);
// The physical range a signal can take: [min, max] from the DBC, or the raw range when both are 0.
std::pair<double, double> physicalRange(const SignalDef& sig);

// Encodes/decodes all signals of one message by name.
class MessageCodec {
 public:
  explicit MessageCodec(const MessageDef& def);
  const MessageDef& def() const { return def_; }

  // Signals not given are encoded as the clamp of 0. Unknown signal names throw CanConfigError.
  // `saturated` (optional) receives the names of the signals that saturated.
  CanFrame encode(const std::map<std::string, double>& values, std::vector<std::string>* saturated = nullptr,
                  std::vector<std::string>* invalid = nullptr) const;
  // In DBC order. The frame must be this message's id and dlc (checked by the caller).
  std::vector<std::pair<std::string, double>> decode(const CanFrame& frame) const;

 private:
  MessageDef def_;
};

}  // namespace scv::can
