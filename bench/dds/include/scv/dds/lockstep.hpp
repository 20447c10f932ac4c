#pragma once
// The lockstep clock protocol, free of DDS so that it can be tested alone.
//
// The supervisor publishes BenchClock(k) (phase run). Every service does its work for tick k in the
// order fixed by the data flow (plant truth(k) -> sensor sample(k) -> mpc command(k) -> actuator
// state(k) -> plant integrates [t_k, t_k+T]) and then answers TickAck(k). Only when every expected
// service has answered for k (and the recorder holds every sample of k) is BenchClock(k+1) sent.
// After the last tick the supervisor sends BenchClock(phase stop).
//
// A data topic may carry 0, 1 or several samples in one tick (communication faults drop, delay,
// duplicate and reorder them at the writer). So each writer, after its samples of tick k, publishes
// a TopicMark(k) with the number of samples it has published on the topic so far; a reader (a
// service, the recorder) is done with tick k of the topic once it holds that mark and that many
// samples (TopicTickGate).
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace scv::dds {

class ProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Collects the acks of one tick at a time.
class TickBarrier {
 public:
  explicit TickBarrier(std::vector<std::string> services);
  // Starts waiting for tick k; acks of k that arrived early (before begin) are kept.
  void begin(int64_t tick);
  // Records service's ack of tick. Throws ProtocolError for an unknown service, a duplicate ack,
  // or an ack of a tick that is already complete or more than one ahead (a lost/reordered ack).
  void ack(const std::string& service, int64_t tick);
  bool complete() const;
  int64_t tick() const { return tick_; }
  std::vector<std::string> missing() const;  // services not yet answered for the current tick
  // No longer waits for `service` (killed by a process fault; called between ticks). Throws
  // ProtocolError for an unknown service.
  void remove(const std::string& service);
  // Waits for `service` again from the next begin() on (restarted after a process fault; called
  // between ticks). Throws ProtocolError if it is already waited for.
  void add(const std::string& service);

 private:
  std::vector<std::string> services_;
  int64_t tick_ = -1;
  std::set<std::string> answered_;
  std::set<std::string> early_;  // answered tick_+1 already
};

// One reader's view of one lockstep data topic: the writer's marks (tick, published so far) and the
// samples taken. Marks come in tick order (one writer, reliable); samples and marks travel on
// different topics, so either may arrive first.
class TopicTickGate {
 public:
  explicit TopicTickGate(std::string topic) : topic_(std::move(topic)) {}
  // The writer's mark of `tick`. Throws ProtocolError if the marks go back in tick or in count.
  void onMark(int64_t tick, uint64_t published);
  void onSample() { ++taken_; }
  // A reader that joins at `tick` (a restarted service): the writer had published `count` samples
  // before it; the marks of earlier ticks will not come.
  void resumeAt(int64_t tick, uint64_t count) {
    marks_.clear();
    last_tick_ = tick - 1;
    last_count_ = count;
    taken_ = count;
  }
  // The mark of tick arrived and every sample it counts has been taken.
  bool complete(int64_t tick) const;
  // Samples tick's mark counts beyond those taken (nullopt: no mark of tick yet).
  std::optional<uint64_t> missing(int64_t tick) const;
  uint64_t taken() const { return taken_; }
  int64_t lastMarkedTick() const { return last_tick_; }
  uint64_t lastMarkedCount() const { return last_count_; }  // published count of the newest mark
  const std::string& topic() const { return topic_; }

 private:
  std::string topic_;
  std::map<int64_t, uint64_t> marks_;  // tick -> published count (the few newest ticks)
  int64_t last_tick_ = -1;
  uint64_t last_count_ = 0;
  uint64_t taken_ = 0;
};

// Bench time of tick k: k * dt, computed (not accumulated) so that every process gets the
// bit-identical value for the same k.
inline double tickTime(int64_t k, double dt) { return static_cast<double>(k) * dt; }

// Number of ticks of a run of `duration` with tick period dt (rounded to the nearest integer:
// 1.0 / 0.008 is 124.99999999999999 in binary).
int64_t tickCount(double duration, double dt);

}  // namespace scv::dds
