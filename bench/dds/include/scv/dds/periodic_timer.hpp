#pragma once
// Real-time mode: a periodic loop on absolute deadlines (clock_nanosleep(CLOCK_MONOTONIC,
// TIMER_ABSTIME)), so that a late wake-up never shifts the later periods. Period k starts at
// epoch + k*T; its work must end before epoch + (k+1)*T, else it is a deadline miss. After a miss the
// loop skips to the next period still ahead (no burst of catch-up periods) and says how many
// periods elapsed, so that the plant can integrate the wall time that really passed.
#include <cmath>
#include <cstdint>
#include <ctime>
#include <vector>

namespace scv::dds {

int64_t monotonicNowNs();
void sleepUntilNs(int64_t t_ns);  // CLOCK_MONOTONIC, TIMER_ABSTIME, restarted on EINTR

// Real-time phase plan within one bench tick, as fractions of the tick. Each stage wakes after the
// stage that feeds it, so a truth sample crosses sensor -> mpc -> gateway within the tick it was
// taken in, and the plant integrates the elapsed tick with the actuator state computed from the
// truth it published at the tick's start: the same data dependency as lockstep, plus only the
// real transport and compute latency. (With every service waking at the same instant, each hop
// would read the previous tick's sample: three ticks of extra loop delay, which the controllers,
// designed for the ZOH model, do not tolerate.) The mpc has kGateway - kMpc of the tick to compute
// and deliver its command; the gateway waits up to kGatewayCommandWait past its phase for it, and
// a command later than that is applied one tick later and is a deadline miss.
struct RealtimePhase {
  static constexpr double kPlant = 0.0;
  static constexpr double kSensor = 0.1;
  static constexpr double kMpc = 0.2;
  static constexpr double kGateway = 0.7;
  // The mpc waits up to this much of the tick after its wake-up for the tick's sensor sample
  // (mpc_service.cpp); it then has kGateway - kMpc - kMpcSampleWait = 0.35 of the tick left.
  static constexpr double kMpcSampleWait = 0.15;
  // The mpc's command is due at kGateway; its controller's budget ends this much of the tick
  // before, for publishing and the DDS hop (~0.1-1 ms on a loaded loopback).
  static constexpr double kCommandMargin = 0.05;
  // The sensor emulator waits up to this much of the tick after its wake-up for the tick's plant
  // truth (sensor_service.cpp): without it, a truth sample that arrived just after the wake-up
  // was sampled a tick late (measured: the first tick's, in 3 of 12 real-time runs on this
  // machine, which then started one tick late). It still publishes before the mpc's wake-up.
  static constexpr double kSensorTruthWait = 0.05;
  // The gateway waits up to this much of the tick after its wake-up for the tick's command
  // (gateway_service.cpp), which the solver's budget check (between iterations) and the hop can
  // deliver after kGateway: applying the previous command for one more tick instead perturbed
  // the paper's controllers, whose moves are tens of rad (measured: performance.md "Bench (DDS)").
  // The actuator state then still reaches the plant before the next tick, 0.2 of a tick later.
  static constexpr double kGatewayCommandWait = 0.1;
  // The run's first tick waits longer for its inputs: the first sample on each DDS path is slow
  // (measured in real-time runs of the 1 m step: the plant's first truth publish took 0.2-0.6 ms
  // against a few tens of us later on, and in 1 of 10 runs that truth had still not reached the
  // sensor emulator 0.7 ms after the publish returned, so the run started a tick late). The
  // sensor then publishes by 0.3 of the tick, and the mpc, which waits until 0.5, still has 0.2
  // of the tick (1.6 ms) for its first solve (~0.9 ms at N = 3) before the gateway's phase.
  static constexpr double kSensorFirstTruthWait = 0.2;
  static constexpr double kMpcFirstSampleWait = 0.3;
};
inline int64_t phasedEpochNs(int64_t epoch_ns, double tick_period_s, double fraction) {
  return epoch_ns + static_cast<int64_t>(fraction * tick_period_s * 1e9 + 0.5);
}

class PeriodicTimer {
 public:
  PeriodicTimer(int64_t period_ns, int64_t epoch_ns);
  // Sleeps until the start of the next period and returns its index k. The period just finished is
  // judged first: if now is already past its end, deadlineMisses() grows and the periods that
  // can no longer be served are skipped (elapsedPeriods() > 1).
  int64_t waitNext();
  int64_t period() const { return k_; }                // index of the current period (-1 before the first)
  int64_t elapsedPeriods() const { return elapsed_; }  // periods since the previous waitNext()
  uint64_t deadlineMisses() const { return misses_; }
  // Wake-up latency of the current period (actual wake - scheduled start), ns.
  int64_t wakeLatencyNs() const { return wake_latency_ns_; }
  // Actual interval between this wake-up and the previous one, ns (0 for the first).
  int64_t lastIntervalNs() const { return last_interval_ns_; }
  int64_t startOf(int64_t k) const { return epoch_ns_ + k * period_ns_; }
  int64_t periodNs() const { return period_ns_; }

 private:
  int64_t period_ns_;
  int64_t epoch_ns_;
  int64_t k_ = -1;
  int64_t elapsed_ = 0;
  uint64_t misses_ = 0;
  int64_t wake_latency_ns_ = 0;
  int64_t last_interval_ns_ = 0;
  int64_t last_wake_ns_ = 0;
};

// The timer of a service's real-time loop: period `period_s` from the run's common epoch, shifted
// by the service's phase (a RealtimePhase fraction of the bench tick).
inline PeriodicTimer realtimeTimer(double period_s, int64_t epoch_ns, double tick_period_s, double phase) {
  return PeriodicTimer(static_cast<int64_t>(std::llround(period_s * 1e9)),
                       phasedEpochNs(epoch_ns, tick_period_s, phase));
}

}  // namespace scv::dds
