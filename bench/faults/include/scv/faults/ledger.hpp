#pragma once
// Detection bookkeeping for summary.json. Services report what they noticed as Detections (as bench
// events); the run supervisor feeds every fault event and detection into one FaultLedger, which
// attributes each detection to the faults that can cause it and emits the summary's `faults` array.
#include <optional>
#include <string>
#include <vector>

#include "scv/common/json.hpp"
#include "scv/faults/fault_schedule.hpp"

namespace scv::faults {

// Something a service noticed.
struct Detection {
  double t_s = 0.0;  // bench time it was noticed
  DetectionSignal signal = DetectionSignal::kSampleRejected;
  std::string subject;   // channel ("z"), topic ("command"), service ("mpc"), actuator
                         // ("fin"), "can"; empty: unspecified (matches any fault)
  std::string reaction;  // what reacted, e.g. "mpc: sample rejected (nan on z)"
  // BenchEvent.kind "fault_detected"; text "signal=sample_rejected subject=z | mpc: sample rejected ..."
  static constexpr const char* kBenchKind = "fault_detected";
  std::string benchText() const;
  // nullopt if bench_kind is not kBenchKind; FaultError if the text is malformed.
  static std::optional<Detection> fromBenchEvent(const std::string& bench_kind, const std::string& text, double t_s);
};

// Whether fault `f` can explain detection `d`: the kind lists the signal and the subject is empty
// or related to the target (its channel/topic/actuator; for a process fault the service and the
// topics and channels downstream of it; for comm faults on the truth or sensor topic any channel).
bool explains(const FaultSpec& f, const Detection& d);

struct LedgerEntry {
  FaultSpec spec;
  std::string origin;
  double injected_at_s = 0.0;
  std::optional<double> cleared_at_s;   // nullopt: still active at the end of the run
  std::optional<double> detected_at_s;  // nullopt: went unnoticed
  std::vector<std::string> reacted;     // distinct reactions, in the order first seen
};

class FaultLedger {
 public:
  // A detection is attributed to the faults active at its time that can explain it; when there is
  // none, to those cleared at most grace_s before it (the effects of a cleared fault outlive it:
  // delayed samples still in flight, a restarting service).
  explicit FaultLedger(double grace_s = 1.0) : grace_s_(grace_s) {}
  void onEvent(const FaultEvent& e);
  // Returns the ids of the faults it was attributed to (empty: kept as unattributed).
  std::vector<std::string> onDetection(const Detection& d);
  // Feeds a raw bench event (kind/text/time as published); ignores non-fault kinds.
  void onBenchEvent(const std::string& kind, const std::string& text, double t_s);

  const std::vector<LedgerEntry>& entries() const { return entries_; }
  const std::vector<Detection>& unattributed() const { return unattributed_; }
  // summary.json's "faults": [{id, kind, target, origin, params, injected_at_s, cleared_at_s,
  // detected_at_s, detection_latency_s, reacted: [...]}], in injection order; nulls where absent.
  scv::common::Json toJson() const;
  // summary.json's "unattributed_detections": [{t_s, signal, subject, reaction}] in the order
  // seen: what the detectors noticed that no injected fault explains (a real anomaly of the run,
  // e.g. a service that stalled, or a fault the bench did not inject).
  scv::common::Json unattributedJson() const;

 private:
  double grace_s_;
  std::vector<LedgerEntry> entries_;
  std::vector<Detection> unattributed_;
};

}  // namespace scv::faults
