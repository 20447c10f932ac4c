#pragma once
// The output side of one data topic for a service (docs/faults.md, "Who applies what"): every
// sample gets its sequence number first, then goes through the topic's CommFaultQueue (drop,
// delay, duplicate, reorder in bench time), and what the queue releases at the tick's bench time
// is written. In lockstep the tick ends with the topic's mark (how many samples were written so
// far): on the tick's last sample, or as a TopicMark when the tick has none. That is how the
// readers know that a tick brought 0, 1 or several samples.
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "scv/dds/participant.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/dds/tick_input.hpp"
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
    if (lockstep_) marks_ = p.makeWriter<scv::dds::TopicMark>(scv::dds::topicMarkName(topic_));
  }

  // The topic's fault applier: the service dispatches fault commands to it and advances it with
  // its other appliers, before send()/release() of the tick.
  scv::faults::CommFaultQueue<T>& faults() { return queue_; }

  // Waits (bounded) for `data_readers` readers of the samples and, in lockstep, as many of the
  // marks (the topic's reader and the recorder).
  void waitMatched(int data_readers) {
    data_->waitMatched(data_readers, std::chrono::seconds(30));
    if (marks_) marks_->waitMatched(data_readers, std::chrono::seconds(30));
  }

  // The sample of bench time t: stamped, through the fault queue, then release(t, tick).
  // extra_delay_s: the sample becomes available that much later in bench time (lockstep
  // compute.mpc_delay; a multiple of the tick period, so it is released at a tick), queued like a
  // comm.delay: samples behind it wait, and the reader holds what it had meanwhile.
  void send(T& sample, double t, long tick, double extra_delay_s = 0.0) {
    data_->stamp(sample);
    queue_.push(sample, t, extra_delay_s);
    release(t, tick);
  }
  // Writes what the fault queue releases at t (earlier, delayed samples) and, in lockstep, the
  // mark of `tick`. Alone, for a tick in which the service had no sample of its own.
  void release(double t, long tick) {
    std::vector<T> due = queue_.popReady(t);
    for (size_t i = 0; i < due.size(); ++i) {
      T& s = due[i];
      const bool last = i + 1 == due.size();
      // lockstep: the tick's mark rides on its last sample (no extra message in a fault-free tick)
      s.header().mark_tick(marks_ && last ? tick : -1);
      s.header().mark_published(marks_ && last ? written_ + 1 : 0);
      if (!data_->publishStamped(s))
        throw scv::dds::DdsError("cannot publish on " + std::string(scv::dds::TopicTraits<T>::kName) + " at tick " +
                                 std::to_string(tick));
      ++written_;
    }
    if (!marks_ || !due.empty()) return;
    scv::dds::TopicMark m;
    m.header().t_s(t);
    m.header().tick(tick);
    m.topic(topic_);
    m.published(written_);
    if (!marks_->publish(m))
      throw scv::dds::DdsError("cannot publish the " + topic_ + " mark of tick " + std::to_string(tick));
  }
  uint64_t written() const { return written_; }
  // Lockstep, a restarted service: the topic's count so far (its marks continue it).
  void resumeCount(uint64_t count) { written_ = count; }

 private:
  std::string topic_;
  bool lockstep_;
  scv::faults::CommFaultQueue<T> queue_;
  std::unique_ptr<scv::dds::Writer<T>> data_;
  std::unique_ptr<scv::dds::Writer<scv::dds::TopicMark>> marks_;
  uint64_t written_ = 0;
};

// Lockstep, a service restarted by a process fault (--resume, ServiceArgs::resume_*): its input's
// tick gate starts at the resume tick with the input's count so far, and its output's marks
// continue its topic's count. Returns the first tick the service takes (0: a normal start). Call
// before in.start().
template <class In, class Out>
long resumeLockstep(const scv::dds::ServiceArgs& args, scv::dds::TickInput<In>& in, TopicOutput<Out>& out) {
  if (args.resume_tick <= 0) return 0;
  in.resumeAt(args.resume_tick, args.resume_input_count);
  out.resumeCount(args.resume_output_count);
  return static_cast<long>(args.resume_tick);
}

}  // namespace scv::services
