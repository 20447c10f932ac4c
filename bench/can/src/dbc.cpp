#include "scv/can/dbc.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "scv/can/frame.hpp"
#include "scv/can/parse_number.hpp"

namespace scv::can {

const SignalDef* MessageDef::findSignal(const std::string& signal_name) const {
  for (const auto& s : signals)
    if (s.name == signal_name) return &s;
  return nullptr;
}

const MessageDef* Dbc::findMessage(const std::string& name) const {
  for (const auto& m : messages)
    if (m.name == name) return &m;
  return nullptr;
}

const MessageDef* Dbc::findMessage(uint32_t id, bool extended) const {
  for (const auto& m : messages)
    if (m.id == id && m.extended == extended) return &m;
  return nullptr;
}

namespace {

[[noreturn]] void fail(const std::string& file, int line, const std::string& what) {
  throw CanConfigError(file + ":" + std::to_string(line) + ": " + what);
}

std::string trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

bool startsWithKeyword(const std::string& s, const std::string& kw) {
  if (s.compare(0, kw.size(), kw) != 0) return false;
  return s.size() == kw.size() || std::isspace(static_cast<unsigned char>(s[kw.size()])) || s[kw.size()] == ':';
}

double parseNumber(const std::string& text, const std::string& file, int line, const char* what) {
  const std::optional<double> v = scv::can::parseNumber(text);
  if (!v || !std::isfinite(*v)) fail(file, line, std::string("bad ") + what + " '" + text + "'");
  return *v;
}

long long parseInt(const std::string& text, long long lo, long long hi, const std::string& file, int line,
                   const std::string& what) {
  const std::optional<long long> v = scv::can::parseInteger(text, lo, hi);
  if (!v) fail(file, line, what + " " + text + " not in " + std::to_string(lo) + ".." + std::to_string(hi));
  return *v;
}

// Bits a signal occupies, as (byte * 8 + bit) positions.
std::vector<int> signalBits(const SignalDef& s) {
  std::vector<int> bits;
  int pos = s.start_bit;
  for (int i = 0; i < s.length; ++i) {
    bits.push_back(pos);
    if (s.little_endian) {
      ++pos;
    } else {
      pos = (pos % 8 == 0) ? pos + 15 : pos - 1;  // Motorola: towards the LSB, then the next byte's bit 7
    }
  }
  return bits;
}

// Number token, as DBC writes it: 1, -1.5, 1e-4, +2.
const std::string kNum = R"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)";

}  // namespace

Dbc parseDbc(const std::string& text, const std::string& file) {
  Dbc dbc;
  dbc.file = file;
  static const std::regex bo_re(
      R"(^BO_\s+(\d+)\s+([A-Za-z_][A-Za-z0-9_]*)\s*:\s*(\d+)\s+([A-Za-z_][A-Za-z0-9_]*)\s*$)");
  static const std::regex sg_re(
      "^SG_\\s+([A-Za-z_][A-Za-z0-9_]*)\\s*(\\S*)\\s*:\\s*(\\d+)\\s*\\|\\s*(\\d+)\\s*@\\s*([01])\\s*([-+])\\s*\\(\\s*"
      "(" +
      kNum + ")\\s*,\\s*(" + kNum + ")\\s*\\)\\s*\\[\\s*(" + kNum + ")\\s*\\|\\s*(" + kNum +
      ")\\s*\\]\\s*\"([^\"]*)\"\\s*(.*)$");
  static const std::vector<std::string> skipped = {"VERSION",
                                                   "NS_",
                                                   "BS_",
                                                   "BU_",
                                                   "CM_",
                                                   "BA_DEF_",
                                                   "BA_DEF_DEF_",
                                                   "BA_",
                                                   "VAL_",
                                                   "VAL_TABLE_",
                                                   "SIG_VALTYPE_",
                                                   "BO_TX_BU_",
                                                   "EV_",
                                                   "ENVVAR_DATA_",
                                                   "SGTYPE_",
                                                   "SIG_GROUP_",
                                                   "BA_DEF_REL_",
                                                   "BA_REL_",
                                                   "BA_DEF_DEF_REL_",
                                                   "BU_SG_REL_",
                                                   "BU_EV_REL_",
                                                   "BU_BO_REL_",
                                                   "SG_MUL_VAL_",
                                                   "CAT_DEF_",
                                                   "CAT_",
                                                   "FILTER",
                                                   "SIG_TYPE_REF_",
                                                   "SIGTYPE_VALTYPE_"};

  std::istringstream in(text);
  std::string raw_line;
  int line_no = 0;
  MessageDef* current = nullptr;
  bool in_ns_block = false;
  bool in_string = false;  // inside a multi-line quoted string of a skipped statement (CM_ ...)
  while (std::getline(in, raw_line)) {
    ++line_no;
    if (in_string) {
      // Count unescaped quotes to find where the string closes.
      for (size_t i = 0; i < raw_line.size(); ++i)
        if (raw_line[i] == '"' && (i == 0 || raw_line[i - 1] != '\\')) in_string = !in_string;
      continue;
    }
    const bool indented = !raw_line.empty() && std::isspace(static_cast<unsigned char>(raw_line[0]));
    const std::string line = trim(raw_line);
    if (line.empty() || line.rfind("//", 0) == 0) continue;
    if (in_ns_block) {
      if (indented) continue;  // the NS_ block lists symbol names, one per indented line
      in_ns_block = false;
    }
    if (startsWithKeyword(line, "BO_")) {
      std::smatch m;
      if (!std::regex_match(line, m, bo_re))
        fail(file, line_no, "malformed BO_ line (expected 'BO_ <id> <name>: <dlc> <node>')");
      MessageDef msg;
      const std::optional<long long> id_parsed = scv::can::parseInteger(m[1], 0, 0xFFFFFFFFLL);
      const unsigned long long id_raw = id_parsed ? static_cast<unsigned long long>(*id_parsed) : 0;
      msg.extended = (id_raw & 0x80000000ULL) != 0;
      msg.id = static_cast<uint32_t>(id_raw & 0x1FFFFFFFULL);
      if (!id_parsed || (!msg.extended && msg.id > 0x7FF))
        fail(file, line_no, "message id " + std::string(m[1]) + " out of range (11-bit, or bit 31 set for 29-bit)");
      msg.name = m[2];
      const std::optional<long long> dlc = scv::can::parseInteger(m[3], 0, 8);
      if (!dlc)
        fail(file, line_no, "message " + msg.name + ": dlc " + std::string(m[3]) + " not in 0..8 (classic CAN)");
      msg.dlc = static_cast<int>(*dlc);
      msg.transmitter = m[4];
      msg.line = line_no;
      for (const auto& other : dbc.messages) {
        if (other.name == msg.name)
          fail(file, line_no,
               "duplicate message name " + msg.name + " (first at line " + std::to_string(other.line) + ")");
        if (other.id == msg.id && other.extended == msg.extended)
          fail(file, line_no,
               "duplicate message id " + std::to_string(msg.id) + " (" + other.name + " at line " +
                   std::to_string(other.line) + ")");
      }
      dbc.messages.push_back(msg);
      current = &dbc.messages.back();
      continue;
    }
    if (startsWithKeyword(line, "SG_")) {
      if (!current) fail(file, line_no, "SG_ outside a BO_ message");
      std::smatch m;
      if (!std::regex_match(line, m, sg_re))
        fail(file, line_no,
             "malformed SG_ line (expected 'SG_ <name> : <start>|<len>@<0|1><+|-> (<factor>,<offset>) [<min>|<max>] "
             "\"<unit>\" <receivers>')");
      SignalDef s;
      s.name = m[1];
      if (!std::string(m[2]).empty())
        fail(file, line_no, "signal " + s.name + ": multiplexing ('" + std::string(m[2]) + "') is not supported");
      s.start_bit = static_cast<int>(parseInt(m[3], 0, 63, file, line_no, "signal " + s.name + ": start bit"));
      s.length = static_cast<int>(parseInt(m[4], 1, 64, file, line_no, "signal " + s.name + ": length"));
      s.little_endian = m[5] == "1";
      s.is_signed = m[6] == "-";
      s.factor = parseNumber(m[7], file, line_no, "factor");
      s.offset = parseNumber(m[8], file, line_no, "offset");
      s.minimum = parseNumber(m[9], file, line_no, "minimum");
      s.maximum = parseNumber(m[10], file, line_no, "maximum");
      s.unit = m[11];
      s.line = line_no;
      if (s.length < 1 || s.length > 64)
        fail(file, line_no, "signal " + s.name + ": length " + std::to_string(s.length) + " not in 1..64");
      if (s.factor == 0.0) fail(file, line_no, "signal " + s.name + ": factor must not be 0");
      if (s.minimum > s.maximum) fail(file, line_no, "signal " + s.name + ": minimum > maximum");
      if (current->findSignal(s.name)) fail(file, line_no, "duplicate signal " + s.name + " in " + current->name);
      const int frame_bits = current->dlc * 8;
      std::set<int> used;
      for (const auto& o : current->signals)
        for (int b : signalBits(o)) used.insert(b);
      for (int b : signalBits(s)) {
        if (b < 0 || b >= frame_bits)
          fail(file, line_no,
               "signal " + s.name + " does not fit the " + std::to_string(current->dlc) + "-byte frame of " +
                   current->name);
        if (used.count(b))
          fail(file, line_no,
               "signal " + s.name + " overlaps another signal of " + current->name + " at bit " + std::to_string(b));
      }
      current->signals.push_back(s);
      continue;
    }
    bool known = false;
    for (const auto& kw : skipped) {
      if (startsWithKeyword(line, kw)) {
        known = true;
        break;
      }
    }
    if (!known) fail(file, line_no, "unknown DBC statement '" + line.substr(0, line.find_first_of(" \t:")) + "'");
    current = nullptr;  // a message's signals follow its BO_ line directly
    if (startsWithKeyword(line, "NS_")) in_ns_block = true;
    for (size_t i = 0; i < line.size(); ++i)
      if (line[i] == '"' && (i == 0 || line[i - 1] != '\\')) in_string = !in_string;
  }
  if (in_string) fail(file, line_no, "unterminated string");
  return dbc;
}

Dbc loadDbc(const std::string& path) {
  // Read with a cap: an endless stream (/dev/zero) would otherwise be read into memory whole. The
  // bench's DBC is 2.5 KB; a vehicle's full DBC a few MB.
  constexpr std::size_t kMaxBytes = std::size_t{16} << 20;
  std::ifstream f(path, std::ios::binary);
  if (!f) throw CanConfigError(path + ": cannot open DBC file");
  std::string text;
  char buf[1 << 16];
  while (f.read(buf, sizeof buf) || f.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(f.gcount()));
    if (text.size() > kMaxBytes)
      throw CanConfigError(path + ": larger than " + std::to_string(kMaxBytes >> 20) + " MiB (not a DBC file?)");
  }
  if (f.bad()) throw CanConfigError(path + ": cannot read DBC file");
  return parseDbc(text, path);
}

}  // namespace scv::can
