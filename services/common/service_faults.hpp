#pragma once
// The fault plumbing every service shares (docs/faults.md, "Who applies what"): the scenario's
// scheduled faults, the live fault commands from the fault-command topic, and the bench events a
// service publishes for what its appliers and detectors report. The appliers themselves are owned
// by each service; this class only moves commands to them and their events to the bench.
#include <memory>
#include <string>
#include <vector>

#include "scv/dds/participant.hpp"
#include "scv/faults/appliers.hpp"
#include "scv/faults/ledger.hpp"
#include "scv/hil/scenario.hpp"

namespace scv::services {

// IDL FaultCommand -> the plain form the appliers take (parameter values that are not numbers:
// scv::faults::FaultError).
scv::faults::FaultCommand fromIdl(const scv::dds::FaultCommand& c);

class ServiceFaults {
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
  // advance(t) of each applier, its events published.
  void advance(double t, long tick, const std::vector<scv::faults::ScheduledApplier*>& appliers);
  void publish(const std::vector<scv::faults::FaultEvent>& events, long tick);
  void publish(const scv::faults::Detection& d, long tick);
  // Any other bench event (e.g. the gateway's "failsafe_recovered").
  void event(int severity, const std::string& kind, const std::string& text, double t, long tick);

 private:
  std::string service_;
  std::vector<scv::faults::FaultSpec> scheduled_;
  std::unique_ptr<scv::dds::Writer<scv::dds::BenchEvent>> events_pub_;
  std::unique_ptr<scv::dds::Reader<scv::dds::FaultCommand>> command_sub_;
};

}  // namespace scv::services
