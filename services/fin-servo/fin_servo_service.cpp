#include "fin_servo_service.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>

#include "scv/can/dbc.hpp"
#include "scv/can/gateway_link.hpp"
#include "scv/can/parse_number.hpp"

namespace scv::services {

const char* const kFinServoUsage =
    "usage: scv-fin-servo [--scenario FILE] [--iface IFACE] [--dbc FILE] [--mode lockstep|realtime]\n"
    "                     [--log FILE] [--stats FILE] [--duration S] [--tau S] [--rate RAD_S] [--travel RAD]\n"
    "                     [--period S] [--command-timeout S] [--fd]\n"
    "  --scenario: a (resolved) scenario; its can.iface, can.dbc, can.fd, can.e2e and can.servo sections are used.\n"
    "  --stats: the counters (commands, rejections per reason, ...) as JSON when the servo stops.\n"
    "  --fd: CAN FD (CANFD_MTU socket, feedback as FD frames), as the scenario's can.fd.\n"
    "  Options given on the command line override the scenario.\n";

namespace {
double number(const std::string& opt, const std::string& v) {
  const std::optional<double> d = scv::can::parseNumber(v);
  if (!d || !std::isfinite(*d) || *d < 0) throw scv::can::CanConfigError(opt + " '" + v + "' must be a number >= 0");
  return *d;
}
}  // namespace

FinServoOptions parseFinServoArgs(const std::vector<std::string>& args) {
  FinServoOptions o;
  o.dbc = std::string(SCV_SOURCE_DIR) + "/config/can/supercav.dbc";
  // The scenario first, so that explicit options override it wherever they appear.
  for (size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] != "--scenario") continue;
    const std::string& file = args[i + 1];
    YAML::Node root;
    try {
      root = YAML::LoadFile(file);
    } catch (const YAML::Exception& e) {
      throw scv::can::CanConfigError(file + ": " + e.what());
    }
    const auto link = scv::can::parseCanLinkConfig(root["can"], file, SCV_SOURCE_DIR);
    o.iface = link.iface;
    o.dbc = link.dbc_path;
    o.fd = link.fd;
    o.e2e = link.e2e;
    if (root["can"] && root["can"]["servo"]) o.servo = scv::can::parseServoConfig(root["can"]["servo"], file);
  }
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) throw scv::can::CanConfigError(a + " needs a value");
      return args[++i];
    };
    if (a == "--scenario")
      value();
    else if (a == "--iface")
      o.iface = value();
    else if (a == "--dbc")
      o.dbc = value();
    else if (a == "--mode") {
      o.mode = value();
      if (o.mode != "lockstep" && o.mode != "realtime")
        throw scv::can::CanConfigError("--mode must be lockstep or realtime");
    } else if (a == "--fd")
      o.fd = true;
    else if (a == "--log")
      o.log = value();
    else if (a == "--stats")
      o.stats = value();
    else if (a == "--command-timeout")
      o.servo.command_timeout_s = number(a, value());
    else if (a == "--duration")
      o.duration_s = number(a, value());
    else if (a == "--tau")
      o.servo.time_constant_s = number(a, value());
    else if (a == "--rate")
      o.servo.rate_limit_rad_s = number(a, value());
    else if (a == "--travel")
      o.servo.travel_rad = number(a, value());
    else if (a == "--period") {
      o.servo.period_s = number(a, value());
      if (o.servo.period_s <= 0) throw scv::can::CanConfigError("--period must be > 0");
    } else
      throw scv::can::CanConfigError("unknown option '" + a + "'");
  }
  return o;
}

FinServoService::FinServoService(const FinServoOptions& o)
    : opt_(o),
      protocol_(scv::can::loadDbc(o.dbc)),
      socket_(scv::can::makeSocketCanSocket()),
      clock_(scv::can::systemClock()),
      counter_check_(o.e2e),
      model_(o.servo) {
  if (!o.log.empty()) log_ = std::make_unique<scv::can::CanLogWriter>(o.log);
  // Kernel filters: only FIN_CMD (and error frames) reach the socket; heartbeats and foreign
  // traffic are not queued, so they cannot overflow it.
  scv::can::CanSocketOptions so;
  so.filters = {scv::can::exactIdFilter(protocol_.finCommandId(), false)};
  so.error_frames = true;
  so.fd = o.fd;
  socket_->setOptions(so);
}

int FinServoService::receive(scv::can::CanFrame& f, int timeout_ms, scv::can::RxInfo& info) {
  const int err = socket_->receive(f, timeout_ms, &info);
  if (const uint32_t lost = drops_.lostBefore(err, info)) {
    st_.rx_dropped_overflow += lost;
    if (log_) log_->writeDropCount(opt_.iface, lost, info.drops);
  }
  return err;
}

int FinServoService::Run(const volatile int& stop) {
  const double t_end = opt_.duration_s > 0 ? clock_.now() + opt_.duration_s : 0.0;
  double next_tick = clock_.now() + opt_.servo.period_s;
  last_cmd_time_ = clock_.now();
  while (!stop && (t_end == 0.0 || clock_.now() < t_end)) {
    if (!socket_->isOpen() && !reopen()) {
      clock_.sleepFor(0.2);
      continue;
    }
    if (opt_.mode == "lockstep")
      runLockstepOnce();
    else
      runRealtimePeriod(next_tick);
  }
  std::cerr << "scv-fin-servo: commands=" << st_.commands << " rejected=" << st_.rejected;
  for (int r = 1; r < scv::can::kE2EReasonCount; ++r)
    std::cerr << " rejected_" << scv::can::reasonName(static_cast<scv::can::E2EReason>(r)) << "="
              << st_.by_reason.by_reason[r];
  std::cerr << " resyncs=" << st_.by_reason.resyncs << " counter_errors=" << st_.counter_errors
            << " timeouts=" << st_.timeouts << " feedback_sent=" << st_.sent << " feedback_dropped=" << st_.dropped
            << " overruns=" << st_.overruns << " rx_dropped_overflow=" << st_.rx_dropped_overflow
            << " error_frames=" << st_.bus.rx_error_frames << " bus_off=" << st_.bus.bus_off
            << " error_passive=" << st_.bus.bus_error_passive << " restarts=" << st_.bus.bus_restarts
            << " bus_state=" << st_.bus.bus_state << "\n";
  if (!opt_.stats.empty()) {
    std::ofstream f(opt_.stats);
    f << finServoStatsJson(st_) << "\n";
    if (!f) {
      std::cerr << "scv-fin-servo: cannot write " << opt_.stats << "\n";
      return 1;
    }
  }
  return 0;
}

// One model step of can.servo.period_s per command frame, answered at once: a lockstep bench over
// CAN stays deterministic.
void FinServoService::runLockstepOnce() {
  scv::can::CanFrame f;
  scv::can::RxInfo info;
  const int err = receive(f, 100, info);
  if (err == 0) {
    if (handle(f, info)) answer(opt_.servo.period_s);
  } else if (err != EAGAIN && err != EBADMSG) {
    lost(err);
  }
}

// Drain what arrived, then step and answer on the absolute schedule (CmdTimeout when commands stop).
void FinServoService::runRealtimePeriod(double& next_tick) {
  while (true) {
    const int left_ms = static_cast<int>((next_tick - clock_.now()) * 1000.0);
    scv::can::CanFrame f;
    scv::can::RxInfo info;
    const int err = receive(f, std::max(0, left_ms), info);
    if (err == 0) {
      handle(f, info);
      continue;
    }
    if (err != EAGAIN && err != EBADMSG) {
      lost(err);
      break;
    }
    if (err == EAGAIN && left_ms <= 0) {
      clock_.sleepUntil(next_tick);  // the sub-millisecond rest: sleep, do not spin
      break;
    }
  }
  const bool timed_out = clock_.now() - last_cmd_time_ > opt_.servo.command_timeout_s;
  if (timed_out && !status_.cmd_timeout) {
    // Fail-safe: no accepted command for command_timeout_s: hold the position where it is.
    ++st_.timeouts;
    command_ = model_.position();
    std::cerr << "scv-fin-servo: no accepted FIN_CMD for " << opt_.servo.command_timeout_s
              << " s: command timeout, position held\n";
  }
  status_.cmd_timeout = timed_out;
  answer(opt_.servo.period_s);
  next_tick += opt_.servo.period_s;
  if (next_tick < clock_.now()) ++st_.overruns, next_tick = clock_.now() + opt_.servo.period_s;
}

bool FinServoService::reopen() {
  const int err = socket_->open(opt_.iface);
  if (err == 0) {
    drops_.reset();  // a new socket counts from 0
    if (reported_down_) std::cerr << "scv-fin-servo: " << opt_.iface << " is back\n";
    reported_down_ = false;
    return true;
  }
  if (!reported_down_)
    std::cerr << "scv-fin-servo: cannot open " << opt_.iface << ": " << std::strerror(err) << "; retrying\n";
  reported_down_ = true;
  return false;
}

void FinServoService::lost(int err) {
  std::cerr << "scv-fin-servo: " << opt_.iface << ": " << std::strerror(err) << "\n";
  socket_->close();
  reported_down_ = true;
}

bool FinServoService::handle(const scv::can::CanFrame& f, const scv::can::RxInfo& info) {
  if (log_) {  // stamped when the frame arrived, as candump -l
    if (info.has_stamp)
      log_->write(opt_.iface, f, info.sec, info.nsec);
    else
      log_->write(opt_.iface, f);
  }
  if (f.error) {
    scv::can::applyErrorFrame(f, st_.bus);
    return false;
  }
  if (f.id != protocol_.finCommandId() || f.extended) return false;  // heartbeats and foreign frames
  scv::can::FrameCheck chk;
  const scv::can::FinCommand cmd = protocol_.decodeFinCommand(f, &chk);
  ++st_.commands;
  scv::can::E2EReason r = chk.reason();
  if (r == scv::can::E2EReason::kOk) r = counter_check_.check(cmd.counter);
  if (r != scv::can::E2EReason::kOk) {
    reject(r);
    return true;
  }
  if (counter_check_.lastWasResync()) ++st_.by_reason.resyncs;
  st_.by_reason.lost += counter_check_.lastLost();
  // accepted out of sequence: after lost frames, or a resynchronisation
  if (counter_check_.lastLost() > 0 || counter_check_.lastWasResync()) ++st_.counter_errors;
  status_.cmd_rejected = false;
  reject_reason_ = scv::can::E2EReason::kOk;
  command_ = cmd.deflection;
  applied_counter_ = cmd.counter;
  last_cmd_time_ = clock_.now();
  return true;
}

// A rejected command is never applied: the last accepted one stays in force (until the command
// timeout, real time), the answer says why.
void FinServoService::reject(scv::can::E2EReason r) {
  ++st_.rejected;
  st_.by_reason.add(r);
  status_.cmd_rejected = true;
  reject_reason_ = r;
  if (auto line = reporter_.onReject(clock_.now(), "CAN FIN_CMD", r, st_.rejected))
    std::cerr << "scv-fin-servo: " << *line << "; the last accepted command is kept\n";
}

std::string finServoStatsJson(const FinServoStats& s) {
  std::ostringstream os;
  os << "{\"commands\": " << s.commands << ", \"rejected\": " << s.rejected;
  for (int r = 1; r < scv::can::kE2EReasonCount; ++r)
    os << ", \"rejected_" << scv::can::reasonName(static_cast<scv::can::E2EReason>(r))
       << "\": " << s.by_reason.by_reason[r];
  os << ", \"resyncs\": " << s.by_reason.resyncs << ", \"lost\": " << s.by_reason.lost
     << ", \"counter_errors\": " << s.counter_errors << ", \"timeouts\": " << s.timeouts
     << ", \"feedback_sent\": " << s.sent << ", \"feedback_dropped\": " << s.dropped << ", \"overruns\": " << s.overruns
     << ", \"rx_dropped_overflow\": " << s.rx_dropped_overflow << ", \"rx_error_frames\": " << s.bus.rx_error_frames
     << ", \"bus_error_passive\": " << s.bus.bus_error_passive << ", \"bus_off\": " << s.bus.bus_off
     << ", \"bus_restarts\": " << s.bus.bus_restarts << ", \"bus_state\": \"" << s.bus.bus_state << "\"}";
  return os.str();
}

void FinServoService::answer(double dt) {
  const scv::can::ServoOutput out = model_.step(dt, command_);
  scv::can::ActuatorFeedbackValues fb;
  fb.measured = out.position;
  fb.status = status_;
  fb.status.fin_travel_limit = out.travel_limited[0];
  fb.status.cav_travel_limit = out.travel_limited[1];
  fb.status.fin_rate_limit = out.rate_limited[0];
  fb.status.cav_rate_limit = out.rate_limited[1];
  fb.cmd_counter_echo = applied_counter_;
  fb.cmd_reject_reason = reject_reason_;
  fb.counter = counter_;
  counter_ = (counter_ + 1) & 0x0F;
  scv::can::CanFrame frame = protocol_.encodeFeedback(fb);
  if (opt_.fd) {
    frame.fd = true;
    frame.fd_flags = scv::can::CanFrame::kFdBrs;
  }
  int err = socket_->send(frame);
  for (int r = 0; (err == ENOBUFS || err == EAGAIN) && r < 3; ++r) {
    clock_.sleepFor(0.0002);
    err = socket_->send(frame);
  }
  if (err == 0) {
    ++st_.sent;
    if (log_) log_->write(opt_.iface, frame);
  } else if (err == ENOBUFS || err == EAGAIN) {
    ++st_.dropped;
  } else {
    lost(err);
  }
}

}  // namespace scv::services
