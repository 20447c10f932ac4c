#pragma once
// scv-fin-servo: the fin servo emulator. Receives FIN_CMD frames, steps the servo model (lag, rate
// limit, travel) and answers with ACT_FB frames, like the actuator hardware of a rig would.
//   lockstep (default): one model step of can.servo.period_s per valid command, answered at once,
//                       so a lockstep bench over CAN stays deterministic;
//   realtime:           steps on its own absolute-deadline timer every period_s with the latest
//                       command and sends feedback each period; CmdTimeout when commands stop.
// Bad command frames (CRC, length) are answered with CmdRejected and the previous command kept.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "scv/can/can_socket.hpp"
#include "scv/can/candump_log.hpp"
#include "scv/can/gateway_link.hpp"
#include "scv/can/protocol.hpp"
#include "scv/can/servo_model.hpp"

namespace scv::services {

extern const char* const kFinServoUsage;

struct FinServoOptions {
  std::string iface = "vcan0";
  std::string dbc;  // default: the repository's config/can/supercav.dbc
  std::string mode = "lockstep";
  std::string log;
  double duration_s = 0;  // 0: until SIGTERM/SIGINT
  bool fd = false;        // CAN FD: answers as FD frames, CANFD_MTU socket (scenario can.fd, --fd)
  scv::can::ServoConfig servo;
};

// --scenario first (its can.iface, can.dbc and can.servo), then the options, which override it.
// Throws scv::can::CanConfigError on bad input (exit 2).
FinServoOptions parseFinServoArgs(const std::vector<std::string>& args);

class FinServoService {
 public:
  explicit FinServoService(const FinServoOptions& o);
  // Until `stop` is set (SIGTERM/SIGINT) or --duration has passed.
  int Run(const volatile int& stop);

 private:
  void runLockstepOnce();
  void runRealtimePeriod(double& next_tick);
  bool reopen();
  void lost(int err);
  // True for a FIN_CMD frame (valid or rejected): one that the servo answers in lockstep.
  bool handle(const scv::can::CanFrame& f, const scv::can::RxInfo& info);
  // receive() with the drop counter and error frames accounted for.
  int receive(scv::can::CanFrame& f, int timeout_ms, scv::can::RxInfo& info);
  void answer(double dt);

  // parameters
  FinServoOptions opt_;
  scv::can::CanProtocol protocol_;
  // subscriptions (FIN_CMD) and publications (ACT_FB): one raw CAN socket, and its log
  std::unique_ptr<scv::can::CanSocket> socket_;
  std::unique_ptr<scv::can::CanLogWriter> log_;
  scv::can::Clock& clock_;
  // the servo
  scv::can::ServoModel model_;
  Eigen::Vector2d command_ = Eigen::Vector2d::Zero();
  scv::can::ServoStatus status_;
  std::optional<uint8_t> last_counter_;
  uint8_t counter_ = 0;
  uint8_t applied_counter_ = 0;  // echoed in ACT_FB.CmdCounterEcho
  double last_cmd_time_ = 0;
  bool reported_down_ = false;
  // perf counters
  uint64_t commands_ = 0, rejected_ = 0, counter_errors_ = 0, sent_ = 0, dropped_ = 0, overruns_ = 0;
  uint64_t rx_dropped_overflow_ = 0;  // SO_RXQ_OVFL: frames the kernel dropped on the socket
  uint32_t socket_drops_ = 0;         // that counter's last value on the open socket
  scv::can::CanLinkStats bus_;        // error frames and bus state (the bus_* fields)
};

}  // namespace scv::services
