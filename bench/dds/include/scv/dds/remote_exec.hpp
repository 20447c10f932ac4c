#pragma once
// The far end of a placed service (docs/deploy.md): `scvbench remote-exec -- PROGRAM ARGS...`,
// started by the supervisor's ssh on the service's host. It runs PROGRAM as its child and reads
// the supervisor's lines on stdin (process_group.hpp): "alive" heartbeats, "signal N" (process
// faults, the stop). When stdin ends or the heartbeats stop for kAliveTimeout (the supervisor was
// killed, its ssh dropped, its host cut off) it SIGKILLs the service's process group: nothing
// outlives the supervisor on any host. Exit status: the service's, or 128 + N if signal N ended it.
#include <chrono>
#include <iosfwd>
#include <string>
#include <vector>

namespace scv::dds {

struct RemoteExecOptions {
  std::vector<std::string> argv;  // PROGRAM ARGS...
  std::chrono::milliseconds alive_timeout{2000};
  std::string chdir;  // run the program in this directory (empty: the current one)
  // SCHED_FIFO priority for remote-exec and the program (0: leave the policy as sshd gave it).
  // A policy is not carried over ssh: a real-time bench's placed services ask for it here.
  int realtime_priority = 0;
};

// Runs the service as above; messages (why it was killed) go to `err`.
int remoteExec(const RemoteExecOptions& o, std::ostream& err);

}  // namespace scv::dds
