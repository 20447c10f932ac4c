#include "scv/dds/periodic_timer.hpp"

#include <cerrno>
#include <stdexcept>

namespace scv::dds {

int64_t monotonicNowNs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

void sleepUntilNs(int64_t t_ns) {
  timespec ts;
  ts.tv_sec = t_ns / 1000000000LL;
  ts.tv_nsec = t_ns % 1000000000LL;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

PeriodicTimer::PeriodicTimer(int64_t period_ns, int64_t epoch_ns) : period_ns_(period_ns), epoch_ns_(epoch_ns) {
  if (period_ns <= 0) throw std::invalid_argument("PeriodicTimer: period must be > 0");
}

int64_t PeriodicTimer::waitNext() {
  int64_t next = k_ + 1;
  const int64_t now = monotonicNowNs();
  if (k_ >= 0 && now > startOf(next)) {
    // The work of period k_ ended after its deadline: skip what can no longer be served.
    ++misses_;
    next = (now - epoch_ns_) / period_ns_ + 1;
  }
  if (k_ < 0 && now > startOf(0)) next = (now - epoch_ns_) / period_ns_ + 1;  // started late
  elapsed_ = k_ < 0 ? 1 : next - k_;
  k_ = next;
  sleepUntilNs(startOf(k_));
  const int64_t woke = monotonicNowNs();
  wake_latency_ns_ = woke - startOf(k_);
  last_interval_ns_ = last_wake_ns_ ? woke - last_wake_ns_ : 0;
  last_wake_ns_ = woke;
  return k_;
}

}  // namespace scv::dds
