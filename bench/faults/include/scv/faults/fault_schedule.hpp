#pragma once
// When faults are active: a FaultSchedule holds the faults one applier is responsible for (from the
// scenario's `faults:` list and from live inject/clear commands) and answers which are active at
// bench time t. advance(t) yields the bench events (injected / cleared) in time order.
//
// Activity is a pure function of bench time: a fault is active on [start, end), end = start +
// duration, or the bench time of the clear command, or never. A live fault starts at the bench time
// at which the service receives the command (or at the command's start_s if that is later).
// Events are stamped with the bench time of the advance() call at which the service first applied
// the change (its tick), so they say when the loop actually saw the fault.
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "scv/faults/fault_spec.hpp"

namespace YAML {
class Node;
}

namespace scv::faults {

// A live fault command, the plain form of the IDL's scv::dds::FaultCommand.
struct FaultCommand {
  enum class Action { kInject = 0, kClear = 1 };
  Action action = Action::kInject;
  FaultSpec spec;  // kInject: the fault (start_s: not before this bench time; 0 = on receipt).
                   // kClear: spec.id is the fault to clear, empty = all faults.
};
// Parameter values as IDL key/value strings ("%.17g", round-trips exactly) and back; a value that
// is not a number -> FaultError naming the parameter.
std::vector<std::pair<std::string, std::string>> paramsToKeyValues(const std::map<std::string, double>& params);
std::map<std::string, double> paramsFromKeyValues(const std::vector<std::pair<std::string, std::string>>& kv);
// IDL duration convention: <= 0 means "until cleared".
inline double durationToIdl(const std::optional<double>& d) { return d ? *d : 0.0; }
inline std::optional<double> durationFromIdl(double d) { return d > 0.0 ? std::optional<double>(d) : std::nullopt; }

struct FaultEvent {
  enum class Type { kInjected, kCleared };
  Type type = Type::kInjected;
  double t_s = 0.0;    // bench time the service applied the change
  FaultSpec spec;      // the (normalized) fault
  std::string origin;  // "scenario" or "live"
  std::string reason;  // kCleared: "duration elapsed", "cleared by command"
  // BenchEvent.kind: "fault_injected" / "fault_cleared".
  const char* benchKind() const { return type == Type::kInjected ? "fault_injected" : "fault_cleared"; }
  // BenchEvent.text: "id=f1 kind=sensor.bias target=z origin=scenario start=1 duration=2 params=offset:0.1"
  // (+ " reason=duration_elapsed" when cleared). Parsed back by fromBenchEvent.
  std::string benchText() const;
  // nullopt if bench_kind is not a fault event; FaultError if the text is malformed.
  static std::optional<FaultEvent> fromBenchEvent(const std::string& bench_kind, const std::string& text, double t_s);
};

struct ScheduledFault {
  FaultSpec spec;  // normalized
  std::string origin;
  double end_s = std::numeric_limits<double>::infinity();
  std::string end_reason;
  bool injected_reported = false;
  bool cleared_reported = false;
  // Bench times are sums of tick periods: a start or end within kTimeEps of a tick counts as at
  // that tick (start_s: 0.4 applies at tick 50 of 8 ms however 50 * 0.008 rounds).
  static constexpr double kTimeEps = 1e-9;
  bool activeAt(double t) const { return spec.start_s <= t + kTimeEps && t + kTimeEps < end_s; }
};

// Result of handing a live command to a schedule.
struct CommandResult {
  enum class Status { kAccepted, kNotMine, kRejected };
  Status status = Status::kNotMine;
  std::string message;  // kRejected: why (for a warning bench event)
};

class FaultSchedule {
 public:
  using Filter = std::function<bool(const FaultSpec& normalized)>;
  // Normalizes every fault (FaultError on a bad one, or on duplicate ids) and keeps those `accepts`
  // returns true for (all when null).
  explicit FaultSchedule(const std::vector<FaultSpec>& faults = {}, Filter accepts = nullptr);

  bool accepts(const FaultSpec& normalized) const { return !accepts_ || accepts_(normalized); }
  // Live injection at bench time t_now (normalizes; FaultError if invalid or the id is in use).
  // Returns false (and ignores the fault) when it is not this schedule's.
  bool inject(FaultSpec spec, double t_now);
  // Ends the fault `id` (empty: every fault) at t_now; returns how many faults it ended. Faults
  // that had not started yet are removed without events.
  int clear(const std::string& id, double t_now);
  // inject or clear; never throws (an invalid command comes back as kRejected).
  CommandResult handle(const FaultCommand& cmd, double t_now);

  // Injected/cleared events with change time <= t not reported yet, ordered by (time, id); each
  // stamped t. A fault that starts and ends within one tick yields both at t.
  std::vector<FaultEvent> advance(double t);

  // Faults active at t, in start order (ties: insertion order).
  std::vector<const ScheduledFault*> activeAt(double t) const;
  std::vector<const ScheduledFault*> activeAt(double t, const std::string& kind, const std::string& target) const;
  const std::vector<ScheduledFault>& faults() const { return faults_; }
  bool contains(const std::string& id) const;

 private:
  void add(FaultSpec normalized, std::string origin);
  std::vector<ScheduledFault> faults_;
  Filter accepts_;
};

// Filters for the appliers.
FaultSchedule::Filter ownedBy(FaultOwner owner);
FaultSchedule::Filter ofClass(FaultClass c);
FaultSchedule::Filter commOnTopic(const std::string& topic);

// Parses a scenario's `faults:` list: a sequence of maps with keys
//   kind, target (required); id (default "f<1-based index>"); start_s (default 0);
//   duration_s (optional, > 0); params (optional map name -> number).
// A null/absent node is an empty list. Every error is a scv::common::ConfigError naming the file,
// the key ("faults[2].params.rate") and its line, and lists the valid kinds/targets/parameters.
std::vector<FaultSpec> parseFaults(const YAML::Node& faults, const std::string& file,
                                   const std::string& key = "faults");
// Loads a scenario file and parses its `faults:` key (other keys are not looked at).
std::vector<FaultSpec> loadScenarioFaults(const std::string& path);

}  // namespace scv::faults
