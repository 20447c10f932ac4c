// scvbench remote-exec: the far end of a service placed on another host (docs/deploy.md). The
// supervisor runs `ssh HOST BIN/scvbench remote-exec [--chdir DIR] -- BIN/scv-SERVICE ARGS...`;
// not meant to be typed by hand (scv/dds/remote_exec.hpp has the protocol).
#include <iostream>

#include "command.hpp"
#include "scv/dds/remote_exec.hpp"

namespace {

int remoteExecCommand(const std::vector<std::string>& args) {
  scv::dds::RemoteExecOptions o;
  size_t i = 0;
  for (; i < args.size() && args[i] != "--"; ++i) {
    if (args[i] == "--chdir" && i + 1 < args.size())
      o.chdir = args[++i];
    else if (args[i] == "--realtime-priority" && i + 1 < args.size()) {
      // 0: off, else a SCHED_FIFO priority
      if (!scv::cli::parseIntOption("remote-exec", args[i], args[i + 1], 0, 98, o.realtime_priority))
        return scv::cli::kExitBadInput;
      ++i;
    } else {
      std::cerr << "usage: scvbench remote-exec [--chdir DIR] [--realtime-priority N] -- PROGRAM [ARGS...]\n"
                   "  (started by the supervisor over ssh for a placed service; see docs/deploy.md)\n";
      return (args[i] == "--help" || args[i] == "-h") ? scv::cli::kExitOk : scv::cli::kExitBadInput;
    }
  }
  if (i >= args.size() || i + 1 == args.size()) {
    std::cerr << "scvbench remote-exec: no program after --\n";
    return scv::cli::kExitBadInput;
  }
  o.argv.assign(args.begin() + static_cast<long>(i) + 1, args.end());
  return scv::dds::remoteExec(o, std::cerr);
}

}  // namespace

SCV_REGISTER_COMMAND("remote-exec", "the far end of a placed service (started by the supervisor over ssh)",
                     &remoteExecCommand);
