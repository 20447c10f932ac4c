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

std::optional<double> MessageDef::attribute(const std::string& attr) const {
  auto it = attributes.find(attr);
  if (it == attributes.end()) return std::nullopt;
  return it->second;
}

std::optional<double> MessageDef::cycleTimeS() const {
  const std::optional<double> ms = attribute("GenMsgCycleTime");
  if (!ms) return std::nullopt;
  return *ms * 1e-3;
}

const AttributeDef* Dbc::findAttribute(const std::string& name) const {
  for (const auto& a : attributes)
    if (a.name == name) return &a;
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

// The tokens of an attribute statement after its keyword: "quoted strings" (quotes removed, kept
// apart by `quoted`), words, commas dropped; the statement must end with ';' on its line.
struct Token {
  std::string text;
  bool quoted = false;
};
std::vector<Token> attributeTokens(const std::string& rest, const std::string& file, int line, const char* kw) {
  std::vector<Token> out;
  size_t i = 0;
  bool ended = false;
  while (i < rest.size()) {
    const char c = rest[i];
    if (std::isspace(static_cast<unsigned char>(c)) || c == ',') {
      ++i;
    } else if (c == ';') {
      ended = true;
      ++i;
      while (i < rest.size() && std::isspace(static_cast<unsigned char>(rest[i]))) ++i;
      if (i != rest.size()) fail(file, line, std::string(kw) + ": text after ';'");
    } else if (c == '"') {
      const size_t e = rest.find('"', i + 1);
      if (e == std::string::npos) fail(file, line, std::string(kw) + ": unterminated string");
      out.push_back({rest.substr(i + 1, e - i - 1), true});
      i = e + 1;
    } else {
      size_t e = i;
      while (e < rest.size() && !std::isspace(static_cast<unsigned char>(rest[e])) && rest[e] != ';' &&
             rest[e] != ',' && rest[e] != '"')
        ++e;
      out.push_back({rest.substr(i, e - i), false});
      i = e;
    }
  }
  if (!ended) fail(file, line, std::string(kw) + " must end with ';' on its line");
  return out;
}

bool isObjectType(const std::string& s) { return s == "BU_" || s == "BO_" || s == "SG_" || s == "EV_"; }

// A BA_ or BA_DEF_DEF_ value, resolved once all definitions are known.
struct PendingValue {
  std::string attribute;
  std::string object;  // "" network, BU_, BO_, SG_, EV_; "default" for BA_DEF_DEF_
  long long message_id = -1;
  Token value;
  int line = 0;
};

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
  bool in_string = false;             // inside a multi-line quoted string of a skipped statement (CM_ ...)
  std::vector<PendingValue> pending;  // BA_ and BA_DEF_DEF_ values, checked at the end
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
    if (startsWithKeyword(line, "BA_DEF_")) {
      const auto t = attributeTokens(line.substr(7), file, line_no, "BA_DEF_");
      size_t k = 0;
      AttributeDef a;
      a.line = line_no;
      if (k < t.size() && !t[k].quoted && isObjectType(t[k].text)) a.object = t[k++].text;
      if (k >= t.size() || !t[k].quoted || t[k].text.empty())
        fail(file, line_no, "BA_DEF_: expected the attribute name in quotes");
      a.name = t[k++].text;
      if (k >= t.size() || t[k].quoted)
        fail(file, line_no, "BA_DEF_ " + a.name + ": expected INT, HEX, FLOAT, STRING or ENUM");
      a.type = t[k++].text;
      if (a.type == "INT" || a.type == "HEX" || a.type == "FLOAT") {
        if (t.size() != k + 2 || t[k].quoted || t[k + 1].quoted)
          fail(file, line_no, "BA_DEF_ " + a.name + ": " + a.type + " needs <min> <max>");
        a.minimum = parseNumber(t[k].text, file, line_no, "attribute minimum");
        a.maximum = parseNumber(t[k + 1].text, file, line_no, "attribute maximum");
        if (a.minimum > a.maximum) fail(file, line_no, "BA_DEF_ " + a.name + ": minimum > maximum");
        if (a.type != "FLOAT" && (a.minimum != std::floor(a.minimum) || a.maximum != std::floor(a.maximum)))
          fail(file, line_no, "BA_DEF_ " + a.name + ": " + a.type + " bounds must be integers");
      } else if (a.type == "ENUM") {
        for (; k < t.size(); ++k) {
          if (!t[k].quoted) fail(file, line_no, "BA_DEF_ " + a.name + ": ENUM values must be quoted");
          a.enum_values.push_back(t[k].text);
        }
      } else if (a.type == "STRING") {
        if (k != t.size()) fail(file, line_no, "BA_DEF_ " + a.name + ": STRING takes no bounds");
      } else {
        fail(file, line_no, "BA_DEF_ " + a.name + ": unknown type '" + a.type + "' (INT, HEX, FLOAT, STRING, ENUM)");
      }
      if (const AttributeDef* other = dbc.findAttribute(a.name))
        fail(file, line_no, "duplicate attribute " + a.name + " (first at line " + std::to_string(other->line) + ")");
      // The bench's own attributes have a fixed meaning: check their definitions.
      if (a.name == "GenMsgCycleTime" && (a.object != "BO_" || a.type != "INT" || a.minimum < 0))
        fail(file, line_no,
             "BA_DEF_ GenMsgCycleTime must be 'BA_DEF_ BO_ \"GenMsgCycleTime\" INT <min >= 0> <max>;' (ms)");
      if (a.name == "E2EDataID" && (a.object != "BO_" || a.type != "INT" || a.minimum < 0 || a.maximum > 65535))
        fail(file, line_no, "BA_DEF_ E2EDataID must be 'BA_DEF_ BO_ \"E2EDataID\" INT <min >= 0> <max <= 65535>;'");
      dbc.attributes.push_back(a);
      current = nullptr;
      continue;
    }
    if (startsWithKeyword(line, "BA_DEF_DEF_") || startsWithKeyword(line, "BA_")) {
      const bool is_default = startsWithKeyword(line, "BA_DEF_DEF_");
      const char* kw = is_default ? "BA_DEF_DEF_" : "BA_";
      const auto t = attributeTokens(line.substr(is_default ? 11 : 3), file, line_no, kw);
      PendingValue pv;
      pv.line = line_no;
      size_t k = 0;
      if (k >= t.size() || !t[k].quoted || t[k].text.empty())
        fail(file, line_no, std::string(kw) + ": expected the attribute name in quotes");
      pv.attribute = t[k++].text;
      if (is_default) {
        pv.object = "default";
      } else if (k < t.size() && !t[k].quoted && isObjectType(t[k].text)) {
        pv.object = t[k++].text;
        const size_t names = pv.object == "SG_" ? 2 : 1;
        if (t.size() < k + names + 1)
          fail(file, line_no, "BA_ " + pv.attribute + ": " + pv.object + " needs its object and a value");
        if (pv.object == "BO_" || pv.object == "SG_") {
          const std::optional<long long> id = scv::can::parseInteger(t[k].text, 0, 0xFFFFFFFFLL);
          if (!id) fail(file, line_no, "BA_ " + pv.attribute + ": bad message id '" + t[k].text + "'");
          pv.message_id = *id;
        }
        k += names;
      }
      if (t.size() != k + 1) fail(file, line_no, std::string(kw) + " " + pv.attribute + ": expected one value");
      pv.value = t[k];
      pending.push_back(pv);
      current = nullptr;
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
  // Attribute values: defined attribute of the right object type, value in its range.
  for (const PendingValue& pv : pending) {
    AttributeDef* a = nullptr;
    for (auto& d : dbc.attributes)
      if (d.name == pv.attribute) a = &d;
    if (!a) fail(file, pv.line, "attribute " + pv.attribute + " is not defined (no BA_DEF_)");
    if (pv.object != "default" && pv.object != a->object)
      fail(file, pv.line,
           "attribute " + pv.attribute + " is defined for " + (a->object.empty() ? "the network" : a->object) +
               " (line " + std::to_string(a->line) + "), not for " + (pv.object.empty() ? "the network" : pv.object));
    std::optional<double> number;
    if (a->type == "STRING") {
      if (!pv.value.quoted) fail(file, pv.line, "attribute " + pv.attribute + ": STRING value must be quoted");
    } else if (a->type == "ENUM" && pv.value.quoted) {
      bool found = false;
      for (size_t i = 0; i < a->enum_values.size(); ++i)
        if (a->enum_values[i] == pv.value.text) found = true, number = static_cast<double>(i);
      if (!found)
        fail(file, pv.line, "attribute " + pv.attribute + ": '" + pv.value.text + "' is not one of its ENUM values");
    } else {
      if (pv.value.quoted) fail(file, pv.line, "attribute " + pv.attribute + ": expected a number, not a string");
      number = parseNumber(pv.value.text, file, pv.line, "attribute value");
      double lo = a->minimum, hi = a->maximum;
      if (a->type == "ENUM") lo = 0, hi = static_cast<double>(a->enum_values.size()) - 1;
      if (a->type != "FLOAT" && *number != std::floor(*number))
        fail(file, pv.line, "attribute " + pv.attribute + ": " + pv.value.text + " is not an integer");
      // A DBC's [0, 0] range means "unbounded", as for signals.
      if (!(a->type != "ENUM" && lo == 0 && hi == 0) && (*number < lo || *number > hi)) {
        std::ostringstream os;
        os << "attribute " << pv.attribute << ": " << pv.value.text << " not in " << lo << ".." << hi
           << " (BA_DEF_ at line " << a->line << ")";
        fail(file, pv.line, os.str());
      }
    }
    if (pv.object == "default") {
      a->default_value = number;
    } else if (pv.object == "BO_" && number) {
      const bool ext = (pv.message_id & 0x80000000LL) != 0;
      MessageDef* msg = nullptr;
      for (auto& m : dbc.messages)
        if (m.id == static_cast<uint32_t>(pv.message_id & 0x1FFFFFFFLL) && m.extended == ext) msg = &m;
      if (!msg)
        fail(file, pv.line, "attribute " + pv.attribute + ": no message with id " + std::to_string(pv.message_id));
      if (msg->attributes.count(pv.attribute))
        fail(file, pv.line, "attribute " + pv.attribute + " given twice for message " + msg->name);
      msg->attributes[pv.attribute] = *number;
    }
  }
  for (const auto& a : dbc.attributes)
    if (a.object == "BO_" && a.default_value)
      for (auto& m : dbc.messages) m.attributes.emplace(a.name, *a.default_value);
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
