#pragma once
// The input side of one data topic for a service: its samples and, in lockstep, the writer's
// marks (on a tick's last sample, or a TopicMark for a tick without one; scv/dds/lockstep.hpp,
// TopicTickGate). Communication faults can deliver 0, 1 or
// several samples of a topic in one tick, so a lockstep reader does not wait for "the sample of
// tick k" but for the mark of tick k and the samples it counts; real-time readers take whatever
// arrived since their last period.
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "scv/dds/lockstep.hpp"
#include "scv/dds/participant.hpp"
#include "scv/dds/service_node.hpp"

namespace scv::dds {

template <class T>
struct Received {
  T sample;
  // The sample comes from another DDS writer than the one before it (a restarted service: its
  // sequence numbers start again at 0).
  bool from_new_writer = false;
};

template <class T>
class TickInput {
 public:
  using Handle = typename Reader<T>::Handle;
  // topic: the data topic's fault-target name (truth, sensor, command, actuator), as in TopicMark.
  TickInput(Participant& p, std::string topic) : topic_(std::move(topic)), gate_(topic_) {
    data_ = p.makeReader<T>();
    marks_ = p.makeReader<TopicMark>(topicMarkName(topic_));
  }
  ~TickInput() {
    // the readers' listener threads call into this object: stop them first
    marks_.reset();
    data_.reset();
  }
  TickInput(const TickInput&) = delete;
  TickInput& operator=(const TickInput&) = delete;

  void start() {
    data_->start(
        [this](const T& s, const Handle& writer) {
          {
            std::lock_guard lk(m_);
            arrived_.push_back(Received<T>{s, have_writer_ && !(writer == writer_)});
            writer_ = writer;
            have_writer_ = true;
            if (s.header().mark_tick() >= 0) onMark(s.header().mark_tick(), s.header().mark_published());
          }
          cv_.notify_all();
        },
        {}, false);
    marks_->start(
        [this](const TopicMark& mk, const typename Reader<TopicMark>::Handle&) {
          if (mk.topic().to_string() != topic_) return;
          {
            std::lock_guard lk(m_);
            onMark(mk.header().tick(), mk.published());
          }
          cv_.notify_all();
        },
        {}, false);
  }

  // Lockstep, a restarted service: the first tick it takes is `tick`, its writer published `count`
  // samples before (ServiceArgs::resume_*). Call before start().
  void resumeAt(int64_t tick, uint64_t count) {
    std::lock_guard lk(m_);
    gate_.resumeAt(tick, count);
  }

  Reader<T>& reader() { return *data_; }
  Reader<TopicMark>& markReader() { return *marks_; }
  const std::string& topic() const { return topic_; }

  // Lockstep: waits up to `timeout` until the writer's mark of `tick` arrived and every sample it
  // counts; returns those samples (arrival order; possibly none). nullopt on timeout.
  // ProtocolError if the marks went backwards.
  std::optional<std::vector<Received<T>>> waitTick(int64_t tick, std::chrono::steady_clock::duration timeout) {
    std::unique_lock lk(m_);
    const bool done = cv_.wait_for(lk, timeout, [&] {
      if (!error_.empty()) return true;
      // take samples only up to the mark's count: later ones belong to a later tick
      while (!arrived_.empty()) {
        const auto missing = gate_.missing(tick);
        if (!missing || *missing == 0) break;
        taken_.push_back(std::move(arrived_.front()));
        arrived_.pop_front();
        gate_.onSample();
      }
      return gate_.complete(tick);
    });
    if (!error_.empty()) throw ProtocolError(error_);
    if (!done) return std::nullopt;
    std::vector<Received<T>> out;
    out.swap(taken_);
    return out;
  }

  // Real time: like takeAll, but first waits until a sample of tick >= `tick` has arrived or
  // `deadline` passed (a reader that wakes just after its input's writer: the hop may not be done).
  std::vector<Received<T>> takeAllAwaiting(int64_t tick, std::chrono::steady_clock::time_point deadline) {
    std::unique_lock lk(m_);
    cv_.wait_until(lk, deadline, [&] {
      for (const auto& r : arrived_)
        if (r.sample.header().tick() >= tick) return true;
      return false;
    });
    std::vector<Received<T>> out(std::make_move_iterator(arrived_.begin()), std::make_move_iterator(arrived_.end()));
    arrived_.clear();
    return out;
  }

  // Real time: every sample that arrived since the last call, in arrival order.
  std::vector<Received<T>> takeAll() {
    std::lock_guard lk(m_);
    std::vector<Received<T>> out(std::make_move_iterator(arrived_.begin()), std::make_move_iterator(arrived_.end()));
    arrived_.clear();
    return out;
  }

 private:
  void onMark(int64_t tick, uint64_t published) {  // under m_
    try {
      gate_.onMark(tick, published);
    } catch (const ProtocolError& e) {
      if (error_.empty()) error_ = e.what();
    }
  }
  std::string topic_;
  std::mutex m_;
  std::condition_variable cv_;
  TopicTickGate gate_;
  std::deque<Received<T>> arrived_;
  std::vector<Received<T>> taken_;  // of the tick being waited for
  Handle writer_{};
  bool have_writer_ = false;
  std::string error_;
  std::unique_ptr<Reader<T>> data_;
  std::unique_ptr<Reader<TopicMark>> marks_;
};

// Lockstep: the samples of `tick` on `in` (see TickInput::waitTick), polling the shutdown flag and
// the supervisor's stop. nullopt on shutdown or stop.
template <class T>
std::optional<std::vector<Received<T>>> waitTickSamples(ServiceNode& node, TickInput<T>& in, int64_t tick) {
  while (!shutdownRequested() && !node.stopReceived())
    if (auto s = in.waitTick(tick, kPollSlice)) return s;
  return std::nullopt;
}

}  // namespace scv::dds
