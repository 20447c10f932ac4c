#pragma once
// A bench kept up by `scvbench up`: the state file through which `scvbench inject`, `clear` and
// `down` find it, and the publishing of live fault commands on the fault-command topic.
//
// State file: $SCVBENCH_UP_STATE if set, else $XDG_RUNTIME_DIR/scvbench-up/current.json, else
// /tmp/scvbench-up-<uid>/current.json. JSON: {"pid": N, "domain": N, "run_dir": "...",
// "scenario": "...", "qos": "..."}. Written once the bench runs, removed when `up` ends.
#include <sys/types.h>

#include <chrono>
#include <iosfwd>
#include <string>

#include "scv/dds/topics.hpp"
#include "scv/faults/fault_schedule.hpp"

namespace scv::supervisor {

struct LiveBenchState {
  pid_t pid = -1;
  int domain = -1;
  std::string run_dir;
  std::string scenario;
  std::string qos;
};

std::string liveStatePath();
void writeLiveState(const LiveBenchState& s);  // throws std::runtime_error
// Throws std::runtime_error "no bench is up (...)" when the file is missing, unreadable or names a
// process that no longer exists.
LiveBenchState readLiveState();
void removeLiveState(pid_t owner);  // only if the file is still the owner's

// A fault command as sent on the fault-command topic, and back (fromIdl throws
// scv::faults::FaultError for parameters that do not parse).
scv::dds::FaultCommand toIdl(const scv::faults::FaultCommand& cmd);
scv::faults::FaultCommand fromIdl(const scv::dds::FaultCommand& c);

// Publishes `cmd` on the bench's fault-command topic: waits (at most `match_timeout`) until the
// four services and the recorder read the topic, publishes, waits for their acknowledgement.
// False (with the reason on err) if the bench did not answer.
bool publishFaultCommand(const scv::faults::FaultCommand& cmd, const LiveBenchState& bench, std::ostream& err,
                         std::chrono::milliseconds match_timeout = std::chrono::milliseconds(5000));

}  // namespace scv::supervisor
