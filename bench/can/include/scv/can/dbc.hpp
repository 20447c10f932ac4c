#pragma once
// Parser for the subset of the DBC format the bench uses, so that config/can/*.dbc is the single
// source of truth for frame ids, layouts and scaling:
//   BO_ <id> <name>: <dlc> <transmitter>
//    SG_ <name> : <start>|<length>@<1 = Intel little endian | 0 = Motorola big endian><+|-> (<factor>,<offset>)
//    [<min>|<max>] "<unit>" <receivers>
//   BA_DEF_ [BU_|BO_|SG_|EV_] "<attribute>" INT|HEX|FLOAT <min> <max>;  (or STRING; ENUM "a","b",...;)
//   BA_DEF_DEF_ "<attribute>" <default>;
//   BA_ "<attribute>" [BO_ <id>|BU_ <node>|SG_ <id> <signal>|EV_ <var>] <value>;
// Attributes: every BA_ must name an attribute defined by BA_DEF_ for its object type, a BO_ one an
// existing message; numeric values must lie in the definition's [min, max] (INT/HEX integers).
// Message attributes are kept (MessageDef::attributes), the others checked and dropped. The bench's
// own attributes: GenMsgCycleTime (INT, ms >= 0) and E2EDataID (INT 0..65535, see protocol.hpp).
// Other sections (VERSION, NS_, BS_, BU_, CM_, VAL_, ...) are recognised and skipped.
// Multiplexed signals and signals that do not fit the frame are rejected with file:line.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace scv::can {

struct SignalDef {
  std::string name;
  int start_bit = 0;          // DBC start bit: LSB position (Intel) or MSB position (Motorola)
  int length = 1;             // bits, 1..64
  bool little_endian = true;  // @1 (Intel) when true, @0 (Motorola) when false
  bool is_signed = false;     // '-' : two's complement
  double factor = 1.0;
  double offset = 0.0;
  double minimum = 0.0;  // physical range; minimum == maximum == 0 means "the raw range"
  double maximum = 0.0;
  std::string unit;
  int line = 0;  // line in the DBC file (for error messages)
};

struct MessageDef {
  uint32_t id = 0;        // without the extended flag
  bool extended = false;  // DBC ids with bit 31 set are 29-bit identifiers
  std::string name;
  int dlc = 8;
  std::string transmitter;
  std::vector<SignalDef> signals;
  int line = 0;
  // Numeric BO_ attributes: BA_ values, and BA_DEF_DEF_ defaults for those without a BA_.
  std::map<std::string, double> attributes;

  const SignalDef* findSignal(const std::string& signal_name) const;
  std::optional<double> attribute(const std::string& attr) const;
  // GenMsgCycleTime in seconds, if the DBC gives one (0 means "not cyclic" in the DBC convention).
  std::optional<double> cycleTimeS() const;
};

struct AttributeDef {
  std::string name;
  std::string object;  // "" (network), "BU_", "BO_", "SG_", "EV_"
  std::string type;    // INT, HEX, FLOAT, STRING, ENUM
  double minimum = 0, maximum = 0;
  std::vector<std::string> enum_values;
  std::optional<double> default_value;  // numeric BA_DEF_DEF_
  int line = 0;
};

struct Dbc {
  std::string file;  // where it was read from ("<string>" when parsed from memory)
  std::vector<MessageDef> messages;
  std::vector<AttributeDef> attributes;
  const AttributeDef* findAttribute(const std::string& name) const;

  const MessageDef* findMessage(const std::string& name) const;
  const MessageDef* findMessage(uint32_t id, bool extended) const;
};

// Throws CanConfigError "FILE:LINE: what" on any syntax or consistency error (duplicate message id or
// name, duplicate or overlapping signals, signal outside the DLC, zero factor, min > max, ...).
Dbc parseDbc(const std::string& text, const std::string& file = "<string>");
Dbc loadDbc(const std::string& path);

}  // namespace scv::can
