#include "scv/can/replay.hpp"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "scv/can/parse_number.hpp"

namespace scv::can {

namespace {

[[noreturn]] void badArg(const std::string& what) { throw CanConfigError("scvbench replay: " + what); }

// As candump's log writes ids: 1..3 hex digits an 11-bit id, 8 a 29-bit one.
CanId parseId(const std::string& s) {
  size_t used = 0;
  unsigned long v = 0;
  try {
    v = std::stoul(s, &used, 16);
  } catch (const std::exception&) {
    used = 0;
  }
  if (s.empty() || used != s.size() || !std::isxdigit(static_cast<unsigned char>(s[0])))
    badArg("--ids: '" + s + "' is not a hex CAN id (e.g. 210)");
  if (s.size() <= 3) {
    if (v > 0x7FF) badArg("--ids: '" + s + "' is beyond the 11-bit range 000..7FF");
    return {static_cast<uint32_t>(v), false};
  }
  if (s.size() == 8) {
    if (v > 0x1FFFFFFFUL) badArg("--ids: '" + s + "' is beyond the 29-bit range 00000000..1FFFFFFF");
    return {static_cast<uint32_t>(v), true};
  }
  badArg("--ids: '" + s +
         "': write an 11-bit id with up to 3 hex digits (110) and a 29-bit one with 8 (00000110), as candump does");
}

}  // namespace

ReplayCommandLine parseReplayArgs(const std::vector<std::string>& args) {
  ReplayCommandLine cl;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) badArg(a + " needs a value");
      return args[++i];
    };
    if (a == "--iface") {
      cl.options.default_iface = value();
    } else if (a == "--speed") {
      const std::string v = value();
      const std::optional<double> s = scv::can::parseNumber(v);
      if (!s || !std::isfinite(*s) || *s <= 0) badArg("--speed '" + v + "' must be a number > 0");
      cl.options.speed = *s;
    } else if (a == "--map") {
      const std::string v = value();
      const size_t eq = v.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == v.size())
        badArg("--map '" + v +
               "' must be OUT=LOGGED (output interface = logged interface, as canplayer's <write-if>=<log-if>)");
      const std::string out = v.substr(0, eq), logged = v.substr(eq + 1);
      if (cl.options.iface_map.count(logged))
        badArg("--map '" + v + "': frames logged on " + logged + " are already mapped to " +
               cl.options.iface_map[logged]);
      cl.options.iface_map[logged] = out;
    } else if (a == "--ids") {
      std::string v = value();
      size_t b = 0;
      while (b <= v.size()) {
        size_t e = v.find(',', b);
        if (e == std::string::npos) e = v.size();
        cl.options.only_ids.insert(parseId(v.substr(b, e - b)));
        b = e + 1;
      }
    } else if (!a.empty() && a[0] == '-') {
      badArg("unknown option '" + a + "'");
    } else if (cl.log_path.empty()) {
      cl.log_path = a;
    } else {
      badArg("unexpected argument '" + a + "' (one LOG only)");
    }
  }
  if (cl.log_path.empty()) badArg("missing LOG (a candump log file)");
  if (cl.options.default_iface.empty()) badArg("missing --iface IFACE");
  return cl;
}

void checkReplayMap(const ReplayOptions& options, const std::vector<LogEntry>& log, const std::string& log_path) {
  std::set<std::string> logged;
  for (const auto& e : log) logged.insert(e.iface);
  for (const auto& [from, to] : options.iface_map) {
    if (logged.count(from)) continue;
    std::string names;
    for (const auto& n : logged) names += (names.empty() ? "" : ", ") + n;
    std::string hint;
    if (logged.count(to)) hint = "; did you mean --map " + from + "=" + to + "?";
    badArg("--map " + to + "=" + from + ": " + log_path + " has no frame logged on " + from +
           " (logged: " + (names.empty() ? "none" : names) + "); --map takes canplayer's order OUT=LOGGED" + hint);
  }
}

Replayer::Replayer(ReplayOptions options, SocketFactory open_socket, Clock& clock)
    : opt_(std::move(options)), open_socket_(std::move(open_socket)), clock_(clock) {
  if (!(opt_.speed > 0) || !std::isfinite(opt_.speed)) throw CanConfigError("replay speed must be > 0");
}

std::string Replayer::outputIface(const std::string& logged) const {
  auto it = opt_.iface_map.find(logged);
  return it == opt_.iface_map.end() ? opt_.default_iface : it->second;
}

ReplayStats Replayer::play(const std::vector<LogEntry>& log) {
  ReplayStats st;
  std::map<std::string, std::unique_ptr<CanSocket>> sockets;
  // CAN FD frames need a CANFD_MTU socket (CAN_RAW_FD_FRAMES), which sends classic frames as well.
  CanSocketOptions so;
  for (const auto& e : log) so.fd = so.fd || e.frame.fd;
  for (const auto& e : log) {
    const std::string out = outputIface(e.iface);
    if (!sockets.count(out)) {
      auto s = open_socket_();
      s->setOptions(so);
      const int err = s->open(out);
      if (err != 0) throw std::runtime_error("cannot open CAN interface " + out + ": " + std::strerror(err));
      sockets[out] = std::move(s);
    }
  }
  if (log.empty()) return st;
  const int64_t t0_us = log.front().timeUs();
  const double start = clock_.now();
  for (const auto& e : log) {
    if (!opt_.only_ids.empty() && !opt_.only_ids.count(CanId{e.frame.id, e.frame.extended})) {
      ++st.skipped;
      continue;
    }
    // Integer microseconds from the first frame: exact, whatever the epoch of the timestamps.
    const double due = start + static_cast<double>(e.timeUs() - t0_us) * 1e-6 / opt_.speed;
    clock_.sleepUntil(due);
    const double lateness = clock_.now() - due;
    if (lateness > 1e-3) ++st.late;
    st.max_lateness_s = std::max(st.max_lateness_s, lateness);
    CanSocket& sock = *sockets[outputIface(e.iface)];
    int err = sock.send(e.frame);
    for (int r = 0; (err == ENOBUFS || err == EAGAIN) && r < opt_.max_retries; ++r) {
      ++st.retries;
      clock_.sleepFor(opt_.retry_backoff_s);
      err = sock.send(e.frame);
    }
    if (err == 0)
      ++st.sent;
    else if (err == ENOBUFS || err == EAGAIN)
      ++st.dropped;
    else
      ++st.failed;
  }
  return st;
}

}  // namespace scv::can
