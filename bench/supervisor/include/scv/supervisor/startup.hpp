#pragma once
// Start-up of a run, in order: the input read and validated (bad input is exit 2 before anything
// starts), SCHED_FIFO for the supervisor if asked for, the run directory with the resolved
// scenario, then the four services started and waited for (every one ready, every topic matched).
#include <sched.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "scv/dds/service_node.hpp"
#include "scv/faults/fault_spec.hpp"
#include "scv/hil/bench_settings.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/supervisor/placement.hpp"
#include "scv/supervisor/run_bench.hpp"

namespace scv::supervisor {

class Session;

struct RunInput {
  scv::hil::Scenario scenario;  // with --set and --mode applied
  scv::hil::BenchSettings bench;
  scv::dds::Mode mode = scv::dds::Mode::kLockstep;
  std::vector<scv::faults::FaultSpec> faults;
  scv::dds::NetworkConfig network;     // bench.network
  std::optional<Placement> placement;  // --placement
  std::string security_dir;            // bench.security.dir, absolute ("": no DDS Security)
};
// Throws scv::common::ConfigError (file, key, line) or std::invalid_argument. Faults lockstep
// cannot apply are rejected here, naming the rule; with bench.security, every file the
// supervisor's and the services' identities use is checked (a bad one is named).
RunInput loadRunInput(const RunOptions& opt);

// Where the run takes place.
struct RunSite {
  int domain = -1;
  std::string qos;  // QoS XML file
  std::filesystem::path dir;
  std::filesystem::path resolved_scenario;  // in dir, what the services are started with
  int lease_fd = -1;                        // the DomainLease's locked descriptor, inherited by every service
};
// --out, else runs/<scenario>-<UTC time>.
std::filesystem::path runDirFor(const RunOptions& opt, const scv::hil::Scenario& s);
// Throws std::runtime_error if it cannot be written.
void writeResolvedScenario(const std::filesystem::path& path, const scv::hil::Scenario& s);

// SCHED_FIFO at `priority` for the calling thread (the supervisor's main thread: everything it
// starts afterwards inherits it) for the object's lifetime; `why` is set when the kernel refuses.
class RealtimeScheduling {
 public:
  RealtimeScheduling(int priority, std::string& why);
  ~RealtimeScheduling();
  RealtimeScheduling(const RealtimeScheduling&) = delete;
  RealtimeScheduling& operator=(const RealtimeScheduling&) = delete;

 private:
  int old_policy_ = SCHED_OTHER;
  sched_param old_param_{};
  bool active_ = false;
};

// A placed run: the resolved scenario and the QoS file copied to every remote host (a failure is
// the session's outcome), before startServices.
void stageRemoteHosts(Session& s);
// Spawns the four services and waits until each is ready and every topic matched (within
// bench.startup_timeout_s); a failure is the session's outcome.
void startServices(Session& s);

}  // namespace scv::supervisor
