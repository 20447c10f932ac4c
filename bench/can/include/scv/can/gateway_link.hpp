#pragma once
// The actuator gateway's side of the CAN bus: encodes fin commands (FIN_CMD) and heartbeats onto a
// SocketCAN interface and decodes the servo's feedback (ACT_FB). Plain library, no DDS.
// Error handling (all counted in stats(), none fatal, the caller's loop keeps running):
//  - interface missing or down: sends fail fast with a clear lastError(); the link retries to open
//    every reopen_period_s and recovers when the interface is back (iface_down_events/recoveries);
//  - transmit queue full (ENOBUFS, or EAGAIN on the socket buffer): bounded retry, then the frame is
//    dropped and counted; the loop never blocks longer than max_tx_retries * tx_retry_backoff_s;
//  - foreign ids: not queued at all (kernel filter: ACT_FB and error frames only);
//  - malformed frames (wrong dlc, RTR, bad size): ignored and counted;
//  - receive-queue overflow (SO_RXQ_OVFL) counted; error frames counted, bus state tracked;
//  - received frames logged with their kernel (or hardware) receive stamp;
//  - feedback failing an end-to-end check (e2e.hpp: CRC with the data ID, reserved bits, DBC range,
//    counter rule): never used, counted per reason, reported (takeReports); the last accepted
//    feedback stays the latest;
//  - feedback accepted after lost frames (counter delta 2..max_delta): used, flagged, counted.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "scv/can/can_socket.hpp"
#include "scv/can/candump_log.hpp"
#include "scv/can/protocol.hpp"

namespace YAML {
class Node;
}

namespace scv::can {

struct CanLinkConfig {
  bool enabled = false;
  std::string iface = "vcan0";
  std::string dbc_path;              // resolved path of the DBC
  double feedback_timeout_s = 0.05;  // how long poll(wait) waits for feedback; staleness bound
  int max_tx_retries = 3;            // on ENOBUFS/EAGAIN, per frame
  double tx_retry_backoff_s = 0.0002;
  double reopen_period_s = 0.2;     // how often a down/missing interface is retried
  double heartbeat_period_s = 0.1;  // bench time between GW_HEARTBEAT frames (0: none)
  bool log = true;                  // frame log to <run dir>/can.log
  // Where the plant's actuator state comes from: "model" (the gateway's own ActuatorModel; the
  // frames still go out on the bus) or "can" (the servo's ACT_FB feedback frames). In can:, not
  // actuator:, because the actuator section describes the modelled actuator (see docs/can.md).
  std::string actuator_source = "model";
  // CAN FD (can.fd): FIN_CMD and heartbeats go out as CAN FD frames (BRS set) on a CANFD_MTU socket,
  // feedback is taken in either format. false (default): classic CAN only.
  bool fd = false;
  // A real interface (not vcan) is set up with `ip link set IFACE type can ...` when any of these is
  // given: can.bitrate (bit/s), can.data_bitrate (CAN FD data phase, needs can.fd), can.restart_ms
  // (automatic restart after bus-off; 0: none). 0 / -1: leave the interface as it is.
  long bitrate = 0;
  long data_bitrate = 0;
  long restart_ms = -1;
  // can.e2e: {max_delta_counter, resync_frames}: the counter rule of both ends (e2e.hpp).
  E2EConfig e2e;
};

// The ip(8) command lines that set a real CAN interface up as `c` asks (down, type can ..., up);
// empty when c asks for nothing.
std::vector<std::vector<std::string>> ipLinkSetupCommands(const CanLinkConfig& c, const std::string& ip = "ip");

// The scenario's can: section. Keys: enabled, iface, dbc (relative paths are resolved against the
// repository root `source_dir`), feedback_timeout_s, max_tx_retries, tx_retry_backoff_s,
// reopen_period_s, heartbeat_period_s, log, and servo (the fin-servo emulator's section, see
// servo_model.hpp; not read here), actuator_source (model|can; can needs enabled: true), e2e
// (max_delta_counter 1..7, resync_frames 2..15).
// Unknown or ill-typed keys throw CanConfigError
// "FILE:LINE: can.KEY: ...".
CanLinkConfig parseCanLinkConfig(const YAML::Node& can, const std::string& file, const std::string& source_dir);

struct ActuatorFeedback {
  ActuatorFeedbackValues values;      // measured positions, status bits, counter
  bool crc_ok = true;                 // false: CRC mismatch (values still decoded, for logs)
  bool counter_ok = true;             // false: not the previous accepted counter + 1 (lost, repeated, stale)
  bool in_range = true;               // false: a value outside the DBC range (decoded saturated to it)
  E2EReason reason = E2EReason::kOk;  // the end-to-end verdict: kOk accepted, else why rejected
  double rx_time = 0.0;               // monotonic clock at reception, s
  bool usable() const { return reason == E2EReason::kOk; }
};

struct CanLinkStats {
  uint64_t tx_frames = 0;  // frames accepted by the kernel (commands + heartbeats)
  uint64_t tx_commands = 0;
  uint64_t tx_heartbeats = 0;
  uint64_t tx_dropped_enobufs = 0;  // dropped after the bounded retry (ENOBUFS/EAGAIN)
  uint64_t tx_retries = 0;
  uint64_t tx_failed_down = 0;  // not sent: interface down/missing
  uint64_t tx_failed_other = 0;
  uint64_t tx_failed_injected = 0;  // not sent: transmit-failure switch on (fault injection)
  uint64_t commands_saturated = 0;  // a deflection clamped to the signal range
  uint64_t commands_invalid = 0;    // NaN/Inf command: last valid command re-sent instead
  uint64_t rx_frames = 0;
  uint64_t rx_feedback = 0;        // ACT_FB frames decoded (including CRC/counter errors)
  uint64_t rx_accepted = 0;        // ACT_FB frames that passed every end-to-end check
  uint64_t rx_foreign = 0;         // ids the gateway does not consume
  uint64_t rx_malformed = 0;       // ACT_FB with wrong dlc/RTR, or a frame of bad size
  uint64_t rx_crc_errors = 0;      // ACT_FB rejected: CRC (or another message's data ID)
  uint64_t rx_counter_errors = 0;  // ACT_FB passing checks 1-4 whose counter is not the last accepted + 1
  uint64_t rx_out_of_range = 0;    // ACT_FB rejected: a signal outside its DBC range
  // End-to-end rejections of ACT_FB per reason (dlc = rx_malformed's ACT_FB part, crc = rx_crc_errors,
  // range = rx_out_of_range), their sum, resynchronisations and frames lost before accepted ones.
  uint64_t rx_rejected = 0;
  uint64_t rx_rejected_dlc = 0;
  uint64_t rx_rejected_crc = 0;
  uint64_t rx_rejected_reserved = 0;
  uint64_t rx_rejected_range = 0;
  uint64_t rx_rejected_repeated = 0;
  uint64_t rx_rejected_stale = 0;
  uint64_t rx_rejected_skipped = 0;
  uint64_t rx_resyncs = 0;
  uint64_t rx_lost = 0;
  // Accepted ACT_FB frames that report a command the servo rejected (CmdRejected = 1), total and
  // per CmdRejectReason: lockstep, one per rejected command (each is answered); real time, one per
  // servo period until the servo accepts a command again.
  uint64_t servo_rejected = 0;
  std::array<uint64_t, kE2EReasonCount> servo_rejected_by_reason{};  // index: E2EReason
  uint64_t feedback_timeouts = 0;                                    // poll(wait > 0) returned without feedback
  uint64_t iface_down_events = 0;  // transitions up -> down/missing (and a missing one at start)
  uint64_t iface_recoveries = 0;   // transitions down -> up
  // Receive fidelity.
  uint64_t rx_dropped_overflow = 0;  // frames the kernel dropped on the receive socket (SO_RXQ_OVFL)
  uint64_t rx_hw_timestamps = 0;     // received frames stamped by the interface's hardware clock
  // Error frames (CAN_RAW_ERR_FILTER) and the controller's state.
  uint64_t rx_error_frames = 0;
  uint64_t bus_errors = 0;                 // protocol / ACK / bus errors reported
  uint64_t bus_error_warning = 0;          // transitions to error-warning (a counter above 96)
  uint64_t bus_error_passive = 0;          // transitions to error-passive (a counter above 127)
  uint64_t bus_off = 0;                    // transitions to bus-off
  uint64_t bus_restarts = 0;               // controller restarts (after bus-off)
  std::string bus_state = "error-active";  // error-active | error-warning | error-passive | bus-off
};

// Applies an error frame (linux/can/error.h classes) to the counters and the bus state.
void applyErrorFrame(const CanFrame& f, CanLinkStats& s);

// The counters as one JSON object (for DIR/can_stats.json and logs).
std::string statsJson(const CanLinkStats& s);

struct CanPollResult {
  std::vector<ActuatorFeedback> feedback;  // in arrival order
  bool iface_up = false;
};

struct SendResult {
  bool sent = false;
  EncodeFlags flags;
  int error = 0;  // errno of the last failed attempt (0 when sent)
};

class GatewayCanLink {
 public:
  // `socket` defaults to a SocketCAN raw socket, `clock` to the system monotonic clock. The log is
  // written to log_path when non-empty (the gateway passes <run dir>/can.log). Never throws for a
  // missing interface (that is reported and retried); throws CanConfigError for a bad DBC.
  GatewayCanLink(const CanLinkConfig& config, const std::string& log_path = "",
                 std::unique_ptr<CanSocket> socket = nullptr, Clock* clock = nullptr);
  ~GatewayCanLink();

  // Encodes and sends one FIN_CMD (t: bench time, s; also schedules heartbeats). NaN/Inf deflections
  // are not encoded: the last valid command is re-sent (counted in commands_invalid).
  SendResult sendFinCommand(double t, const Vec2& deflections);
  // Drains received frames. With wait_s > 0, waits up to wait_s for at least one ACT_FB frame
  // (lockstep: the servo answers each command); a wait that ends without one counts a timeout.
  CanPollResult poll(double wait_s = 0.0);

  // Lockstep: waits at most timeout_s for the usable ACT_FB whose CmdCounterEcho is the counter of
  // the last FIN_CMD sent (the servo's answer to it); answers to older commands that arrive first
  // are consumed (and logged) but not returned, so a late answer can never shift the loop by one
  // step. None (and feedback_timeouts + 1) if the answer does not come or the command was not sent.
  std::optional<ActuatorFeedback> awaitCommandAnswer(double timeout_s);

  // The last usable feedback (CRC ok), if any.
  const std::optional<ActuatorFeedback>& latestFeedback() const { return latest_; }
  const CanLinkStats& stats() const { return stats_; }
  bool ifaceUp() const { return up_; }
  const std::string& lastError() const { return last_error_; }  // "" while healthy
  const CanProtocol& protocol() const { return protocol_; }
  const CanLinkConfig& config() const { return cfg_; }
  // What the set-up of a real interface did (can.bitrate, can.restart_ms): "" when nothing was asked.
  const std::string& setupReport() const { return setup_report_; }
  // Log lines about rejected feedback since the last call (rate-limited: the first at once, then at
  // most one a second with the count since), for the caller to print.
  std::vector<std::string> takeReports() { return std::exchange(reports_, {}); }

  // Fault injection ("CAN transmit failure"): while on, no frame is handed to the socket; each
  // attempt counts in tx_failed_injected as a failed transmission.
  void setTransmitFailure(bool on) { tx_fail_injected_ = on; }
  bool transmitFailure() const { return tx_fail_injected_; }

 private:
  bool ensureOpen();
  void markDown(int err, const char* during);
  int transmit(const CanFrame& frame);
  void handleFrame(const CanFrame& frame, const RxInfo& info, CanPollResult& out);
  void setUpInterface();
  void reject(E2EReason r);

  CanLinkConfig cfg_;
  CanProtocol protocol_;
  std::unique_ptr<CanSocket> socket_;
  Clock& clock_;
  std::unique_ptr<CanLogWriter> log_;  // null: no frame log
  CanLinkStats stats_;
  bool up_ = false;
  bool ever_up_ = false;
  bool down_reported_ = false;
  double next_reopen_ = 0.0;
  std::string last_error_;
  bool tx_fail_injected_ = false;
  uint8_t cmd_counter_ = 0;
  std::optional<uint8_t> last_sent_counter_;  // counter of the last FIN_CMD the kernel accepted
  uint8_t hb_counter_ = 0;
  std::optional<Vec2> last_valid_cmd_;
  std::optional<double> next_heartbeat_t_;
  uint64_t errors_at_last_heartbeat_ = 0;
  E2ECounterCheck fb_counter_check_;
  RejectionReporter reporter_;
  RejectionReporter servo_reporter_;
  std::vector<std::string> reports_;
  std::optional<ActuatorFeedback> latest_;
  RxDropCounter drops_;  // SO_RXQ_OVFL of the open socket
  std::string state_at_last_heartbeat_ = "error-active";
  std::string setup_report_;
};

}  // namespace scv::can
