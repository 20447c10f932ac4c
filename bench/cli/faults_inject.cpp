// scvbench inject: validates a live fault, builds its FaultCommand and publishes it on the
// fault-command topic of the bench started by `scvbench up` (found through its state file).
#include <chrono>
#include <iostream>

#include "command.hpp"
#include "scv/faults/fault_cli.hpp"
#if __has_include("scv/supervisor/live_bench.hpp")  // the live bench exists when scv_supervisor is configured
#include "scv/supervisor/live_bench.hpp"
#include "scv/supervisor/security.hpp"
#define SCV_LIVE_BENCH 1
#endif

namespace {

// Live ids must be unique within a run; the wall clock (ms) makes them so for a human at a shell.
std::string liveId() {
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count();
  return "live-" + std::to_string(ms % 100000000);
}

int runInject(const std::vector<std::string>& args) {
  if (scv::faults::wantsHelp(args)) {
    std::cout << scv::faults::injectUsage();
    return scv::cli::kExitOk;
  }
  scv::faults::FaultCommand cmd;
  try {
    cmd = scv::faults::parseInjectArgs(args, liveId());
  } catch (const scv::faults::FaultError& e) {
    std::cerr << "scvbench inject: " << e.what() << "\n('scvbench inject --help' lists every kind)\n";
    return scv::cli::kExitBadInput;
  }
#ifdef SCV_LIVE_BENCH
  try {
    const scv::supervisor::LiveBenchState bench = scv::supervisor::readLiveState();
    if (!scv::supervisor::publishFaultCommand(cmd, bench, std::cerr)) return scv::cli::kExitFailed;
  } catch (const scv::supervisor::SecurityError& e) {  // the operator's identity, checked before DDS
    std::cerr << "scvbench inject: " << e.what() << "\n";
    return scv::cli::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "scvbench inject: valid fault " << scv::faults::describe(cmd.spec)
              << ", but the bench is not reachable: " << e.what() << "\n";
    return scv::cli::kExitFailed;
  }
  std::cout << cmd.spec.id << "\n";  // the fault id, for `scvbench clear ID`
  return scv::cli::kExitOk;
#else
  std::cerr << "scvbench inject: valid fault " << scv::faults::describe(cmd.spec)
            << ", but this scvbench has no DDS (scv_supervisor not configured): no bench is reachable\n";
  return scv::cli::kExitFailed;
#endif
}

}  // namespace

SCV_REGISTER_COMMAND("inject", "injects a fault into a running bench (scvbench up)", &runInject);
