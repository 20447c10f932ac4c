#pragma once
// Replays a candump log onto a bus with its recorded timing, as canplayer does: frame i is sent at
// start + (t_i - t_0) / speed on the absolute schedule (sleeps are absolute, so no drift accumulates
// over a long log); late frames are sent at once and counted.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "scv/can/can_socket.hpp"
#include "scv/can/candump_log.hpp"

namespace scv::can {

// A frame identifier with its format: 0x110 standard (11-bit) and 0x110 extended (29-bit) differ.
struct CanId {
  uint32_t id = 0;
  bool extended = false;
  auto operator<=>(const CanId&) const = default;
};

struct ReplayOptions {
  std::string default_iface;  // --iface: where frames of unmapped interfaces go
  // --map OUT=LOGGED (canplayer's order, <write-if>=<log-if>): logged interface -> output interface
  std::map<std::string, std::string> iface_map;
  double speed = 1.0;        // --speed: > 0; 2 plays twice as fast
  std::set<CanId> only_ids;  // --ids: replay only these ids (empty: all)
  int max_retries = 20;      // per frame on ENOBUFS/EAGAIN
  double retry_backoff_s = 0.0005;
};

// Parses the scvbench replay arguments: LOG --iface IFACE [--speed X] [--map OUT=LOGGED]... [--ids a,b]
// --ids as candump writes ids: up to 3 hex digits an 11-bit id (<= 7FF), exactly 8 a 29-bit one.
// Throws CanConfigError naming the bad option.
struct ReplayCommandLine {
  std::string log_path;
  ReplayOptions options;
};
ReplayCommandLine parseReplayArgs(const std::vector<std::string>& args);

// Every --map must name, on its right, an interface the log has frames of; a map that does not
// (typically the reversed order, LOGGED=OUT) throws CanConfigError naming it, the logged
// interfaces and the right order, instead of sending those frames to --iface.
void checkReplayMap(const ReplayOptions& options, const std::vector<LogEntry>& log, const std::string& log_path);

struct ReplayStats {
  uint64_t sent = 0;
  uint64_t skipped = 0;  // filtered out by --ids
  uint64_t dropped = 0;  // ENOBUFS/EAGAIN after the retries
  uint64_t retries = 0;
  uint64_t late = 0;    // sent more than 1 ms after their scheduled time
  uint64_t failed = 0;  // other send errors
  double max_lateness_s = 0.0;
};

// One socket per output interface, opened on demand through `open_socket`.
class Replayer {
 public:
  using SocketFactory = std::function<std::unique_ptr<CanSocket>()>;
  Replayer(ReplayOptions options, SocketFactory open_socket, Clock& clock);
  // Throws std::runtime_error if an output interface cannot be opened (message names it).
  ReplayStats play(const std::vector<LogEntry>& log);
  // The output interface of a logged interface name.
  std::string outputIface(const std::string& logged) const;

 private:
  ReplayOptions opt_;
  SocketFactory open_socket_;
  Clock& clock_;
};

}  // namespace scv::can
