// scvbench can decode LOG [--dbc FILE]      decodes every frame of a candump log with the DBC
// scvbench can encode MESSAGE SIG=VALUE...  [--dbc FILE] [--counter N]   prints ID#DATA (CRC sealed)
#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>

#include "command.hpp"
#include "scv/can/candump_log.hpp"
#include "scv/can/codec.hpp"
#include "scv/can/dbc.hpp"
#include "scv/can/gateway_link.hpp"
#include "scv/can/parse_number.hpp"
#include "scv/can/protocol.hpp"

namespace {

const char* kCanUsage =
    "usage: scvbench can decode LOG [--dbc FILE]\n"
    "       scvbench can encode MESSAGE SIGNAL=VALUE... [--dbc FILE] [--counter N]\n"
    "  decode: one line per frame: time iface ID MESSAGE SIGNAL=VALUE... e2e=VERDICT crc=ok|BAD (or 'unknown')\n"
    "          VERDICT: ok, or the first failing end-to-end frame check: dlc, crc, reserved, range\n"
    "          (the counter rule needs the receiver's history and is not applied)\n"
    "  encode: prints ID#DATA for cansend; AliveCounter from --counter, Crc8 computed (CRC-8 SAE J1850)\n"
    "  --dbc   default config/can/supercav.dbc\n";

// The classes of an error frame (linux/can/error.h) and the bus state it reports.
std::string errorFrameText(const scv::can::CanFrame& f) {
  static const std::pair<uint32_t, const char*> kClasses[] = {
      {0x001, "tx-timeout"},  {0x002, "lost-arbitration"}, {0x004, "controller"}, {0x008, "protocol"},
      {0x010, "transceiver"}, {0x020, "no-ack"},           {0x040, "bus-off"},    {0x080, "bus-error"},
      {0x100, "restarted"},   {0x200, "error-counter"}};
  std::string s;
  for (const auto& [bit, name] : kClasses)
    if (f.id & bit) s += (s.empty() ? "" : ",") + std::string(name);
  scv::can::CanLinkStats st;
  scv::can::applyErrorFrame(f, st);
  return "class=" + (s.empty() ? std::string("none") : s) + " state=" + st.bus_state;
}

// The end-to-end verdict of one frame of the protocol's messages: checks 1-4 of e2e.hpp (DLC, CRC
// over the data ID, reserved bits, DBC range), the first failing one; nothing for other messages.
std::optional<scv::can::E2EReason> e2eVerdict(const scv::can::CanProtocol& protocol, const scv::can::CanFrame& f) {
  if (f.extended) return std::nullopt;
  scv::can::FrameCheck chk;
  if (f.id == protocol.finCommandId())
    protocol.decodeFinCommand(f, &chk);
  else if (f.id == protocol.feedbackId())
    protocol.decodeFeedback(f, &chk);
  else if (f.id == protocol.heartbeatId())
    protocol.decodeHeartbeat(f, &chk);
  else
    return std::nullopt;
  return chk.reason();
}

int decode(const std::string& log_path, const scv::can::Dbc& dbc) {
  const scv::can::CanProtocol protocol(dbc);
  scv::can::CanLogInfo info;
  const auto log = scv::can::readCanLog(log_path, &info);
  int bad = 0, errors = 0, rejected = 0;
  for (const auto& e : log) {
    std::ostringstream os;
    os << "(" << e.sec << "." << std::setw(6) << std::setfill('0') << e.usec << ") " << e.iface << " "
       << scv::can::formatFrame(e.frame);
    const scv::can::MessageDef* m = e.frame.error ? nullptr : dbc.findMessage(e.frame.id, e.frame.extended);
    if (e.frame.error) {
      os << " error-frame " << errorFrameText(e.frame);
      ++errors;
    } else if (!m) {
      os << " unknown";
    } else if (e.frame.rtr || e.frame.dlc != m->dlc) {
      os << " " << m->name << " malformed(dlc " << int(e.frame.dlc) << ", expected " << m->dlc << ")";
      if (const auto v = e2eVerdict(protocol, e.frame)) {
        os << " e2e=" << scv::can::reasonName(*v);
        ++rejected;
      }
      ++bad;
    } else {
      os << " " << m->name;
      for (const auto& [name, v] : scv::can::MessageCodec(*m).decode(e.frame)) os << " " << name << "=" << v;
      scv::can::CanFrame sealed = e.frame;
      protocol.sealCrc(sealed);
      const bool crc_ok = sealed == e.frame;
      if (const auto v = e2eVerdict(protocol, e.frame)) {
        os << " e2e=" << scv::can::reasonName(*v);
        if (*v != scv::can::E2EReason::kOk) ++rejected;
      }
      os << " crc=" << (crc_ok ? "ok" : "BAD");  // last, as before the verdict: scripts match "crc=ok$"
      if (!crc_ok) ++bad;
    }
    std::cout << os.str() << "\n";
  }
  std::cerr << log.size() << " frames, " << bad << " malformed or with a CRC error";
  if (rejected) std::cerr << ", " << rejected << " failing an end-to-end frame check (e2e != ok)";
  if (errors) std::cerr << ", " << errors << " error frames";
  if (info.dropcount_lines)
    std::cerr << ", " << info.dropped_frames << " frames dropped by the receiver (" << info.dropcount_lines
              << " DROPCOUNT lines)";
  std::cerr << "\n";
  return scv::cli::kExitOk;
}

int encode(const std::vector<std::string>& rest, const scv::can::Dbc& dbc, int counter) {
  if (rest.empty()) throw scv::can::CanConfigError("encode: missing MESSAGE");
  const scv::can::MessageDef* m = dbc.findMessage(rest[0]);
  if (!m) throw scv::can::CanConfigError("encode: " + dbc.file + " has no message '" + rest[0] + "'");
  std::map<std::string, double> values;
  for (size_t i = 1; i < rest.size(); ++i) {
    const size_t eq = rest[i].find('=');
    if (eq == std::string::npos) throw scv::can::CanConfigError("encode: '" + rest[i] + "' must be SIGNAL=VALUE");
    const std::string v = rest[i].substr(eq + 1);
    const std::optional<double> d = scv::can::parseNumber(v);
    // nan and inf would be encoded as some raw value (0 for nan) as if they were one
    if (!d || !std::isfinite(*d)) throw scv::can::CanConfigError("encode: '" + v + "' is not a finite number");
    values[rest[i].substr(0, eq)] = *d;
  }
  if (m->findSignal("AliveCounter") && !values.count("AliveCounter")) values["AliveCounter"] = counter;
  std::vector<std::string> saturated;
  scv::can::CanFrame f = scv::can::MessageCodec(*m).encode(values, &saturated);
  if (m->findSignal("Crc8") && !values.count("Crc8")) scv::can::CanProtocol(dbc).sealCrc(f);
  std::cout << scv::can::formatFrame(f) << "\n";
  for (const auto& s : saturated) std::cerr << "saturated: " << s << "\n";
  return scv::cli::kExitOk;
}

int runCan(const std::vector<std::string>& args) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    (args.empty() ? std::cerr : std::cout) << kCanUsage;
    return args.empty() ? scv::cli::kExitBadInput : scv::cli::kExitOk;
  }
  try {
    std::string dbc_path = std::string(SCV_SOURCE_DIR) + "/config/can/supercav.dbc";
    int counter = 0;
    std::vector<std::string> rest;
    for (size_t i = 1; i < args.size(); ++i) {
      if (args[i] == "--dbc" && i + 1 < args.size())
        dbc_path = args[++i];
      else if (args[i] == "--counter" && i + 1 < args.size()) {
        const std::string v = args[++i];
        const std::optional<long long> c = scv::can::parseInteger(v, 0, std::numeric_limits<int>::max());
        if (!c) throw scv::can::CanConfigError("--counter '" + v + "' must be an integer >= 0");
        counter = static_cast<int>(*c);
      } else
        rest.push_back(args[i]);
    }
    const scv::can::Dbc dbc = scv::can::loadDbc(dbc_path);
    if (args[0] == "decode") {
      if (rest.size() != 1) throw scv::can::CanConfigError("decode: expected exactly one LOG");
      return decode(rest[0], dbc);
    }
    if (args[0] == "encode") return encode(rest, dbc, counter);
    throw scv::can::CanConfigError("unknown 'can' subcommand '" + args[0] + "' (decode, encode)");
  } catch (const scv::can::CanConfigError& e) {
    std::cerr << "scvbench can: " << e.what() << "\n" << kCanUsage;
    return scv::cli::kExitBadInput;
  }
}

}  // namespace

SCV_REGISTER_COMMAND("can", "CAN tools: decode a candump log with the DBC, encode a frame for cansend", &runCan);
