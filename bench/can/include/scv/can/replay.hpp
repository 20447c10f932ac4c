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

struct ReplayOptions {
  std::string default_iface;                     // --iface: where frames of unmapped interfaces go
  std::map<std::string, std::string> iface_map;  // --map from=to: logged interface -> output interface
  double speed = 1.0;                            // --speed: > 0; 2 plays twice as fast
  std::set<uint32_t> only_ids;                   // --ids: replay only these ids (empty: all)
  int max_retries = 20;                          // per frame on ENOBUFS/EAGAIN
  double retry_backoff_s = 0.0005;
};

// Parses the scvbench replay arguments: LOG --iface IFACE [--speed X] [--map from=to]... [--ids a,b]
// Throws CanConfigError naming the bad option.
struct ReplayCommandLine {
  std::string log_path;
  ReplayOptions options;
};
ReplayCommandLine parseReplayArgs(const std::vector<std::string>& args);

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
