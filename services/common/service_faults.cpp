#include "service_faults.hpp"

#include <chrono>

#include "scv/faults/fault_schedule.hpp"

namespace scv::services {
using namespace scv::dds;

scv::faults::FaultCommand fromIdl(const scv::dds::FaultCommand& c) {
  scv::faults::FaultCommand f;
  f.action = c.action() == 1 ? scv::faults::FaultCommand::Action::kClear : scv::faults::FaultCommand::Action::kInject;
  f.spec.id = c.id().to_string();
  f.spec.kind = c.kind().to_string();
  f.spec.target = c.target().to_string();
  f.spec.start_s = c.start_s();
  f.spec.duration_s = scv::faults::durationFromIdl(c.duration_s());
  std::vector<std::pair<std::string, std::string>> kv;
  for (const auto& p : c.params()) kv.emplace_back(p.key().to_string(), p.value().to_string());
  f.spec.params = scv::faults::paramsFromKeyValues(kv);
  return f;
}

ServiceFaults::ServiceFaults(Participant& p, const std::string& service, const scv::hil::Scenario& s)
    : service_(service), participant_(p), scheduled_(scv::faults::parseFaults(s.faults, s.file)) {
  events_pub_ = p.makeWriter<BenchEvent>();
  command_sub_ = p.makeReader<scv::dds::FaultCommand>();
  command_sub_->start();
}

void ServiceFaults::waitMatched() { events_pub_->waitMatched(1, std::chrono::seconds(10)); }

void ServiceFaults::event(int severity, const std::string& kind, const std::string& text, double t, long tick) {
  BenchEvent e = makeBenchEvent(severity, kind, text, t, tick);
  events_pub_->publish(e);
}

void ServiceFaults::dispatch(double t, long tick, const std::vector<scv::faults::ScheduledApplier*>& appliers) {
  while (auto c = command_sub_->waitNext(std::chrono::milliseconds(0))) {
    scv::faults::FaultCommand cmd;
    try {
      cmd = fromIdl(*c);
    } catch (const std::exception& e) {
      event(1, "fault_rejected", service_ + ": " + e.what(), t, tick);
      continue;
    }
    for (auto* a : appliers) {
      const auto r = a->handle(cmd, t);
      if (r.status == scv::faults::CommandResult::Status::kRejected)
        event(1, "fault_rejected", service_ + ": " + r.message, t, tick);
    }
  }
}

void ServiceFaults::advance(double t, long tick, const std::vector<scv::faults::ScheduledApplier*>& appliers) {
  for (auto* a : appliers) publish(a->advance(t), tick);
  pollInputDeadlines(t, tick);
}

void ServiceFaults::pollInputDeadlines(double t, long tick) {
  const auto inputs = participant_.inputDeadlines();
  for (size_t i = deadlines_.size(); i < inputs.size(); ++i)  // readers started since the last poll
    deadlines_.push_back({inputs[i], scv::faults::DeadlineMonitor(inputs[i]->topic, service_),
                          scv::faults::WriterLivelinessMonitor(inputs[i]->topic, inputs[i]->writer, service_)});
  for (auto& in : deadlines_) {
    const auto r = in.deadline.update(t, in.status->missed.load(), in.status->received.load());
    if (r.detection) publish(*r.detection, tick);
    if (r.recovered)
      event(0, "deadline_recovered", service_ + ": samples on " + in.status->topic + " are back", t, tick);
    const auto l = in.liveliness.update(t, in.status->writers_lost.load(), in.status->writers_alive.load());
    if (l.detection) publish(*l.detection, tick);
    if (l.recovered)
      event(0, "liveliness_recovered",
            service_ + ": the writer of " + in.status->topic + " (" + in.status->writer + ") is alive again", t, tick);
  }
}

void ServiceFaults::publish(const std::vector<scv::faults::FaultEvent>& events, long tick) {
  for (const auto& e : events) event(0, e.benchKind(), e.benchText(), e.t_s, tick);
}

void ServiceFaults::publish(const scv::faults::Detection& d, long tick) {
  event(1, scv::faults::Detection::kBenchKind, d.benchText(), d.t_s, tick);
}

}  // namespace scv::services
