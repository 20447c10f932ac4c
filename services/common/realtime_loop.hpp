#pragma once
// The real-time run every service shares: wait for the supervisor's start, wake at the service's
// phase of every period (scv::dds::RealtimePhase) until the run's last period or a stop, then report
// the final progress, go to Stopping and wait for the supervisor's stop. What a service does in a
// period stays in the service; this is only the loop around it:
//   RealtimeLoop loop(node_, period_s, tick_period_s_, RealtimePhase::kSensor);
//   if (!loop.waitStart()) return 0;
//   for (long k; loop.next(periods, k);) { loop.logWake(k); ...; node_.setProgress(...); }
//   loop.finish(done, loop.timer().deadlineMisses(), t_end);
#include <chrono>
#include <cstdint>

#include "scv/dds/periodic_timer.hpp"
#include "scv/dds/service_node.hpp"

namespace scv::services {

class RealtimeLoop {
 public:
  RealtimeLoop(scv::dds::ServiceNode& node, double period_s, double tick_period_s, double phase)
      : node_(node), period_s_(period_s), tick_period_s_(tick_period_s), phase_(phase) {}

  // Waits for the supervisor's start; false when the run was stopped before it began. On true the
  // service is Running and the timer runs from the run's common epoch.
  bool waitStart() {
    auto start = node_.waitStart();
    if (!start || start->phase() == static_cast<int>(scv::dds::ClockPhase::kStop)) return false;
    timer_ = scv::dds::realtimeTimer(period_s_, start->epoch_monotonic_ns(), tick_period_s_, phase_);
    node_.setState(scv::dds::ServiceState::kRunning);
    return true;
  }

  // Sleeps until the next period and sets k to its index; false once `periods` periods have passed
  // or a stop / SIGTERM arrived. Periods the service woke too late for are skipped by the timer.
  bool next(long periods, long& k) {
    if (scv::dds::shutdownRequested() || node_.stopReceived()) return false;
    misses_before_ = timer_.deadlineMisses();
    k = static_cast<long>(timer_.waitNext());
    ++served_;
    return k < periods;
  }
  // The run's first period this service serves (its inputs' first samples are the slow ones:
  // RealtimePhase::kSensorFirstTruthWait, kMpcFirstSampleWait).
  bool first() const { return served_ == 1; }

  // The period's record (ServiceNode::logPeriod) with the timer's wake-up figures: missed when this
  // wake-up came after the end of the previous period.
  void logWake(long k) { logPeriod(k, timer_.deadlineMisses() > misses_before_); }
  // The same with the service's own verdict (the mpc judges the end of its computation).
  void logPeriod(long k, bool missed) { node_.logPeriod(k, timer_.wakeLatencyNs(), timer_.lastIntervalNs(), missed); }
  const scv::dds::PeriodicTimer& timer() const { return timer_; }
  // `fraction` of a bench tick after period k's wake-up, as the deadline of a bounded wait for
  // that period's input (TickInput::takeAllAwaiting; steady_clock is CLOCK_MONOTONIC here).
  std::chrono::steady_clock::time_point afterWake(int64_t k, double fraction) const {
    return std::chrono::steady_clock::time_point(
        std::chrono::nanoseconds(scv::dds::phasedEpochNs(timer_.startOf(k), tick_period_s_, fraction)));
  }
  double lastIntervalS() const { return timer_.lastIntervalNs() * 1e-9; }

  // The final progress (`done` periods, `misses`, the run's end time), Stopping, and the wait for
  // the supervisor's stop so that the service's last samples are taken before it leaves.
  void finish(uint64_t done, uint64_t misses, double t_end) {
    node_.setProgress(done, misses, lastIntervalS(), t_end);
    node_.setState(scv::dds::ServiceState::kStopping);
    node_.waitStop();
  }

 private:
  scv::dds::ServiceNode& node_;
  double period_s_, tick_period_s_, phase_;
  scv::dds::PeriodicTimer timer_{1, 0};
  uint64_t misses_before_ = 0;
  long served_ = 0;  // periods returned by next()
};

}  // namespace scv::services
