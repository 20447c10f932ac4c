#pragma once
// How every service runs (ServiceLoop): start-up (ready once its input and output are matched),
// then lockstep or real time. The service supplies only what it does in a tick; the loop owns the
// tick gate, the crash switch, the acks, the progress heartbeat and the real-time periods:
//
//   lockstep, driven by the input topic's tick gate (sensor-emulator, mpc, gateway):
//     for k: wait for input tick k; body(k, t_k, samples); TickAck(k)
//   lockstep, driven by the clock (plant):
//     on BenchClock(k): before(k, t_k); wait for input tick k; body(k, t_k, samples); TickAck(k)
//   real time: every period at the service's phase, body(loop, k); the period's record
//     (rt_<service>.csv) judged by the wake-up (Deadline::kWakeUp) or by the body (kOwn: the mpc
//     judges the end of its computation)
#include <chrono>
#include <cmath>
#include <cstdint>
#include <utility>

#include "realtime_loop.hpp"
#include "scv/dds/lockstep.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/dds/tick_input.hpp"
#include "service_setup.hpp"

namespace scv::services {

class ServiceLoop {
 public:
  enum class Deadline { kWakeUp, kOwn };

  // done: the service's own count of what it did (samples, steps, ticks) for its heartbeat.
  ServiceLoop(scv::dds::ServiceNode& node, const ServiceContext& ctx, const char* service, const uint64_t& done)
      : node_(node),
        mode_(ctx.args.mode),
        tick_period_s_(ctx.scenario.tickPeriod()),
        crash_(ctx.bench, service),
        done_(done) {}

  // Ready once the input's writer (one service) and the output's readers (its service and the
  // recorder) are matched, and the fault plumbing's recorder.
  template <class In, class Out, class Faults>
  void waitReady(In& input, Out& output, Faults& faults) {
    input.reader().waitMatched(1, std::chrono::seconds(30));
    output.waitMatched(2);
    faults.waitMatched();
    node_.setState(scv::dds::ServiceState::kReady);
  }

  bool lockstep() const { return mode_ == scv::dds::Mode::kLockstep; }

  // body(k, t, std::vector<Received<T>>) for every tick from first_tick until the stop.
  template <class T, class Body>
  int runLockstep(scv::dds::TickInput<T>& input, long first_tick, Body&& body) {
    for (long k = first_tick;; ++k) {
      auto samples = scv::dds::waitTickSamples(node_, input, k);
      if (!samples) break;
      const double t = beginTick(k);
      body(k, t, std::move(*samples));
      endTick(k, t);
    }
    node_.setState(scv::dds::ServiceState::kStopping);
    return 0;
  }

  // The clock-driven form: before(k, t) on BenchClock(k), then body(k, t, samples) once the
  // input's tick k is complete.
  template <class T, class Before, class Body>
  int runLockstepOnClock(scv::dds::TickInput<T>& input, Before&& before, Body&& body) {
    while (auto clock = node_.waitClock()) {
      if (clock->phase() == static_cast<int>(scv::dds::ClockPhase::kStop)) break;
      const long k = clock->header().tick();
      const double t = beginTick(k);
      before(k, t);
      auto samples = scv::dds::waitTickSamples(node_, input, k);
      if (!samples) break;
      body(k, t, std::move(*samples));
      endTick(k, t);
    }
    node_.setState(scv::dds::ServiceState::kStopping);
    return 0;
  }

  // body(RealtimeLoop&, k) -> bool (missed, read with Deadline::kOwn) for every period k of
  // period_s at `phase` until `periods` periods have passed or the stop.
  template <class Body>
  int runRealtime(double period_s, double phase, long periods, Deadline deadline, Body&& body) {
    RealtimeLoop loop(node_, period_s, tick_period_s_, phase);
    if (!loop.waitStart()) return 0;
    const long ticks_per_period = std::lround(period_s / tick_period_s_);
    uint64_t own_misses = 0;
    auto misses = [&] { return deadline == Deadline::kOwn ? own_misses : loop.timer().deadlineMisses(); };
    for (long k; loop.next(periods, k);) {
      if (deadline == Deadline::kWakeUp) loop.logWake(k);
      crash_.atTick(k * ticks_per_period);
      const bool missed = body(loop, k);
      if (deadline == Deadline::kOwn) {
        own_misses += missed;
        loop.logPeriod(k, missed);
      }
      node_.setProgress(done_, misses(), loop.lastIntervalS(), scv::dds::tickTime(k, period_s));
    }
    loop.finish(done_, misses(), scv::dds::tickTime(periods, period_s));
    return 0;
  }

 private:
  double beginTick(long k) {
    node_.setState(scv::dds::ServiceState::kRunning);
    crash_.atTick(k);
    return scv::dds::tickTime(k, tick_period_s_);
  }
  void endTick(long k, double t) {
    node_.ackTick(k, t);
    node_.setProgress(done_, 0, 0.0, t);
  }

  scv::dds::ServiceNode& node_;
  scv::dds::Mode mode_;
  double tick_period_s_;
  CrashSwitch crash_;
  const uint64_t& done_;
};

}  // namespace scv::services
