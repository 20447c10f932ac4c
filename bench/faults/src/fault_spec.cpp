#include "scv/faults/fault_spec.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace scv::faults {
namespace {

using DS = DetectionSignal;

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::vector<KindSpec> buildKinds() {
  const auto& ch = sensorChannels();
  const auto& topics = commTopics();
  const auto& act = actuatorChannels();
  const std::vector<std::string> plant{"plant"};
  const auto& services = serviceNames();
  const std::string cu = "channel unit";  // m, m/s, rad, rad/s for z, w, theta, q
  std::vector<KindSpec> k;
  // --- sensor, per channel ---
  k.push_back({"sensor.bias",
               FaultClass::kSensor,
               ch,
               {{"offset", cu, 0.1, -100.0, 100.0, {}, "added to the reading"}},
               "adds a constant offset to the channel's reading",
               "mpc structured residual, at the onset and at the end of an offset over the channel's residual "
               "threshold; mpc sample validator once the biased value leaves the configured bounds",
               {DS::kSensorResidual, DS::kSampleRejected},
               std::nullopt});
  k.push_back({"sensor.drift",
               FaultClass::kSensor,
               ch,
               {{"rate", cu + "/s", 0.05, -100.0, 100.0, {}, "offset grows by rate * (t - start)"}},
               "adds an offset growing linearly from 0 at the fault's start",
               "mpc sample validator, once the drifted value leaves the configured bounds",
               {DS::kSampleRejected},
               std::nullopt});
  k.push_back({"sensor.noise_scale",
               FaultClass::kSensor,
               ch,
               {{"factor", "-", 10.0, 0.0, 1000.0, {}, "multiplies the emulator's noise standard deviation"}},
               "scales the sensor emulator's measurement noise",
               "mpc sample validator, only for samples that leave the configured bounds",
               {DS::kSampleRejected},
               std::nullopt});
  k.push_back(
      {"sensor.stuck",
       FaultClass::kSensor,
       ch,
       {{"value", cu, std::nullopt, -1e6, 1e6, {}, "the stuck-at value; absent: the last reading before the fault"}},
       "the channel keeps reporting one value (stuck-at)",
       "mpc sample validator's frozen-channel check (when enabled) or bounds",
       {DS::kSampleRejected, DS::kSampleStale},
       std::nullopt});
  k.push_back({"sensor.dropout",
               FaultClass::kSensor,
               ch,
               {{"probability", "-", 1.0, 0.0, 1.0, {}, "per sample"}},
               "samples of the channel are marked invalid (value NaN, valid false)",
               "mpc sample validator (invalid flag); stale after the hold time",
               {DS::kSampleRejected, DS::kSampleStale},
               std::nullopt});
  k.push_back({"sensor.spikes",
               FaultClass::kSensor,
               ch,
               {{"probability", "-", 0.05, 0.0, 1.0, {}, "per sample"},
                {"amplitude", cu, 1.0, 0.0, 1e6, {}, "added with a random sign"}},
               "adds +/- amplitude to randomly chosen samples",
               "mpc sample validator, for spikes that leave the configured bounds",
               {DS::kSampleRejected},
               std::nullopt});
  k.push_back({"sensor.nan",
               FaultClass::kSensor,
               ch,
               {{"probability", "-", 1.0, 0.0, 1.0, {}, "per sample"}},
               "the reading becomes NaN while still flagged valid",
               "mpc sample validator (NaN check); stale after the hold time",
               {DS::kSampleRejected, DS::kSampleStale},
               std::nullopt});
  k.push_back({"sensor.latency",
               FaultClass::kSensor,
               ch,
               {{"delay_s", "s", 0.024, 0.0, 2.0, {}, "extra age of the reported value"}},
               "the channel reports the reading of delay_s earlier (time stamps unchanged, as a slow "
               "sensor would)",
               "mpc model residual only (a late value carries a current time stamp)",
               {DS::kModelResidual},
               std::nullopt});
  // --- communication, per topic (applied by the topic's writer) ---
  k.push_back({"comm.drop",
               FaultClass::kComm,
               topics,
               {{"probability", "-", 0.5, 0.0, 1.0, {}, "per sample"}},
               "samples of the topic are lost",
               "reader's sequence-gap check; DDS deadline; gateway watchdog for the command topic",
               {DS::kSequenceGap, DS::kDeadlineMissed, DS::kCommandTimeout, DS::kSampleStale},
               std::nullopt});
  k.push_back({"comm.delay",
               FaultClass::kComm,
               topics,
               {{"delay_s", "s", 0.016, 0.0, 2.0, {}, "added latency, bench time"}},
               "samples of the topic are delivered delay_s later (order kept)",
               "sample age check at the reader (mpc), gateway watchdog (command age), DDS deadline at onset",
               {DS::kSampleLate, DS::kCommandTimeout, DS::kDeadlineMissed, DS::kSampleStale},
               std::nullopt});
  k.push_back({"comm.duplicate",
               FaultClass::kComm,
               topics,
               {{"probability", "-", 0.5, 0.0, 1.0, {}, "per sample"}},
               "samples of the topic are delivered twice",
               "reader's sequence check (duplicate)",
               {DS::kDuplicate},
               std::nullopt});
  k.push_back({"comm.reorder",
               FaultClass::kComm,
               topics,
               {{"probability", "-", 0.2, 0.0, 1.0, {}, "per sample: held back and delivered after the next one"}},
               "samples of the topic are swapped with their successor",
               "reader's sequence check (out of order)",
               {DS::kReordered, DS::kSequenceGap},
               std::nullopt});
  // --- actuator ---
  k.push_back({"actuator.stuck",
               FaultClass::kActuator,
               act,
               {{"angle_rad",
                 "rad",
                 std::nullopt,
                 -1.0,
                 1.0,
                 {},
                 "the stuck angle; absent: the position at the fault's start"}},
               "the fin or cavitator is jammed at an angle",
               "gateway actuator tracking monitor (applied does not follow commanded)",
               {DS::kActuatorTracking},
               std::nullopt});
  k.push_back(
      {"actuator.rate_limit",
       FaultClass::kActuator,
       act,
       {{"rate_rad_s", "rad/s", 0.5, 1e-3, 100.0, {}, "reduced rate limit (the smaller of this and the nominal)"}},
       "the actuator slews at most rate_rad_s",
       "gateway actuator tracking monitor",
       {DS::kActuatorTracking},
       std::nullopt});
  k.push_back(
      {"actuator.travel",
       FaultClass::kActuator,
       act,
       {{"max_rad", "rad", 0.15, 0.0, 1.0, {}, "reduced travel: |deflection| <= max_rad (within the nominal travel)"}},
       "the actuator's travel is reduced",
       "gateway actuator tracking monitor (when the command exceeds the travel)",
       {DS::kActuatorTracking},
       std::nullopt});
  k.push_back({"actuator.can_tx_failure",
               FaultClass::kActuator,
               {"can"},
               {{"probability", "-", 1.0, 0.0, 1.0, {}, "per CAN frame"}},
               "the gateway's CAN transmissions fail",
               "gateway CAN transmit error, once per run of failed frames (the actuator keeps its last "
               "command); actuator tracking when the commands move meanwhile",
               {DS::kCanTxError, DS::kActuatorTracking},
               std::nullopt});
  // --- plant ---
  k.push_back({"plant.radius_step",
               FaultClass::kPlant,
               plant,
               {{"factor", "-", 0.8, 0.1, 3.0, {}, "cavity radius factor (1 = nominal Rc)"}},
               "the cavity radius steps to factor * Rc",
               "mpc model residual, while the transom touches the changed cavity where the nominal one "
               "has no contact (a smaller cavity during a manoeuvre; at rest, or a larger cavity, nothing changes)",
               {DS::kModelResidual},
               std::nullopt});
  k.push_back({"plant.radius_ramp",
               FaultClass::kPlant,
               plant,
               {{"factor", "-", 0.8, 0.1, 3.0, {}, "cavity radius factor reached at the end of the ramp"},
                {"ramp_s", "s", 1.0, 0.0, 1000.0, {}, "ramp duration (0: step)"}},
               "the cavity radius ramps linearly from Rc to factor * Rc, then holds",
               "mpc model residual, as for plant.radius_step once the ramp has gone far enough",
               {DS::kModelResidual},
               std::nullopt});
  k.push_back({"plant.speed",
               FaultClass::kPlant,
               plant,
               {{"speed_m_s", "m/s", 60.0, 1.0, 300.0, {}, "forward speed V (tau = L / V changes with it)"},
                {"ramp_s", "s", 0.0, 0.0, 1000.0, {}, "ramp duration from the nominal speed (0: step)"}},
               "the forward speed changes, and with it the cavity delay tau = L/V",
               "mpc model residual, for a large change only (measured at rest: 75 -> 60 m/s detected after "
               "0.072 s, 75 -> 70 m/s not)",
               {DS::kModelResidual},
               std::nullopt});
  k.push_back({"plant.force_pulse",
               FaultClass::kPlant,
               plant,
               {{"force_n", "N", 200.0, -1e5, 1e5, {}, "external normal force at the centre of mass, positive down"},
                {"moment_nm",
                 "N m",
                 0.0,
                 -1e5,
                 1e5,
                 {},
                 "external pitch moment about the nose, positive nose-up (scv_model ExternalLoad)"}},
               "an external force/moment acts for the fault's duration (default 0.05 s)",
               "mpc model residual (the default 200 N gives 1.9x the w threshold, 3 steps after its start)",
               {DS::kModelResidual},
               0.05});
  // --- process (applied by the run supervisor) ---
  k.push_back({"process.kill",
               FaultClass::kProcess,
               services,
               {{"signal", "-", 9.0, 9.0, 15.0, {9.0, 15.0}, "9 SIGKILL, 15 SIGTERM"}},
               "the service is killed; when the fault is cleared (duration or `scvbench clear`) it is restarted",
               "DDS liveliness lost; deadlines of its topics; gateway watchdog when the mpc (or upstream) stops",
               {DS::kLivelinessLost, DS::kDeadlineMissed, DS::kCommandTimeout, DS::kSampleStale},
               std::nullopt});
  k.push_back({"process.pause",
               FaultClass::kProcess,
               services,
               {},
               "the service is stopped (SIGSTOP) and resumed (SIGCONT) when the fault is cleared",
               "DDS liveliness lost; deadlines of its topics; gateway watchdog when the mpc (or upstream) stops",
               {DS::kLivelinessLost, DS::kDeadlineMissed, DS::kCommandTimeout, DS::kSampleStale},
               std::nullopt});
  // --- compute ---
  k.push_back({"compute.mpc_delay",
               FaultClass::kCompute,
               {"mpc"},
               {{"delay_s", "s", 0.005, 0.0, 1.0, {}, "added to every control computation"}},
               "the mpc's control computation takes delay_s longer",
               "mpc period overrun; DDS deadline on the command topic; gateway watchdog when large",
               {DS::kComputeOverrun, DS::kDeadlineMissed, DS::kCommandTimeout},
               std::nullopt});
  return k;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

}  // namespace

const char* toString(FaultClass c) {
  switch (c) {
    case FaultClass::kSensor:
      return "sensor";
    case FaultClass::kComm:
      return "comm";
    case FaultClass::kActuator:
      return "actuator";
    case FaultClass::kPlant:
      return "plant";
    case FaultClass::kProcess:
      return "process";
    case FaultClass::kCompute:
      return "compute";
  }
  return "?";
}

const char* toString(FaultOwner o) {
  switch (o) {
    case FaultOwner::kPlant:
      return "plant";
    case FaultOwner::kSensorEmulator:
      return "sensor-emulator";
    case FaultOwner::kMpc:
      return "mpc";
    case FaultOwner::kActuatorGateway:
      return "actuator-gateway";
    case FaultOwner::kSupervisor:
      return "supervisor";
  }
  return "?";
}

namespace {
constexpr std::pair<DetectionSignal, const char*> kSignalNames[] = {
    {DS::kSampleRejected, "sample_rejected"},
    {DS::kSampleLate, "sample_late"},
    {DS::kSampleStale, "sample_stale"},
    {DS::kSequenceGap, "sequence_gap"},
    {DS::kDuplicate, "duplicate"},
    {DS::kReordered, "reordered"},
    {DS::kDeadlineMissed, "deadline_missed"},
    {DS::kLivelinessLost, "liveliness_lost"},
    {DS::kCommandTimeout, "command_timeout"},
    {DS::kCanTxError, "can_tx_error"},
    {DS::kActuatorTracking, "actuator_tracking"},
    {DS::kModelResidual, "model_residual"},
    {DS::kSensorResidual, "sensor_residual"},
    {DS::kComputeOverrun, "compute_overrun"},
};
}  // namespace

const char* toString(DetectionSignal s) {
  for (const auto& [sig, name] : kSignalNames)
    if (sig == s) return name;
  return "?";
}

std::optional<DetectionSignal> detectionSignalFromString(const std::string& s) {
  for (const auto& [sig, name] : kSignalNames)
    if (s == name) return sig;
  return std::nullopt;
}

std::string KindSpec::shortName() const { return name.substr(name.find('.') + 1); }

const std::vector<KindSpec>& faultKinds() {
  static const std::vector<KindSpec> kinds = buildKinds();
  return kinds;
}

const KindSpec* findKind(const std::string& canonical_name) {
  for (const auto& k : faultKinds())
    if (k.name == canonical_name) return &k;
  return nullptr;
}

std::vector<std::string> kindNames() {
  std::vector<std::string> n;
  for (const auto& k : faultKinds()) n.push_back(k.name);
  return n;
}

const std::vector<std::string>& sensorChannels() {
  static const std::vector<std::string> v{"z", "w", "theta", "q"};
  return v;
}
const std::vector<std::string>& commTopics() {
  static const std::vector<std::string> v{"truth", "sensor", "command", "actuator"};
  return v;
}
const std::vector<std::string>& actuatorChannels() {
  static const std::vector<std::string> v{"fin", "cavitator"};
  return v;
}
const std::vector<std::string>& serviceNames() {
  static const std::vector<std::string> v{"plant", "sensor-emulator", "mpc", "actuator-gateway"};
  return v;
}

int sensorChannelIndex(const std::string& name) {
  const auto& v = sensorChannels();
  auto it = std::find(v.begin(), v.end(), name);
  return it == v.end() ? -1 : static_cast<int>(it - v.begin());
}
int actuatorChannelIndex(const std::string& name) {
  const auto& v = actuatorChannels();
  auto it = std::find(v.begin(), v.end(), name);
  return it == v.end() ? -1 : static_cast<int>(it - v.begin());
}

FaultOwner topicWriter(const std::string& topic) {
  if (topic == "truth") return FaultOwner::kPlant;
  if (topic == "sensor") return FaultOwner::kSensorEmulator;
  if (topic == "command") return FaultOwner::kMpc;
  if (topic == "actuator") return FaultOwner::kActuatorGateway;
  throw FaultError("target", "unknown topic '" + topic + "'; valid topics: " + joinNames(commTopics()));
}

std::string joinNames(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
  return s;
}

FaultSpec normalizeFault(FaultSpec spec) {
  // kind: canonical, or a short name resolved by the target.
  const KindSpec* kind = findKind(spec.kind);
  if (!kind) {
    std::vector<const KindSpec*> by_short;
    for (const auto& k : faultKinds())
      if (k.shortName() == spec.kind) by_short.push_back(&k);
    if (by_short.size() == 1) {
      kind = by_short[0];
    } else if (by_short.size() > 1) {
      std::vector<const KindSpec*> fitting;
      std::vector<std::string> names;
      for (const auto* k : by_short) {
        names.push_back(k->name);
        if (contains(k->targets, spec.target)) fitting.push_back(k);
      }
      if (fitting.empty()) {
        std::string valid;
        for (const auto* k : by_short) valid += (valid.empty() ? "" : "; ") + k->name + ": " + joinNames(k->targets);
        throw FaultError("target", "invalid target '" + spec.target + "' for fault kind '" + spec.kind +
                                       "'; valid targets: " + valid);
      }
      if (fitting.size() > 1)
        throw FaultError("kind", "fault kind '" + spec.kind + "' is ambiguous for target '" + spec.target +
                                     "'; use one of: " + joinNames(names));
      kind = fitting[0];
    } else {
      throw FaultError("kind", "unknown fault kind '" + spec.kind + "'; valid kinds: " + joinNames(kindNames()));
    }
  }
  spec.kind = kind->name;
  if (!contains(kind->targets, spec.target))
    throw FaultError("target", "invalid target '" + spec.target + "' for fault kind " + kind->name +
                                   "; valid targets: " + joinNames(kind->targets));
  std::vector<std::string> valid_params;
  for (const auto& p : kind->params) valid_params.push_back(p.name);
  for (const auto& [name, value] : spec.params) {
    // the name by copy: clang 14 cannot capture a structured binding in a lambda
    auto it = std::find_if(kind->params.begin(), kind->params.end(),
                           [&, key = name](const ParamSpec& p) { return p.name == key; });
    if (it == kind->params.end())
      throw FaultError("params." + name, "unknown parameter '" + name + "' for fault kind " + kind->name +
                                             (valid_params.empty() ? "; it takes no parameters"
                                                                   : "; valid parameters: " + joinNames(valid_params)));
    if (!std::isfinite(value) || value < it->min || value > it->max)
      throw FaultError("params." + name, "parameter " + name + " of " + kind->name + " is " + fmt(value) +
                                             ", outside [" + fmt(it->min) + ", " + fmt(it->max) + "] " + it->unit);
    if (!it->allowed.empty() && std::find(it->allowed.begin(), it->allowed.end(), value) == it->allowed.end()) {
      std::string allowed;
      for (double a : it->allowed) allowed += (allowed.empty() ? "" : ", ") + fmt(a);
      throw FaultError("params." + name, "parameter " + name + " of " + kind->name + " is " + fmt(value) +
                                             "; allowed values: " + allowed);
    }
  }
  for (const auto& p : kind->params)
    if (p.default_value && !spec.params.count(p.name)) spec.params[p.name] = *p.default_value;
  if (!std::isfinite(spec.start_s) || spec.start_s < 0.0)
    throw FaultError("start_s", "start_s must be a finite bench time >= 0, got " + fmt(spec.start_s));
  if (spec.duration_s && (!std::isfinite(*spec.duration_s) || *spec.duration_s <= 0.0))
    throw FaultError("duration_s", "duration_s must be > 0 (omit it for a fault that lasts until cleared), got " +
                                       fmt(*spec.duration_s));
  if (!spec.duration_s && kind->default_duration_s) spec.duration_s = kind->default_duration_s;
  if (spec.id.empty()) throw FaultError("id", "a fault needs a non-empty id");
  for (char c : spec.id)
    if (c == ' ' || c == '\t' || c == '\n' || c == '=' || c == ',')
      throw FaultError("id", "fault id '" + spec.id + "' must not contain spaces, '=' or ','");
  return spec;
}

FaultClass classOf(const FaultSpec& s) {
  const KindSpec* k = findKind(s.kind);
  if (!k) throw FaultError("kind", "unknown fault kind '" + s.kind + "'; valid kinds: " + joinNames(kindNames()));
  return k->fault_class;
}

FaultOwner ownerOf(const FaultSpec& s) {
  switch (classOf(s)) {
    case FaultClass::kSensor:
      return FaultOwner::kSensorEmulator;
    case FaultClass::kComm:
      return topicWriter(s.target);
    case FaultClass::kActuator:
      return FaultOwner::kActuatorGateway;
    case FaultClass::kPlant:
      return FaultOwner::kPlant;
    case FaultClass::kProcess:
      return FaultOwner::kSupervisor;
    case FaultClass::kCompute:
      return FaultOwner::kMpc;
  }
  return FaultOwner::kSupervisor;
}

std::optional<double> param(const FaultSpec& s, const std::string& name) {
  auto it = s.params.find(name);
  if (it == s.params.end()) return std::nullopt;
  return it->second;
}

std::string describe(const FaultSpec& s) {
  std::ostringstream os;
  os << s.kind << " on " << s.target << " [id " << s.id << "] from " << fmt(s.start_s) << " s";
  if (s.duration_s) os << " for " << fmt(*s.duration_s) << " s";
  if (!s.params.empty()) {
    os << " (";
    bool first = true;
    for (const auto& [k, v] : s.params) {
      os << (first ? "" : ", ") << k << "=" << fmt(v);
      first = false;
    }
    os << ")";
  }
  return os.str();
}

}  // namespace scv::faults
