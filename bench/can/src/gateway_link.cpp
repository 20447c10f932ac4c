#include "scv/can/gateway_link.hpp"

#include <yaml-cpp/yaml.h>

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>

namespace scv::can {

namespace {

bool isDownError(int e) { return e == ENETDOWN || e == ENODEV || e == ENXIO || e == ENETUNREACH || e == EBADF; }

std::string describe(int e) {
  switch (e) {
    case ENODEV:
    case ENXIO:
      return "no such interface";  // ENXIO: the socket's interface was deleted
    case ENETDOWN:
      return "interface is down";
    case EAFNOSUPPORT:
      return "kernel has no CAN support (AF_CAN)";
    default:
      return std::strerror(e);
  }
}

}  // namespace

CanLinkConfig parseCanLinkConfig(const YAML::Node& can, const std::string& file, const std::string& source_dir) {
  CanLinkConfig c;
  c.dbc_path = (std::filesystem::path(source_dir) / "config/can/supercav.dbc").string();
  if (!can || can.IsNull()) return c;
  auto fail = [&](const YAML::Node& at, const std::string& key, const std::string& reason) {
    throw CanConfigError(file, at.Mark().line + 1, key, reason);
  };
  if (!can.IsMap()) fail(can, "can", "must be a map");
  for (const auto& kv : can) {
    const std::string key = kv.first.as<std::string>();
    const std::string dotted = "can." + key;
    const YAML::Node& v = kv.second;
    auto number = [&](double min_allowed) {
      double d = 0;
      try {
        d = v.as<double>();
      } catch (const YAML::Exception&) {
        fail(v, dotted, "expected a number");
      }
      if (!std::isfinite(d) || d < min_allowed) {
        std::ostringstream os;
        os << "must be a finite number >= " << min_allowed;
        fail(v, dotted, os.str());
      }
      return d;
    };
    auto boolean = [&]() {
      try {
        return v.as<bool>();
      } catch (const YAML::Exception&) {
        fail(v, dotted, "expected true or false");
      }
      return false;
    };
    auto string = [&]() {
      if (!v.IsScalar() || v.Scalar().empty()) fail(v, dotted, "expected a non-empty string");
      return v.Scalar();
    };
    if (key == "enabled")
      c.enabled = boolean();
    else if (key == "iface") {
      c.iface = string();
      if (c.iface.size() >= 16) fail(v, dotted, "interface name longer than 15 characters");
    } else if (key == "dbc") {
      const std::filesystem::path p(string());
      c.dbc_path = (p.is_absolute() ? p : std::filesystem::path(source_dir) / p).string();
    } else if (key == "feedback_timeout_s")
      c.feedback_timeout_s = number(0.0);
    else if (key == "max_tx_retries") {
      const double d = number(0.0);
      if (d != std::floor(d) || d > 100) fail(v, dotted, "must be an integer in 0..100");
      c.max_tx_retries = static_cast<int>(d);
    } else if (key == "tx_retry_backoff_s")
      c.tx_retry_backoff_s = number(0.0);
    else if (key == "reopen_period_s")
      c.reopen_period_s = number(0.0);
    else if (key == "heartbeat_period_s")
      c.heartbeat_period_s = number(0.0);
    else if (key == "log")
      c.log = boolean();
    else if (key == "actuator_source") {
      c.actuator_source = string();
      if (c.actuator_source != "model" && c.actuator_source != "can")
        fail(v, dotted, "must be model or can, not '" + c.actuator_source + "'");
    } else if (key == "fd") {
      c.fd = boolean();
    } else if (key == "bitrate" || key == "data_bitrate") {
      const double d = number(0.0);
      if (d != std::floor(d) || d < 1000 || d > 15000000)
        fail(v, dotted, "must be an integer bit rate in 1000..15000000 bit/s");
      (key == "bitrate" ? c.bitrate : c.data_bitrate) = static_cast<long>(d);
    } else if (key == "restart_ms") {
      const double d = number(0.0);
      if (d != std::floor(d) || d > 60000)
        fail(v, dotted, "must be an integer in 0..60000 ms (0: no automatic restart)");
      c.restart_ms = static_cast<long>(d);
    } else if (key == "e2e") {
      if (!v.IsMap()) fail(v, dotted, "must be a map {max_delta_counter, resync_frames}");
      for (const auto& e : v) {
        const std::string ekey = e.first.as<std::string>();
        const std::string edotted = dotted + "." + ekey;
        auto integer = [&](int lo, int hi) {
          double d = 0;
          try {
            d = e.second.as<double>();
          } catch (const YAML::Exception&) {
            fail(e.second, edotted, "expected an integer");
          }
          if (!std::isfinite(d) || d != std::floor(d) || d < lo || d > hi)
            fail(e.second, edotted, "must be an integer in " + std::to_string(lo) + ".." + std::to_string(hi));
          return static_cast<int>(d);
        };
        if (ekey == "max_delta_counter")
          c.e2e.max_delta = integer(1, 7);
        else if (ekey == "resync_frames")
          c.e2e.resync_frames = integer(2, 15);
        else
          fail(e.first, edotted, "unknown key (valid: max_delta_counter, resync_frames)");
      }
    } else if (key == "servo") {
      // Read by the fin-servo emulator (parseServoConfig).
    } else {
      fail(kv.first, dotted,
           "unknown key (valid: enabled, iface, dbc, feedback_timeout_s, max_tx_retries, tx_retry_backoff_s, "
           "reopen_period_s, heartbeat_period_s, log, actuator_source, fd, bitrate, data_bitrate, restart_ms, e2e, "
           "servo)");
    }
  }
  if (c.actuator_source == "can" && !c.enabled)
    fail(can["actuator_source"], "can.actuator_source", "'can' needs can.enabled: true");
  if (c.max_tx_retries > 0 && c.max_tx_retries * c.tx_retry_backoff_s > 0.004)
    fail(can["max_tx_retries"] ? can["max_tx_retries"] : can["tx_retry_backoff_s"], "can.max_tx_retries",
         "times can.tx_retry_backoff_s exceeds 4 ms (half a control period)");
  if (c.data_bitrate > 0 && !c.fd) fail(can["data_bitrate"], "can.data_bitrate", "needs can.fd: true");
  if (c.data_bitrate > 0 && c.bitrate == 0)
    fail(can["data_bitrate"], "can.data_bitrate", "needs can.bitrate (the arbitration bit rate)");
  return c;
}

std::vector<std::vector<std::string>> ipLinkSetupCommands(const CanLinkConfig& c, const std::string& ip) {
  if (c.bitrate <= 0 && c.restart_ms < 0) return {};
  std::vector<std::string> type = {ip, "link", "set", "dev", c.iface, "type", "can"};
  if (c.bitrate > 0) {
    type.insert(type.end(), {"bitrate", std::to_string(c.bitrate)});
    if (c.fd && c.data_bitrate > 0) type.insert(type.end(), {"dbitrate", std::to_string(c.data_bitrate)});
    type.insert(type.end(), {"fd", c.fd ? "on" : "off"});
  }
  if (c.restart_ms >= 0) type.insert(type.end(), {"restart-ms", std::to_string(c.restart_ms)});
  return {{ip, "link", "set", "dev", c.iface, "down"}, type, {ip, "link", "set", "dev", c.iface, "up"}};
}

void applyErrorFrame(const CanFrame& f, CanLinkStats& s) {
  // linux/can/error.h: the class in the id, details in the data bytes.
  constexpr uint32_t kLostArb = 0x002, kCrtl = 0x004, kProt = 0x008, kAck = 0x020, kBusOff = 0x040, kBusError = 0x080,
                     kRestarted = 0x100;
  constexpr uint8_t kRxWarning = 0x04, kTxWarning = 0x08, kRxPassive = 0x10, kTxPassive = 0x20, kActive = 0x40;
  (void)kLostArb;
  ++s.rx_error_frames;
  if (f.id & (kProt | kAck | kBusError)) ++s.bus_errors;
  auto enter = [&](const char* state, uint64_t& counter) {
    if (s.bus_state != state) ++counter;
    s.bus_state = state;
  };
  if (f.id & kCrtl) {
    const uint8_t d1 = f.dlc > 1 ? f.data[1] : 0;
    if (d1 & (kRxPassive | kTxPassive))
      enter("error-passive", s.bus_error_passive);
    else if (d1 & (kRxWarning | kTxWarning))
      enter("error-warning", s.bus_error_warning);
    else if (d1 & kActive)
      s.bus_state = "error-active";
  }
  if (f.id & kBusOff) enter("bus-off", s.bus_off);
  if (f.id & kRestarted) {
    ++s.bus_restarts;
    s.bus_state = "error-active";
  }
}

std::string statsJson(const CanLinkStats& s) {
  std::ostringstream os;
  os << "{\"tx_frames\": " << s.tx_frames << ", \"tx_commands\": " << s.tx_commands
     << ", \"tx_heartbeats\": " << s.tx_heartbeats << ", \"tx_dropped_enobufs\": " << s.tx_dropped_enobufs
     << ", \"tx_retries\": " << s.tx_retries << ", \"tx_failed_down\": " << s.tx_failed_down
     << ", \"tx_failed_other\": " << s.tx_failed_other << ", \"tx_failed_injected\": " << s.tx_failed_injected
     << ", \"commands_saturated\": " << s.commands_saturated << ", \"commands_invalid\": " << s.commands_invalid
     << ", \"rx_frames\": " << s.rx_frames << ", \"rx_feedback\": " << s.rx_feedback
     << ", \"rx_accepted\": " << s.rx_accepted << ", \"rx_foreign\": " << s.rx_foreign
     << ", \"rx_malformed\": " << s.rx_malformed << ", \"rx_crc_errors\": " << s.rx_crc_errors
     << ", \"rx_counter_errors\": " << s.rx_counter_errors << ", \"rx_out_of_range\": " << s.rx_out_of_range
     << ", \"rx_rejected\": " << s.rx_rejected << ", \"rx_rejected_dlc\": " << s.rx_rejected_dlc
     << ", \"rx_rejected_crc\": " << s.rx_rejected_crc << ", \"rx_rejected_reserved\": " << s.rx_rejected_reserved
     << ", \"rx_rejected_range\": " << s.rx_rejected_range << ", \"rx_rejected_repeated\": " << s.rx_rejected_repeated
     << ", \"rx_rejected_stale\": " << s.rx_rejected_stale << ", \"rx_rejected_skipped\": " << s.rx_rejected_skipped
     << ", \"rx_resyncs\": " << s.rx_resyncs << ", \"rx_lost\": " << s.rx_lost
     << ", \"servo_rejected\": " << s.servo_rejected;
  for (int r = 1; r < kE2EReasonCount; ++r)
    os << ", \"servo_rejected_" << reasonName(static_cast<E2EReason>(r)) << "\": " << s.servo_rejected_by_reason[r];
  os << ", \"feedback_timeouts\": " << s.feedback_timeouts << ", \"iface_down_events\": " << s.iface_down_events
     << ", \"iface_recoveries\": " << s.iface_recoveries << ", \"rx_dropped_overflow\": " << s.rx_dropped_overflow
     << ", \"rx_hw_timestamps\": " << s.rx_hw_timestamps << ", \"rx_error_frames\": " << s.rx_error_frames
     << ", \"bus_errors\": " << s.bus_errors << ", \"bus_error_warning\": " << s.bus_error_warning
     << ", \"bus_error_passive\": " << s.bus_error_passive << ", \"bus_off\": " << s.bus_off
     << ", \"bus_restarts\": " << s.bus_restarts << ", \"bus_state\": \"" << s.bus_state << "\"}";
  return os.str();
}

GatewayCanLink::GatewayCanLink(const CanLinkConfig& config, const std::string& log_path,
                               std::unique_ptr<CanSocket> socket, Clock* clock)
    : cfg_(config),
      protocol_(loadDbc(config.dbc_path)),
      socket_(socket ? std::move(socket) : makeSocketCanSocket()),
      clock_(clock ? *clock : systemClock()),
      fb_counter_check_(config.e2e) {
  // Throws with the path if the run directory is not writable.
  if (!log_path.empty()) log_ = std::make_unique<CanLogWriter>(log_path);
  // Kernel filters: only the servo's feedback (and the controller's error frames) is queued on the
  // socket, so foreign traffic costs nothing and cannot overflow the receive queue.
  CanSocketOptions o;
  const MessageDef* fb = protocol_.dbc().findMessage(kFeedbackMessage);
  o.filters = {exactIdFilter(protocol_.feedbackId(), fb->extended)};
  o.error_frames = true;
  o.fd = cfg_.fd;
  socket_->setOptions(o);
  setUpInterface();  // can.bitrate / can.restart_ms on a real interface (nothing when not asked)
  ensureOpen();
}

void GatewayCanLink::setUpInterface() {
  const auto cmds = ipLinkSetupCommands(cfg_, "");
  if (cmds.empty()) return;
  std::string ip = "ip";
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"})
    if (::access(p, X_OK) == 0) {
      ip = p;
      break;
    }
  // The interface's kind: vcan (nothing to set), can (a controller), or not a CAN interface.
  std::string kind;
  if (std::FILE* p = ::popen((ip + " -details -json link show dev " + cfg_.iface + " 2>/dev/null").c_str(), "r")) {
    char buf[4096];
    std::string out;
    size_t n = 0;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    ::pclose(p);
    const size_t k = out.find("\"info_kind\":\"");
    if (k != std::string::npos) kind = out.substr(k + 13, out.find('"', k + 13) - (k + 13));
  }
  if (kind == "vcan") {
    setup_report_ = cfg_.iface + " is a virtual CAN interface (vcan): can.bitrate / can.restart_ms not applied";
    return;
  }
  if (kind != "can") {
    setup_report_ =
        cfg_.iface + ": not a CAN controller interface (kind '" + kind + "'): can.bitrate / can.restart_ms not applied";
    return;
  }
  std::string done;
  for (auto cmd : ipLinkSetupCommands(cfg_, ip)) {
    std::string line;
    for (const auto& a : cmd) line += (line.empty() ? "" : " ") + a;
    if (std::system((line + " 2>&1").c_str()) != 0) {
      setup_report_ = cfg_.iface + ": '" + line + "' failed (needs root or CAP_NET_ADMIN)";
      return;
    }
    done = line;
  }
  setup_report_ = cfg_.iface + ": set up with '" + done + "'";
}

GatewayCanLink::~GatewayCanLink() = default;

void GatewayCanLink::markDown(int err, const char* during) {
  socket_->close();
  up_ = false;
  if (!down_reported_) {
    ++stats_.iface_down_events;
    down_reported_ = true;
  }
  std::ostringstream os;
  os << "CAN interface " << cfg_.iface << ": " << describe(err) << " (" << during << "); retrying every "
     << cfg_.reopen_period_s << " s";
  last_error_ = os.str();
  next_reopen_ = clock_.now() + cfg_.reopen_period_s;
}

bool GatewayCanLink::ensureOpen() {
  if (up_ && socket_->isOpen()) return true;
  if (down_reported_ && clock_.now() < next_reopen_) return false;
  const int err = socket_->open(cfg_.iface);
  if (err != 0) {
    markDown(err, "open");
    return false;
  }
  up_ = true;
  drops_.reset();  // a new socket counts from 0
  if (down_reported_) ++stats_.iface_recoveries;
  down_reported_ = false;
  ever_up_ = true;
  last_error_.clear();
  return true;
}

int GatewayCanLink::transmit(const CanFrame& classic) {
  CanFrame frame = classic;
  if (cfg_.fd) {  // can.fd: the same payload as a CAN FD frame with bit rate switch
    frame.fd = true;
    frame.fd_flags = CanFrame::kFdBrs;
  }
  if (tx_fail_injected_) {
    ++stats_.tx_failed_injected;
    return ECANCELED;
  }
  if (!ensureOpen()) {
    ++stats_.tx_failed_down;
    return ENETDOWN;
  }
  int err = socket_->send(frame);
  // ENOBUFS: the interface's queue (qdisc) is full; EAGAIN: the socket's send buffer is. Both clear
  // as the bus drains, so a few short retries recover most frames without stalling the loop.
  for (int r = 0; (err == ENOBUFS || err == EAGAIN) && r < cfg_.max_tx_retries; ++r) {
    ++stats_.tx_retries;
    clock_.sleepFor(cfg_.tx_retry_backoff_s);
    err = socket_->send(frame);
  }
  if (err == 0) {
    ++stats_.tx_frames;
    if (log_) log_->write(cfg_.iface, frame);
    return 0;
  }
  if (err == ENOBUFS || err == EAGAIN) {
    ++stats_.tx_dropped_enobufs;
  } else if (isDownError(err)) {
    ++stats_.tx_failed_down;
    markDown(err, "send");
  } else {
    ++stats_.tx_failed_other;
    last_error_ = "CAN interface " + cfg_.iface + ": send: " + describe(err);
  }
  return err;
}

SendResult GatewayCanLink::sendFinCommand(double t, const Vec2& deflections) {
  SendResult res;
  Vec2 cmd = deflections;
  if (!std::isfinite(cmd[0]) || !std::isfinite(cmd[1])) {
    // Never encode NaN/Inf: hold the last valid command (or neutral if there was none) so that the
    // servo keeps receiving a sequence of valid frames.
    ++stats_.commands_invalid;
    res.flags.invalid = true;
    cmd = last_valid_cmd_.value_or(Vec2::Zero());
  } else {
    last_valid_cmd_ = cmd;
  }
  EncodeFlags flags;
  const CanFrame frame = protocol_.encodeFinCommand(cmd, cmd_counter_, &flags);
  res.flags.saturated_f = flags.saturated_f;
  res.flags.saturated_c = flags.saturated_c;
  if (flags.saturated_f || flags.saturated_c) ++stats_.commands_saturated;
  const uint8_t counter = cmd_counter_;
  cmd_counter_ = (cmd_counter_ + 1) & 0x0F;  // the counter advances even if the frame is lost
  res.error = transmit(frame);
  res.sent = res.error == 0;
  if (res.sent) ++stats_.tx_commands;
  last_sent_counter_ = res.sent ? std::optional<uint8_t>(counter) : std::nullopt;

  if (cfg_.heartbeat_period_s > 0 && (!next_heartbeat_t_ || t >= *next_heartbeat_t_ - 1e-9)) {
    Heartbeat hb;
    // Degraded: a link error is active, or frames were lost / corrupted since the last heartbeat.
    const uint64_t errors = stats_.tx_dropped_enobufs + stats_.tx_failed_down + stats_.tx_failed_other +
                            stats_.rx_crc_errors + stats_.rx_counter_errors + stats_.rx_malformed +
                            stats_.rx_rejected_reserved + stats_.rx_rejected_range + stats_.rx_dropped_overflow +
                            stats_.rx_error_frames;
    const bool degraded =
        !last_error_.empty() || errors != errors_at_last_heartbeat_ || stats_.bus_state != "error-active";
    errors_at_last_heartbeat_ = errors;
    hb.rx_overflow = static_cast<uint32_t>(std::min<uint64_t>(stats_.rx_dropped_overflow, 255));
    hb.state = degraded ? 2 : 1;
    hb.counter = hb_counter_;
    hb_counter_ = (hb_counter_ + 1) & 0x0F;
    hb.tx_dropped = static_cast<uint32_t>(std::min<uint64_t>(stats_.tx_dropped_enobufs + stats_.tx_failed_down, 65535));
    hb.rx_errors =
        static_cast<uint32_t>(std::min<uint64_t>(stats_.rx_crc_errors + stats_.rx_counter_errors + stats_.rx_malformed +
                                                     stats_.rx_rejected_reserved + stats_.rx_rejected_range,
                                                 65535));
    if (transmit(protocol_.encodeHeartbeat(hb)) == 0) ++stats_.tx_heartbeats;
    next_heartbeat_t_ = (next_heartbeat_t_ ? *next_heartbeat_t_ : t) + cfg_.heartbeat_period_s;
    if (*next_heartbeat_t_ <= t) next_heartbeat_t_ = t + cfg_.heartbeat_period_s;  // after a long gap
  }
  return res;
}

void GatewayCanLink::handleFrame(const CanFrame& frame, const RxInfo& info, CanPollResult& out) {
  ++stats_.rx_frames;
  if (info.hardware) ++stats_.rx_hw_timestamps;
  if (log_) {  // stamped when the frame arrived (kernel or hardware), as candump -l
    if (info.has_stamp)
      log_->write(cfg_.iface, frame, info.sec, info.nsec);
    else
      log_->write(cfg_.iface, frame);
  }
  if (frame.error) {
    applyErrorFrame(frame, stats_);
    return;
  }
  if (frame.id != protocol_.feedbackId() || frame.extended != protocol_.dbc().findMessage(kFeedbackMessage)->extended) {
    ++stats_.rx_foreign;
    return;
  }
  FrameCheck chk;
  ActuatorFeedback fb;
  fb.values = protocol_.decodeFeedback(frame, &chk);
  if (!chk.length_ok) {
    ++stats_.rx_malformed;
    reject(E2EReason::kDlc);
    return;
  }
  ++stats_.rx_feedback;
  fb.rx_time = clock_.now();
  fb.crc_ok = chk.crc_ok;
  fb.in_range = chk.in_range;
  fb.reason = chk.reason();
  if (fb.reason == E2EReason::kCrc) ++stats_.rx_crc_errors;
  if (fb.reason == E2EReason::kRange) ++stats_.rx_out_of_range;
  if (fb.reason == E2EReason::kOk) {
    // the counter rule's reference is the last accepted frame's counter
    const std::optional<uint8_t>& last = fb_counter_check_.reference();
    if (last && !counterInSequence(*last, fb.values.counter)) {
      fb.counter_ok = false;
      ++stats_.rx_counter_errors;
    }
    // Only frames that passed checks 1-4 reach the counter rule; rejected ones never move it.
    fb.reason = fb_counter_check_.check(fb.values.counter);
    if (fb.reason == E2EReason::kOk) {
      stats_.rx_lost += fb_counter_check_.lastLost();
      if (fb_counter_check_.lastWasResync()) ++stats_.rx_resyncs;
      ++stats_.rx_accepted;
      latest_ = fb;
      if (fb.values.status.cmd_rejected) {
        const E2EReason why = fb.values.cmd_reject_reason;
        ++stats_.servo_rejected;
        ++stats_.servo_rejected_by_reason[static_cast<int>(why)];
        if (auto line = servo_reporter_.onReject(clock_.now(), "CAN FIN_CMD (reported by the servo)", why,
                                                 stats_.servo_rejected))
          reports_.push_back(*line + "; the servo keeps its last accepted command");
      }
    }
  }
  if (fb.reason != E2EReason::kOk) reject(fb.reason);
  out.feedback.push_back(fb);
}

void GatewayCanLink::reject(E2EReason r) {
  ++stats_.rx_rejected;
  switch (r) {
    case E2EReason::kDlc:
      ++stats_.rx_rejected_dlc;
      break;
    case E2EReason::kCrc:
      ++stats_.rx_rejected_crc;
      break;
    case E2EReason::kReserved:
      ++stats_.rx_rejected_reserved;
      break;
    case E2EReason::kRange:
      ++stats_.rx_rejected_range;
      break;
    case E2EReason::kRepeated:
      ++stats_.rx_rejected_repeated;
      break;
    case E2EReason::kStale:
      ++stats_.rx_rejected_stale;
      break;
    case E2EReason::kSkipped:
      ++stats_.rx_rejected_skipped;
      break;
    case E2EReason::kOk:
      break;
  }
  if (auto line = reporter_.onReject(clock_.now(), "CAN ACT_FB", r, stats_.rx_rejected))
    reports_.push_back(*line + "; the last accepted feedback is kept");
}

std::optional<ActuatorFeedback> GatewayCanLink::awaitCommandAnswer(double timeout_s) {
  if (!last_sent_counter_) {
    ++stats_.feedback_timeouts;
    return std::nullopt;
  }
  const double deadline = clock_.now() + timeout_s;
  while (true) {
    const double left = deadline - clock_.now();
    const uint64_t timeouts = stats_.feedback_timeouts;
    const CanPollResult r = poll(left > 0 ? left : 0.0);
    stats_.feedback_timeouts = timeouts;  // counted once, below
    for (const auto& fb : r.feedback)
      if (fb.usable() && fb.values.cmd_counter_echo == *last_sent_counter_) return fb;
    if (!r.iface_up || clock_.now() >= deadline) break;
  }
  ++stats_.feedback_timeouts;
  return std::nullopt;
}

CanPollResult GatewayCanLink::poll(double wait_s) {
  CanPollResult out;
  if (!ensureOpen()) {
    if (wait_s > 0) ++stats_.feedback_timeouts;
    return out;
  }
  const double deadline = clock_.now() + wait_s;
  bool got_feedback = false;
  while (true) {
    int timeout_ms = 0;
    if (wait_s > 0 && !got_feedback) {
      const double left = deadline - clock_.now();
      if (left > 0) timeout_ms = std::max(1, static_cast<int>(std::ceil(left * 1000.0)));
    }
    CanFrame f;
    RxInfo info;
    const int err = socket_->receive(f, timeout_ms, &info);
    if (const uint32_t lost = drops_.lostBefore(err, info)) {
      stats_.rx_dropped_overflow += lost;
      if (log_) log_->writeDropCount(cfg_.iface, lost, info.drops);
    }
    if (err == 0) {
      const size_t before = out.feedback.size();
      handleFrame(f, info, out);
      if (out.feedback.size() > before) got_feedback = true;
      continue;
    }
    if (err == EBADMSG) {
      ++stats_.rx_frames;
      ++stats_.rx_malformed;
      continue;
    }
    if (err == EAGAIN) {
      if (timeout_ms == 0) break;  // nothing more now, and no (more) waiting wanted
      continue;                    // poll timed out: the next pass computes left <= 0 and exits
    }
    if (isDownError(err))
      markDown(err, "receive");
    else
      last_error_ = "CAN interface " + cfg_.iface + ": receive: " + describe(err);
    break;
  }
  if (wait_s > 0 && !got_feedback) ++stats_.feedback_timeouts;
  out.iface_up = up_;
  return out;
}

}  // namespace scv::can
