// scvbench inject: validates a live fault and builds its FaultCommand. Publishing it on the fault
// command topic is the DDS side's job; until that is wired the command fails after validation.
#include <chrono>
#include <iostream>

#include "command.hpp"
#include "scv/faults/fault_cli.hpp"

namespace {

// Live ids must be unique within a run; the wall clock (ms) makes them so for a human at a shell.
std::string liveId() {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                      std::chrono::system_clock::now().time_since_epoch()).count();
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
  std::cerr << "scvbench inject: valid fault " << scv::faults::describe(cmd.spec)
            << ", but the bench is not reachable: the fault command topic is not wired into scvbench yet\n";
  return scv::cli::kExitFailed;
}

}  // namespace

SCV_REGISTER_COMMAND("inject", "injects a fault into a running bench (scvbench up)", &runInject);
