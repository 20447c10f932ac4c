// scvbench clear: validates a clear request and builds its FaultCommand (see faults_inject.cpp).
#include <iostream>

#include "command.hpp"
#include "scv/faults/fault_cli.hpp"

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
  std::cerr << "scvbench clear: cannot clear " << (cmd.spec.id.empty() ? "all faults" : "fault " + cmd.spec.id)
            << ": the bench is not reachable: the fault command topic is not wired into scvbench yet\n";
  return scv::cli::kExitFailed;
}

}  // namespace

SCV_REGISTER_COMMAND("clear", "clears one or every injected fault of a running bench", &runClear);
