// scvbench clear: validates a clear request and publishes its FaultCommand (see faults_inject.cpp).
#include <iostream>

#include "command.hpp"
#include "scv/faults/fault_cli.hpp"
#if __has_include("scv/supervisor/live_bench.hpp")  // the live bench exists when scv_supervisor is configured
#include "scv/supervisor/live_bench.hpp"
#include "scv/supervisor/security.hpp"
#define SCV_LIVE_BENCH 1
#endif

namespace {

int runClear(const std::vector<std::string>& args) {
  if (scv::faults::wantsHelp(args)) {
    std::cout << scv::faults::clearUsage();
    return scv::cli::kExitOk;
  }
  scv::faults::FaultCommand cmd;
  try {
    cmd = scv::faults::parseClearArgs(args);
  } catch (const scv::faults::FaultError& e) {
    std::cerr << "scvbench clear: " << e.what() << "\n" << scv::faults::clearUsage();
    return scv::cli::kExitBadInput;
  }
#ifdef SCV_LIVE_BENCH
  try {
    const scv::supervisor::LiveBenchState bench = scv::supervisor::readLiveState();
    if (!scv::supervisor::publishFaultCommand(cmd, bench, std::cerr)) return scv::cli::kExitFailed;
  } catch (const scv::supervisor::SecurityError& e) {  // the operator's identity, checked before DDS
    std::cerr << "scvbench clear: " << e.what() << "\n";
    return scv::cli::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "scvbench clear: cannot clear " << (cmd.spec.id.empty() ? "all faults" : "fault " + cmd.spec.id)
              << ": the bench is not reachable: " << e.what() << "\n";
    return scv::cli::kExitFailed;
  }
  std::cout << (cmd.spec.id.empty() ? "all" : cmd.spec.id) << "\n";
  return scv::cli::kExitOk;
#else
  std::cerr << "scvbench clear: cannot clear " << (cmd.spec.id.empty() ? "all faults" : "fault " + cmd.spec.id)
            << ": this scvbench has no DDS (scv_supervisor not configured): no bench is reachable\n";
  return scv::cli::kExitFailed;
#endif
}

}  // namespace

SCV_REGISTER_COMMAND("clear", "clears one or every injected fault of a running bench", &runClear);
