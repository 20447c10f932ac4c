#pragma once
// The fault model: what a fault is (FaultSpec), the registry of every fault kind with its valid
// targets and parameters, and the validation that turns a user-written spec into a canonical one.
// Plain library: no DDS. Services own one applier per concern (see the other headers), the run
// supervisor owns the process faults and the FaultLedger.
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace scv::faults {

// A fault as written in a scenario's `faults:` list or sent by `scvbench inject`.
struct FaultSpec {
  std::string id;                    // unique within a run ("f1", "live-...")
  std::string kind;                  // canonical "<class>.<name>", e.g. "sensor.bias"
  std::string target;                // e.g. "z", "command", "fin", "plant", "mpc"
  double start_s = 0.0;              // bench time the fault begins
  std::optional<double> duration_s;  // absent: until cleared (or the end of the run)
  std::map<std::string, double> params;
};

enum class FaultClass { kSensor, kComm, kActuator, kPlant, kProcess, kCompute };
const char* toString(FaultClass c);  // "sensor", "comm", "actuator", "plant", "process", "compute"

// Which part of the bench applies a fault (the one that must hold it in its schedule).
enum class FaultOwner { kPlant, kSensorEmulator, kMpc, kActuatorGateway, kSupervisor };
const char* toString(
    FaultOwner o);  // service names: "plant", "sensor-emulator", "mpc", "actuator-gateway", "supervisor"

// What noticed a fault (see detection.hpp); listed per kind so the ledger can attribute a
// detection to the faults that can cause it.
enum class DetectionSignal {
  kSampleRejected,    // mpc: NaN / out of bounds / invalid flag / frozen channel
  kSampleLate,        // mpc: sample older than allowed on arrival
  kSampleStale,       // mpc: no good sample for longer than the hold time
  kSequenceGap,       // a reader saw missing sequence numbers
  kDuplicate,         // a reader saw a sequence number twice
  kReordered,         // a reader saw a sequence number lower than one already seen
  kDeadlineMissed,    // DDS DEADLINE missed on a topic
  kLivelinessLost,    // DDS LIVELINESS lost for a service
  kCommandTimeout,    // gateway watchdog: no fresh command for two periods
  kCanTxError,        // gateway: CAN transmit failed
  kActuatorTracking,  // gateway: applied deflection does not follow the command
  kModelResidual,     // mpc: measured state departs from the model's one-step prediction
  kSensorResidual,    // mpc: the residual isolated a step of one channel's readings (subject: the channel)
  kComputeOverrun,    // mpc: control computation exceeded its period budget
};
const char* toString(DetectionSignal s);  // "sample_rejected", ...
std::optional<DetectionSignal> detectionSignalFromString(const std::string& s);

struct ParamSpec {
  std::string name;
  std::string unit;                     // "s", "rad", "-", "channel unit" (m, m/s, rad, rad/s by channel)
  std::optional<double> default_value;  // nullopt: optional, absence has a documented meaning
  double min = 0.0;                     // inclusive range
  double max = 0.0;
  std::vector<double> allowed;  // if not empty: the only accepted values
  std::string description;
};

struct KindSpec {
  std::string name;  // canonical "<class>.<short>"
  FaultClass fault_class;
  std::vector<std::string> targets;
  std::vector<ParamSpec> params;
  std::string description;  // one line: the effect
  std::string detection;    // one line: how the bench notices it
  std::vector<DetectionSignal> detected_by;
  std::optional<double> default_duration_s;  // used when a spec gives none (e.g. a force pulse)
  std::string shortName() const;             // "bias" for "sensor.bias"
};

// Every fault kind, in documentation order.
const std::vector<KindSpec>& faultKinds();
const KindSpec* findKind(const std::string& canonical_name);
std::vector<std::string> kindNames();  // canonical names

// Target names by class.
const std::vector<std::string>& sensorChannels();    // z, w, theta, q (channel order)
const std::vector<std::string>& commTopics();        // truth, sensor, command, actuator
const std::vector<std::string>& actuatorChannels();  // fin, cavitator (channel order)
const std::vector<std::string>& serviceNames();      // plant, sensor-emulator, mpc, actuator-gateway
int sensorChannelIndex(const std::string& name);     // -1 if not a channel
int actuatorChannelIndex(const std::string& name);   // -1 if not fin/cavitator
// The service that writes a topic (it applies the topic's communication faults).
FaultOwner topicWriter(const std::string& topic);

// Invalid fault: `field` is "kind", "target", "params.<name>", "start_s", "duration_s" or "id";
// what() names the bad value and lists the valid ones.
class FaultError : public std::invalid_argument {
 public:
  FaultError(std::string field, const std::string& message) : std::invalid_argument(message), field(std::move(field)) {}
  std::string field;
};

// Resolves `kind` (a canonical name, or a short one such as "stuck" when the target makes it
// unambiguous), checks target, parameter names and values, start and duration, fills parameter
// and duration defaults. Throws FaultError. The result is what every applier works with.
FaultSpec normalizeFault(FaultSpec spec);

FaultClass classOf(const FaultSpec& normalized);
FaultOwner ownerOf(const FaultSpec& normalized);
// The parameter value (the spec is normalized, so defaulted parameters are present); nullopt for
// an optional parameter that was not given.
std::optional<double> param(const FaultSpec& normalized, const std::string& name);

// "sensor.bias on z [id f1] from 1.5 s for 2 s (offset=0.1)" for logs and bench events.
std::string describe(const FaultSpec& spec);

// Lists "a, b, c" (for error messages).
std::string joinNames(const std::vector<std::string>& names);

}  // namespace scv::faults
