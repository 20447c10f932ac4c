#pragma once
// The fault plumbing every service shares (docs/faults.md, "Who applies what"): the scenario's
// scheduled faults, the live fault commands from the fault-command topic, and the bench events a
// service publishes for what its appliers and detectors report. The appliers themselves are owned
// by each service; this class only moves commands to them and their events to the bench.
#include <memory>
#include <string>
#include <vector>

#include "scv/dds/participant.hpp"
#include "scv/dds/tick_input.hpp"
#include "scv/faults/appliers.hpp"
#include "scv/faults/detectors.hpp"
#include "scv/faults/ledger.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/hil/tick_report.hpp"

namespace scv::services {

// IDL FaultCommand -> the plain form the appliers take (parameter values that are not numbers:
// scv::faults::FaultError).
scv::faults::FaultCommand fromIdl(const scv::dds::FaultCommand& c);

// Also the tick classes' report (scv::hil::TickReport): their detections and events become bench events.
class ServiceFaults : public scv::hil::TickReport {
 public:
  // faults: the scenario's faults: list (already validated by the supervisor; parsed again here,
  // so a service started by hand with a bad list fails with the same file/key/line message).
  ServiceFaults(scv::dds::Participant& p, const std::string& service, const scv::hil::Scenario& s);

  const std::vector<scv::faults::FaultSpec>& scheduled() const { return scheduled_; }
  // Waits (bounded) for the recorder to match the event writer, so the first events are not lost.
  void waitMatched();
  // Passes every fault command received since the last call to each applier (handle(cmd, t)); a
  // command every applier rejects is reported as a warning event.
  void dispatch(double t, long tick, const std::vector<scv::faults::ScheduledApplier*>& appliers);
  // advance(t) of each applier, its events published; then the DDS deadlines of the service's data
  // inputs (real time: pollInputDeadlines).
  void advance(double t, long tick, const std::vector<scv::faults::ScheduledApplier*>& appliers);
  // The DDS DEADLINE counters of the participant's data inputs (scv/dds/input_deadline.hpp): a run
  // of misses is published as a deadline_missed detection (subject: the topic), the samples'
  // return as a "deadline_recovered" event; a writer's lost DDS liveliness as a liveliness_lost
  // detection (subject: the writing service), its return as "liveliness_recovered". Nothing to do in lockstep (no input
  // has a deadline).
  void pollInputDeadlines(double t, long tick);
  void publish(const std::vector<scv::faults::FaultEvent>& events, long tick);
  void publish(const scv::faults::Detection& d, long tick);
  void detection(const scv::faults::Detection& d, long tick) override { publish(d, tick); }
  // Any other bench event (e.g. the gateway's "failsafe_recovered").
  void event(int severity, const std::string& kind, const std::string& text, double t, long tick) override;

 private:
  std::string service_;
  scv::dds::Participant& participant_;
  struct WatchedInput {
    std::shared_ptr<scv::dds::InputDeadlineStatus> status;
    scv::faults::DeadlineMonitor deadline;
    scv::faults::WriterLivelinessMonitor liveliness;
  };
  std::vector<WatchedInput> deadlines_;
  std::vector<scv::faults::FaultSpec> scheduled_;
  std::unique_ptr<scv::dds::Writer<scv::dds::BenchEvent>> events_pub_;
  std::unique_ptr<scv::dds::Reader<scv::dds::FaultCommand>> command_sub_;
};

// The sequence check of a data reader (docs/faults.md, SequenceMonitor): each received sample's
// header.seq goes through a SequenceMonitor; gaps (lost samples), duplicates and out-of-order
// samples are published as detections (subject: the topic's fault-target name). screen() returns
// the samples to use, in arrival order: duplicates and samples older than the newest one seen are
// left out, so a reader never goes back to an older sample. A sample from a new writer (a
// restarted service, numbering from 0 again) starts a new check.
class SequenceCheck {
 public:
  SequenceCheck(std::string topic, std::string reader)
      : topic_(std::move(topic)), reader_(std::move(reader)), monitor_(topic_, reader_) {}
  template <class T>
  std::vector<T> screen(std::vector<scv::dds::Received<T>> arrived, double t, long tick, ServiceFaults& faults) {
    std::vector<T> out;
    for (auto& r : arrived) {
      if (r.from_new_writer) monitor_ = scv::faults::SequenceMonitor(topic_, reader_);
      const auto res = monitor_.onSample(t, r.sample.header().seq());
      if (res.detection) faults.publish(*res.detection, tick);
      if (res.deliver) out.push_back(std::move(r.sample));
    }
    return out;
  }
  const scv::faults::SequenceMonitor& monitor() const { return monitor_; }

 private:
  std::string topic_, reader_;
  scv::faults::SequenceMonitor monitor_;
};

}  // namespace scv::services
