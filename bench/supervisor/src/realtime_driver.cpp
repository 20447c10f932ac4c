#include "scv/supervisor/realtime_driver.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ostream>
#include <thread>

#include "scv/dds/periodic_timer.hpp"
#include "scv/supervisor/live_bench.hpp"

namespace scv::supervisor {
using namespace scv::dds;

RealtimeDriver::RealtimeDriver(Session& s) : s_(s), process_faults_(s.input().faults) {}

void RealtimeDriver::run() {
  const double dt = s_.input().scenario.tickPeriod();
  const int64_t n_ticks = s_.input().scenario.ticks();
  const int64_t epoch = monotonicNowNs() + 300'000'000;
  s_.publishClock(0, 0.0, ClockPhase::kRun, epoch);
  const int64_t end = epoch + static_cast<int64_t>(n_ticks * dt * 1e9) + 100'000'000;
  if (s_.options().until_stopped) publishLiveState(epoch);
  while (s_.check(false) && monotonicNowNs() < end) {
    if (s_.stopRequested()) break;
    applyProcessFaults(std::max(0.0, (monotonicNowNs() - epoch) * 1e-9), epoch);
    if (s_.options().until_stopped) updateLiveState();
    const double t = std::max(0.0, (monotonicNowNs() - epoch) * 1e-9);
    s_.progress(std::min(t, s_.input().scenario.duration_s), false);
    s_.notifier().waitFor(std::chrono::milliseconds(20));
  }
  if (s_.options().until_stopped) removeLiveState(::getpid());
  // the bench time elapsed, also of a run that failed: how far it got
  s_.setTicksDone(std::clamp<int64_t>(static_cast<int64_t>((monotonicNowNs() - epoch) * 1e-9 / dt), 0, n_ticks));
}

// The state file says "running": published once bench time has started, so that a live injection
// made as soon as it appears is stamped with a bench time > 0 (not queued in the start-up lead and
// applied at t = 0).
void RealtimeDriver::publishLiveState(int64_t epoch) {
  while (monotonicNowNs() < epoch) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  LiveBenchState& st = live_state_;
  st.pid = ::getpid();
  st.domain = s_.site().domain;
  st.run_dir = s_.site().dir.string();
  st.scenario = s_.options().scenario;
  st.qos = s_.site().qos;
  st.network = s_.participantNetwork().args();
  st.security_dir = s_.input().security_dir;
  try {
    writeLiveState(st);
    s_.log() << "scvbench up: bench running (DDS domain " << st.domain << "); state in " << liveStatePath()
             << "; stop with Ctrl-C or 'scvbench down'\n";
  } catch (const std::exception& e) {
    s_.fail(1, e.what());
  }
}

void RealtimeDriver::updateLiveState() {
  const std::vector<std::string> down(s_.downByFault().begin(), s_.downByFault().end());
  if (live_state_.pid <= 0 || down == live_state_.down) return;
  live_state_.down = down;
  try {
    writeLiveState(live_state_);
  } catch (const std::exception& e) {
    s_.log() << "scvbench up: cannot update the state file: " << e.what() << "\n";
  }
}

// The scheduled process faults due at t_bench and the live ones received since the last call.
void RealtimeDriver::applyProcessFaults(double t_bench, int64_t epoch) {
  for (const auto& c : s_.recorder().takeFaultCommands()) {
    try {
      process_faults_.handle(fromIdl(c), t_bench);
    } catch (const std::exception&) {
      // not a process fault the supervisor could apply; the services report their own
    }
  }
  std::vector<scv::faults::FaultEvent> pev;
  for (const auto& a : process_faults_.step(t_bench, &pev)) {
    using scv::faults::ProcessAction;
    if (a.action == ProcessAction::kKill) {
      s_.killByFault(a.service, a.signal);
    } else if (a.action == ProcessAction::kPause) {
      s_.pauseByFault(a.service);
    } else if (a.action == ProcessAction::kResume) {
      s_.resumeByFault(a.service);
    } else if (a.action == ProcessAction::kRestart) {
      // a new process joins the running bench on the common epoch (it missed the start sample)
      s_.restart(a.service, {"--epoch", std::to_string(epoch)});
      s_.markUp(a.service);
    }
  }
  for (const auto& e : pev) s_.event(0, e.benchKind(), e.benchText(), e.t_s);
}

}  // namespace scv::supervisor
