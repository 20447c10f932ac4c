// scvbench dashboard [--domain N] [--listen ADDR:PORT] [--rate HZ]: the live bench view attached to
// a bench that is already up (docs/dashboard.md). Serves until SIGINT/SIGTERM.
#include <chrono>
#include <iostream>
#include <thread>

#include "command.hpp"
#include "dashboard_cli.hpp"
#include "scv/dds/service_node.hpp"

namespace {

const char* kUsage =
    "usage: scvbench dashboard [--domain N] [--listen ADDR:PORT] [--rate HZ]\n"
    "  Serves the live view of a running bench over HTTP (default 127.0.0.1:8080; port 0: any free\n"
    "  port) until Ctrl-C or SIGTERM: the page at /, /api/state, the event stream /events (--rate,\n"
    "  default 25 Hz), and POST /api/inject, /api/clear, /api/stop. Without --domain it attaches to\n"
    "  the bench of 'scvbench up' (its state file); with it, to the bench on that DDS domain (stop\n"
    "  and the fault commands need that bench to be the state file's). An address off loopback gets a\n"
    "  random token, printed with the URL, that every request must carry.\n"
    "exit: 0 stopped, 1 cannot listen or attach, 2 bad input\n";

int dashboardCommand(const std::vector<std::string>& args) {
  scv::dashboard::DashboardOptions opt;
  int domain = -1;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return scv::cli::kExitOk;
    }
    if (a != "--domain" && a != "--listen" && a != "--rate") {
      std::cerr << "scvbench dashboard: unknown argument '" << a << "'\n" << kUsage;
      return scv::cli::kExitBadInput;
    }
    if (i + 1 >= args.size()) {
      std::cerr << "scvbench dashboard: " << a << " needs a value\n" << kUsage;
      return scv::cli::kExitBadInput;
    }
    const std::string& v = args[++i];
    if (a == "--listen" && !scv::cli::parseDashboardListen("dashboard", "--listen", v, opt))
      return scv::cli::kExitBadInput;
    if (a == "--domain" && !scv::cli::parseIntOption("dashboard", a, v, 0, 232, domain)) return scv::cli::kExitBadInput;
    if (a == "--rate") {
      int hz = 0;
      if (!scv::cli::parseIntOption("dashboard", a, v, 1, 125, hz)) return scv::cli::kExitBadInput;
      opt.stream_hz = hz;
    }
  }
  scv::supervisor::LiveBenchState bench;
  try {
    bench = scv::supervisor::readLiveState();
    if (domain >= 0 && bench.domain != domain) bench = {};
  } catch (const std::runtime_error& e) {
    if (domain < 0) {
      std::cerr << "scvbench dashboard: no --domain and " << e.what() << "\n";
      return scv::cli::kExitFailed;
    }
  }
  if (bench.domain < 0) bench.domain = domain;
  scv::dds::installShutdownHandlers();
  return scv::cli::serveDashboard(
      "dashboard", opt, [&](scv::dashboard::Dashboard& d) { d.attach(bench); },
      [&](scv::dashboard::Dashboard&) {
        while (!scv::dds::shutdownRequested()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
        return scv::cli::kExitOk;
      });
}

}  // namespace

SCV_REGISTER_COMMAND("dashboard", "serves the live view of a running bench (HTTP, browser)", &dashboardCommand);
