#pragma once
// The output side of one data topic for a service (docs/faults.md, "Who applies what"): every
// sample gets its sequence number first, then goes through the topic's CommFaultQueue (drop,
// delay, duplicate, reorder in bench time), and what the queue releases at the tick's bench time
// is written. In lockstep the tick ends with the topic's TopicMark (how many samples were written
// so far), which is how the readers know that a tick brought 0, 1 or several samples.
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "scv/dds/participant.hpp"
#include "scv/faults/appliers.hpp"

namespace scv::services {

template <class T>
class TopicOutput {
 public:
  // topic: the fault-target name (truth, sensor, command, actuator); faults: the scenario's.
  TopicOutput(scv::dds::Participant& p, std::string topic, const std::vector<scv::faults::FaultSpec>& faults,
              uint64_t seed, bool lockstep)
      : topic_(std::move(topic)), lockstep_(lockstep), queue_(topic_, faults, seed) {
    data_ = p.makeWriter<T>();
    if (lockstep_) marks_ = p.makeWriter<scv::dds::TopicMark>();
  }

  // The topic's fault applier: the service dispatches fault commands to it and advances it with
  // its other appliers, before send()/release() of the tick.
  scv::faults::CommFaultQueue<T>& faults() { return queue_; }

  // Waits (bounded) for `data_readers` readers of the samples and, in lockstep, for the mark
  // readers (every service and the recorder read the one mark topic).
  void waitMatched(int data_readers) {
    data_->waitMatched(data_readers, std::chrono::seconds(30));
    if (marks_) marks_->waitMatched(kMarkReaders, std::chrono::seconds(30));
  }

  // The sample of bench time t: stamped, through the fault queue, then release(t, tick).
  void send(T& sample, double t, long tick) {
    data_->stamp(sample);
    queue_.push(sample, t);
    release(t, tick);
  }
  // Writes what the fault queue releases at t (earlier, delayed samples) and, in lockstep, the
  // mark of `tick`. Alone, for a tick in which the service had no sample of its own.
  void release(double t, long tick) {
    for (T& s : queue_.popReady(t)) {
      if (!data_->publishStamped(s))
        throw scv::dds::DdsError("cannot publish on " + std::string(scv::dds::TopicTraits<T>::kName) + " at tick " +
                                 std::to_string(tick));
      ++written_;
    }
    if (!marks_) return;
    scv::dds::TopicMark m;
    m.header().t_s(t);
    m.header().tick(tick);
    m.topic(topic_);
    m.published(written_);
    if (!marks_->publish(m)) throw scv::dds::DdsError("cannot publish the " + topic_ + " mark of tick " + std::to_string(tick));
  }
  uint64_t written() const { return written_; }

 private:
  static constexpr int kMarkReaders = 5;  // the four services and the recorder
  std::string topic_;
  bool lockstep_;
  scv::faults::CommFaultQueue<T> queue_;
  std::unique_ptr<scv::dds::Writer<T>> data_;
  std::unique_ptr<scv::dds::Writer<scv::dds::TopicMark>> marks_;
  uint64_t written_ = 0;
};

}  // namespace scv::services
