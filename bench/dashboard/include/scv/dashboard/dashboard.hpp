#pragma once
// The live bench view (`scvbench dashboard`, `scvbench up --dashboard`): an HTTP server that reads
// the bench's topics through its own DDS participant and serves the page (bench/dashboard/web),
// a JSON snapshot, a Server-Sent-Events stream decimated to the browser's rate, and the live
// fault and stop commands of `scvbench inject` / `clear` / `down` (docs/dashboard.md).
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "scv/supervisor/live_bench.hpp"

namespace scv::dashboard {

struct ListenAddress {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port (the bound one is what bind() returns)
};
// "ADDR:PORT" (dotted-quad IPv4, port 0..65535); throws std::invalid_argument naming the text.
ListenAddress parseListen(const std::string& text);
bool isLoopback(const std::string& host);  // 127.0.0.0/8
std::string randomToken();                 // 32 hex digits from /dev/urandom

struct DashboardOptions {
  ListenAddress listen;
  // Not empty: every request and the event stream must carry it (header X-Scv-Token, or
  // ?token=), else 403. Required by bind() for an address off loopback.
  std::string token;
  std::string web_dir;    // index.html and dashboard.js; default: the source tree's
  double stream_hz = 25;  // event-stream rate: the newest values, not every 125 Hz sample
  // Stops the bench (POST /api/stop); false with the reason on err. Unset: `scvbench down`'s way
  // (SIGTERM to the supervisor of the live state file).
  std::function<bool(std::ostream& err)> stop;
};

class Dashboard {
 public:
  explicit Dashboard(DashboardOptions opt);
  ~Dashboard();
  Dashboard(const Dashboard&) = delete;
  Dashboard& operator=(const Dashboard&) = delete;

  // Binds the listening socket; the port bound. std::runtime_error if it cannot, or if the
  // address is off loopback without a token.
  int bind();
  // Subscribes to the topics of `bench` (its domain, QoS and network); `bench.pid` > 0 also
  // makes it the bench that stop and the fault commands address. Call once.
  void attach(const scv::supervisor::LiveBenchState& bench);
  // Serves until stop() (blocking).
  void serve();
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::string defaultWebDir();

}  // namespace scv::dashboard
