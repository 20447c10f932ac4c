#pragma once
// scv-fin-servo: the fin servo emulator. Receives FIN_CMD frames, steps the servo model (lag, rate
// limit, travel) and answers with ACT_FB frames, like the actuator hardware of a rig would.
//   lockstep (default): one model step of can.servo.period_s per valid command, answered at once,
//                       so a lockstep bench over CAN stays deterministic;
//   realtime:           steps on its own absolute-deadline timer every period_s with the latest
//                       command and sends feedback each period; CmdTimeout when commands stop.
// Command frames failing an end-to-end check (scv/can/e2e.hpp: DLC, CRC with the data ID, reserved
// bits, DBC range, counter rule) are never applied: the answer carries CmdRejected and
// CmdRejectReason, the last accepted command is kept; each is counted per reason and logged
// (rate-limited). Real time: without an accepted command for command_timeout_s the servo sets
// CmdTimeout and holds its position (fail-safe) until a command is accepted again. A gateway whose
// counter jumped (restart, more than max_delta frames lost) is accepted again after the counter
// rule's resynchronisation (resync_frames frames of the new sequence), never on its first frame.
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
  std::string stats;      // --stats FILE: the counters as JSON when the servo stops
  double duration_s = 0;  // 0: until SIGTERM/SIGINT
  bool fd = false;        // CAN FD: answers as FD frames, CANFD_MTU socket (scenario can.fd, --fd)
  scv::can::ServoConfig servo;
  scv::can::E2EConfig e2e;  // the scenario's can.e2e
};

// The servo's counters (printed at the end, and --stats FILE as JSON).
struct FinServoStats {
  uint64_t commands = 0;  // FIN_CMD frames received (accepted or rejected)
  uint64_t rejected = 0;  // of them rejected (sum of the reasons)
  scv::can::E2ERejections by_reason;
  uint64_t counter_errors = 0;  // accepted commands whose counter is not the previous accepted + 1
  uint64_t timeouts = 0;        // real time: command timeouts entered (position held)
  uint64_t sent = 0, dropped = 0, overruns = 0;
  uint64_t rx_dropped_overflow = 0;  // SO_RXQ_OVFL: frames the kernel dropped on the socket
  scv::can::CanLinkStats bus;        // error frames and bus state (its bus_* and rx_error_frames fields)
};
std::string finServoStatsJson(const FinServoStats& s);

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
  void reject(scv::can::E2EReason r);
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
  scv::can::E2EReason reject_reason_ = scv::can::E2EReason::kOk;  // of the last command, if rejected
  scv::can::E2ECounterCheck counter_check_;
  scv::can::RejectionReporter reporter_;
  uint8_t counter_ = 0;
  uint8_t applied_counter_ = 0;  // echoed in ACT_FB.CmdCounterEcho
  double last_cmd_time_ = 0;
  bool reported_down_ = false;
  FinServoStats st_;
  scv::can::RxDropCounter drops_;  // SO_RXQ_OVFL of the open socket
};

}  // namespace scv::services
