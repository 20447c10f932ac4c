#pragma once
// The bench while it runs, shared by start-up, the two clock drivers and the stop: the
// supervisor's participant with the recorder and the clock and event writers, the service
// processes, and the run's outcome (its first failure). check() is the watchdog every waiting
// loop calls: a service that ended or lost its liveliness, or Ctrl-C, fails the run (`scvbench up`:
// Ctrl-C/SIGTERM is its normal end).
#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "scv/dds/participant.hpp"
#include "scv/dds/process_group.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/supervisor/recorder.hpp"
#include "scv/supervisor/remote_hosts.hpp"
#include "scv/supervisor/run_bench.hpp"
#include "scv/supervisor/startup.hpp"

namespace scv::supervisor {

class Session {
 public:
  using Clock = std::chrono::steady_clock;
  Session(const RunInput& in, const RunOptions& opt, const RunSite& site, std::ostream& log);

  const RunInput& input() const { return in_; }
  const RunOptions& options() const { return opt_; }
  const RunSite& site() const { return site_; }
  std::ostream& log() { return log_; }
  scv::dds::Participant& participant() { return participant_; }
  Recorder& recorder() { return rec_; }
  Notifier& notifier() { return notify_; }
  scv::dds::Writer<scv::dds::BenchClock>& clock() { return *clock_; }
  scv::dds::ProcessGroup& services() { return services_; }

  // The run's outcome: the first failure sticks (code 1 failed, 2 bad input).
  void fail(int code, const std::string& error);
  bool ok() const { return code_ == 0; }
  int code() const { return code_; }
  const std::string& error() const { return error_; }
  // Watchdog (see above); stopping: a service ending cleanly is expected. False once failed.
  bool check(bool stopping);
  // `scvbench up` was told to stop (a normal end).
  bool stopRequested() const { return stop_is_normal_; }

  // Ticks done so far (lockstep: answered; real time: elapsed); stamps the bench events.
  int64_t ticksDone() const { return ticks_done_; }
  void setTicksDone(int64_t n) { ticks_done_ = n; }
  void event(int severity, const std::string& kind, const std::string& text, double t);
  // epoch_ns: the real-time start sample's common epoch (CLOCK_MONOTONIC); false if not published.
  bool publishClock(int64_t tick, double t, scv::dds::ClockPhase phase, int64_t epoch_ns = 0);
  // The progress line on stderr (at most every 250 ms unless final_line).
  void progress(double t, bool final_line);

  // A service's command line (docs/architecture.md, "Processes"): on a remote host its paths are
  // the host's staging directory's, and every service gets its host's network options.
  std::vector<std::string> serviceArgv(const std::string& name) const;
  // Starts a service with `extra_args` after its command line, here or on its placed host (ssh);
  // throws std::runtime_error if it cannot be started.
  void spawnService(const std::string& name, const std::vector<std::string>& extra_args, const std::string& log);
  // The supervisor's own participant's network (bench.network on its placed host).
  const scv::dds::NetworkConfig& participantNetwork() const { return network_; }
  // A placed run's remote hosts (nullptr: none).
  const RemoteHosts* remoteHosts() const { return remote_.get(); }
  // Process faults: a service killed (signal 0: SIGKILL) or paused on purpose is not a failure; it
  // is down until resumed or markUp() after a restart. restart() starts a new process with
  // `extra_args` after the usual command line; false (the run failed) if it cannot be started.
  void killByFault(const std::string& service, int signal);
  void pauseByFault(const std::string& service);
  void resumeByFault(const std::string& service);
  bool restart(const std::string& service, const std::vector<std::string>& extra_args);
  void markUp(const std::string& service) { down_by_fault_.erase(service); }
  const std::set<std::string>& downByFault() const { return down_by_fault_; }

  // Stop clock, the grace period, then SIGTERM/SIGKILL for what is left; the recorder flushed.
  void stop();

 private:
  const RunInput& in_;
  const RunOptions& opt_;
  const RunSite& site_;
  std::ostream& log_;
  int code_ = 0;
  std::string error_;
  Notifier notify_;
  int64_t ticks_done_ = 0;
  std::unique_ptr<RemoteHosts> remote_;
  scv::dds::NetworkConfig network_;
  scv::dds::Participant participant_;
  Recorder rec_;
  std::unique_ptr<scv::dds::Writer<scv::dds::BenchClock>> clock_;
  std::unique_ptr<scv::dds::Writer<scv::dds::BenchEvent>> events_;
  scv::dds::ProcessGroup services_;
  bool stop_is_normal_ = false;
  std::set<std::string> killed_by_fault_, down_by_fault_;
  int restarts_ = 0;
  Clock::time_point last_progress_{};
};

}  // namespace scv::supervisor
