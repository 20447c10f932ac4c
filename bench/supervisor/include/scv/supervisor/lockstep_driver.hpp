#pragma once
// Lockstep (docs/architecture.md, "Lockstep protocol"): for k = 0 .. N-1, the process faults due
// at t_k, BenchClock(k), then wait until all services in the barrier have acked k and the
// recorder holds every sample their marks of k count. Process faults (process.kill, with a restart
// after duration_s; validated at start-up) act between ticks: a killed service is dropped from the
// barrier and its topic gets, every tick until its restart, a mark from the supervisor with its
// count unchanged ("no sample this tick"), so its readers and the recorder proceed and react as
// they do to a lost writer in real time.
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "scv/dds/lockstep.hpp"
#include "scv/dds/participant.hpp"
#include "scv/faults/appliers.hpp"
#include "scv/supervisor/session.hpp"

namespace scv::supervisor {

class LockstepDriver {
 public:
  explicit LockstepDriver(Session& s);
  // Runs the ticks until the last one or the first failure (the session's outcome); the session's
  // ticksDone() counts the completed ticks.
  void run();

 private:
  void applyProcessFaults(int64_t k);
  bool restart(const std::string& service, int64_t k);  // false if it could not be started
  void kill(const std::string& service, int signal);
  // BenchClock(k) and the marks of the stopped services' topics; false if the run failed.
  bool startTick(int64_t k);
  void awaitTick(int64_t k);

  Session& s_;
  scv::dds::TickBarrier barrier_;
  scv::faults::ProcessFaultApplier process_faults_;
  std::map<std::string, std::unique_ptr<scv::dds::Writer<scv::dds::TopicMark>>> marks_for_stopped_;  // by topic
};

}  // namespace scv::supervisor
