#pragma once
// A bench kept up by `scvbench up`: the state file through which `scvbench inject`, `clear` and
// `down` find it, and the publishing of live fault commands on the fault-command topic.
//
// State file: $SCVBENCH_UP_STATE if set, else $XDG_RUNTIME_DIR/scvbench-up/current.json, else
// /tmp/scvbench-up-<uid>/current.json. JSON: {"pid": N, "domain": N, "run_dir": "...",
// "scenario": "...", "qos": "...", "network": [...], "security_dir": "...", "exe": "...", "start_time": N}. Written
// once the bench runs (mode 0600), removed when `up` ends. The two default directories are the user's own, mode 0700
// (created so, an existing one of the user's tightened to it, anyone else's refused); a state
// file not owned by the user is refused; and the file's pid counts as the bench only while that
// process runs the recorded executable and has the recorded start time (a forged or stale file
// naming another process never gets it signalled).
#include <sys/types.h>

#include <chrono>
#include <iosfwd>
#include <string>
#include <vector>

#include "scv/dds/topics.hpp"
#include "scv/faults/fault_schedule.hpp"

namespace scv::supervisor {

struct LiveBenchState {
  pid_t pid = -1;
  int domain = -1;
  std::string run_dir;
  std::string scenario;
  std::string qos;
  std::vector<std::string> network;  // the supervisor's NetworkConfig::args(): the operator's participant uses it
  std::string security_dir;          // bench.security.dir ("": none): the operator authenticates with its identity
  std::string exe;                   // /proc/<pid>/exe of the supervisor when it wrote the file
  long long start_time = -1;         // its start time, clock ticks after boot (/proc/<pid>/stat field 22)
  // services a process fault has taken down (killed and not restarted, or paused), rewritten when
  // that set changes: they read no fault command, so an operator waits for the others only
  std::vector<std::string> down;
};

// The start time of process `pid` (/proc/<pid>/stat field 22), -1 if it has none (ended, no access).
long long processStartTime(pid_t pid);
// /proc/<pid>/exe, "" if unreadable.
std::string processExe(pid_t pid);
// `dir` made the user's private directory: created with mode 0700 if absent; if it exists it must
// be a directory (not a symlink) owned by the user, and its mode is tightened to 0700. Throws
// std::runtime_error naming the directory otherwise.
void ensurePrivateDir(const std::string& dir);

std::string liveStatePath();
void writeLiveState(const LiveBenchState& s);  // throws std::runtime_error
// Throws std::runtime_error "no bench is up (...)" when the file is missing, unreadable, not the
// user's, or names a process that is not that bench's supervisor (ended, or another executable or
// start time: its pid reused, or a forged file).
LiveBenchState readLiveState();
void removeLiveState(pid_t owner);  // only if the file is still the owner's
// Sends SIGTERM to the bench's supervisor (it stops its services and writes summary.json), through
// a pidfd checked against the recorded start time, so that a pid reused since readLiveState()
// is never signalled. False (with the reason on err) if it ended or cannot be signalled.
bool signalLiveBench(const LiveBenchState& bench, std::ostream& err);

// A fault command as sent on the fault-command topic, and back (fromIdl throws
// scv::faults::FaultError for parameters that do not parse).
scv::dds::FaultCommand toIdl(const scv::faults::FaultCommand& cmd);
scv::faults::FaultCommand fromIdl(const scv::dds::FaultCommand& c);

// Publishes `cmd` on the bench's fault-command topic: waits (at most `match_timeout`) until the
// recorder and the four services but those `bench.down` names read the topic, publishes, waits
// for their acknowledgement.
// False (with the reason on err) if the bench did not answer. A secured bench (security_dir) is
// reached as `identity` (the operator's); its files are checked first (SecurityError naming the
// bad one).
bool publishFaultCommand(const scv::faults::FaultCommand& cmd, const LiveBenchState& bench, std::ostream& err,
                         std::chrono::milliseconds match_timeout = std::chrono::milliseconds(5000),
                         const std::string& identity = "operator");

}  // namespace scv::supervisor
