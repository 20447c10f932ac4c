// scvbench up SCENARIO.yaml [--set key=value ...] [--out DIR] [--domain N] [--max-s S] [--placement FILE]
// Starts the bench in real time and keeps it up until SIGINT/SIGTERM or `scvbench down`, so that
// `scvbench inject` / `scvbench clear` can act on it (docs/faults.md, "Live injection").
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <iostream>
#include <thread>

#include "command.hpp"
#if __has_include("scv/dashboard/dashboard.hpp")  // the dashboard exists when scv_dashboard is configured
#include "dashboard_cli.hpp"
#include "scv/dds/service_node.hpp"
#define SCV_DASHBOARD 1
#endif
#include "scv/supervisor/live_bench.hpp"
#include "scv/supervisor/run_bench.hpp"

namespace {

const char* kUsage =
    "usage: scvbench up SCENARIO.yaml [--set key=value ...] [--out DIR] [--domain N] [--max-s S] [--placement FILE]\n"
    "                   [--dashboard [ADDR:PORT]]\n"
    "  Runs the scenario in real time through the four DDS services until stopped (Ctrl-C, SIGTERM or\n"
    "  'scvbench down') or --max-s seconds of bench time (default 3600: the recorder keeps the run in\n"
    "  memory), writing the bench's domain and run directory to the state file that 'scvbench inject'\n"
    "  and 'scvbench clear' read. The scenario's duration_s is replaced by --max-s; its faults: list\n"
    "  is scheduled as usual. --dashboard serves the live view of the bench from this process\n"
    "  (default 127.0.0.1:8080; see 'scvbench dashboard --help'); its URL is printed on stdout.\n"
    "exit: 0 stopped, 1 a service failed, 2 bad input\n";

int upCommand(const std::vector<std::string>& args) {
  scv::supervisor::RunOptions opt;
  opt.bin_dir = scv::supervisor::serviceBinDir();
  opt.until_stopped = true;
  opt.progress = false;
  std::string max_s = "3600";
  std::vector<std::string> user_sets;
  bool dashboard = false;
  std::string dashboard_listen = "127.0.0.1:8080";
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string* {
      if (i + 1 >= args.size()) {
        std::cerr << "scvbench up: " << a << " needs a value\n" << kUsage;
        return nullptr;
      }
      return &args[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return scv::cli::kExitOk;
    } else if (a == "--set" || a == "--out" || a == "--domain" || a == "--max-s" || a == "--placement") {
      auto v = value();
      if (!v) return scv::cli::kExitBadInput;
      if (a == "--set") user_sets.push_back(*v);
      if (a == "--out" && scv::cli::emptyOutDir("up", *v)) return scv::cli::kExitBadInput;
      if (a == "--out") opt.out_dir = *v;
      if (a == "--max-s") max_s = *v;
      if (a == "--placement") opt.placement = *v;
      if (a == "--domain") {
        try {
          size_t pos = 0;
          opt.domain = std::stoi(*v, &pos);
          if (pos != v->size()) throw std::invalid_argument(*v);
        } catch (const std::exception&) {
          std::cerr << "scvbench up: --domain needs an integer, got '" << *v << "'\n";
          return scv::cli::kExitBadInput;
        }
      }
    } else if (a == "--dashboard") {
      dashboard = true;
      // its value is optional: an ADDR:PORT follows, or the next option or the scenario
      if (i + 1 < args.size() && args[i + 1].find(':') != std::string::npos && args[i + 1][0] != '-')
        dashboard_listen = args[++i];
    } else if (!a.empty() && a[0] == '-') {
      std::cerr << "scvbench up: unknown option '" << a << "'\n" << kUsage;
      return scv::cli::kExitBadInput;
    } else if (opt.scenario.empty()) {
      opt.scenario = a;
    } else {
      std::cerr << "scvbench up: more than one scenario given\n";
      return scv::cli::kExitBadInput;
    }
  }
  if (opt.scenario.empty()) {
    std::cerr << kUsage;
    return scv::cli::kExitBadInput;
  }
  try {
    scv::supervisor::readLiveState();
    std::cerr << "scvbench up: a bench is already up (" << scv::supervisor::liveStatePath()
              << "); stop it with 'scvbench down' first\n";
    return scv::cli::kExitFailed;
  } catch (const std::runtime_error&) {
    // none up: fine
  }
  // ours first, so that the user's --set can still override them (the scenario's duration_s is
  // the upper bound of the run; the validator checks --max-s like any duration_s)
  opt.sets = {"duration_s=" + max_s};
  opt.sets.insert(opt.sets.end(), user_sets.begin(), user_sets.end());
  opt.mode = "realtime";
  if (!dashboard) return scv::supervisor::runBench(opt, std::cerr).exit_code;
#ifdef SCV_DASHBOARD
  scv::dashboard::DashboardOptions dopt;
  if (!scv::cli::parseDashboardListen("up", "--dashboard", dashboard_listen, dopt)) return scv::cli::kExitBadInput;
  // the bench is this process: stopping it is Ctrl-C's path
  dopt.stop = [](std::ostream&) {
    scv::dds::requestShutdown();
    return true;
  };
  return scv::cli::serveDashboard("up", dopt, {}, [&](scv::dashboard::Dashboard& d) {
    // The domain and run directory are chosen by runBench: the dashboard attaches once the state
    // file names this process.
    std::atomic<bool> done{false};
    std::thread attacher([&] {
      while (!done) {
        scv::supervisor::LiveBenchState s;
        try {
          s = scv::supervisor::readLiveState();
        } catch (const std::runtime_error&) {
          // not written yet
        }
        if (s.pid == ::getpid()) {
          try {
            d.attach(s);
          } catch (const std::exception& e) {
            std::cerr << "scvbench up: dashboard cannot attach: " << e.what() << "\n";
          }
          return;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    });
    const int code = scv::supervisor::runBench(opt, std::cerr).exit_code;
    done = true;
    attacher.join();
    return code;
  });
#else
  std::cerr << "scvbench up: --dashboard: this scvbench has no dashboard (scv_dashboard not configured)\n";
  return scv::cli::kExitBadInput;
#endif
}

}  // namespace

SCV_REGISTER_COMMAND("up", "starts the bench in real time and keeps it up until stopped (live faults)", &upCommand);
