#pragma once
// Real time (docs/architecture.md, "Real-time mode"): one BenchClock start sample carrying the
// common epoch (CLOCK_MONOTONIC is system-wide, 300 ms ahead), then every service runs on its own
// timer until the duration is over; meanwhile the supervisor applies the process faults, scheduled
// and live (`scvbench inject` on the fault-command topic), and watches the services. Under
// `scvbench up` it publishes the live state file once bench time has started.
#include <cstdint>

#include "scv/faults/appliers.hpp"
#include "scv/supervisor/live_bench.hpp"
#include "scv/supervisor/session.hpp"

namespace scv::supervisor {

class RealtimeDriver {
 public:
  explicit RealtimeDriver(Session& s);
  // Until the duration is over, `scvbench up` is stopped or the run fails (the session's outcome);
  // the session's ticksDone() is then the ticks of bench time elapsed.
  void run();

 private:
  void publishLiveState(int64_t epoch);
  // rewrites the state file when the set of services down by a process fault has changed
  void updateLiveState();
  void applyProcessFaults(double t_bench, int64_t epoch);

  Session& s_;
  scv::faults::ProcessFaultApplier process_faults_;
  LiveBenchState live_state_;  // as last written (pid <= 0: not yet)
};

}  // namespace scv::supervisor
