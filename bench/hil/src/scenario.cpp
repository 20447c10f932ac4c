#include "scv/hil/scenario.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "scv/common/config.hpp"
#include "scv/control/baseline.hpp"
#include "scv/control/controller.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/control/lmpc.hpp"
#include "scv/control/nmpc.hpp"
#include "scv/hil/bench_settings.hpp"
#include "scv/model/params.hpp"

namespace scv::hil {

using scv::common::ConfigError;
using scv::common::ConfigReader;
using scv::common::Json;

namespace {

// mpc: sections read by the controllers (baseline: mpc.baseline; lmi-fcv, lmi-ordinary, sfc: mpc.lmi;
// lmpc: mpc.lmpc; nmpc: mpc.nmpc, and mpc.lmi for its fallback law).
constexpr const char* kMpcSections[] = {"baseline", "lmi", "lmpc", "nmpc"};

ReferenceSpec readReference(ConfigReader r) {
  ReferenceSpec s;
  s.type = r.choice("type", std::string("step"), {"step", "sine", "constant"});
  s.offset_m = r.number("offset_m", 0.0);
  s.start_s = r.nonNegative("start_s", 0.0);
  if (s.type == "constant") {
    s.amplitude_m = 0.0;
    for (const char* k : {"amplitude_m", "frequency_hz"})
      if (r.has(k)) r.fail(k, "not used by a constant reference (use offset_m)");
  } else {
    s.amplitude_m = r.number("amplitude_m", 1.0);
  }
  if (s.type == "sine") {
    s.frequency_hz = r.positive("frequency_hz", 1.0);
  } else if (s.type == "step" && r.has("frequency_hz")) {
    r.fail("frequency_hz", "only a sine reference has a frequency");
  }
  return s;
}

SensorConfig readSensors(ConfigReader r) {
  SensorConfig c;
  for (int i = 0; i < 4; ++i) {
    ConfigReader ch = r.child(kSensorChannelNames[i]);
    SensorChannelConfig& s = c.channel[i];
    s.enabled = ch.boolean("enabled", true);
    s.noise_std = ch.nonNegative("noise_std", 0.0);
    s.bias = ch.number("bias", 0.0);
    s.quantum = ch.nonNegative("quantum", 0.0);
    s.dropout_probability = ch.nonNegative("dropout_probability", 0.0);
    if (s.dropout_probability > 1.0) ch.fail("dropout_probability", "must be in [0, 1]");
  }
  return c;
}

ActuatorConfig readActuator(ConfigReader r) {
  ActuatorConfig c;
  for (int i = 0; i < 2; ++i) {
    ConfigReader ch = r.child(kActuatorChannelNames[i]);
    ActuatorChannelConfig& a = c.channel[i];
    const ActuatorChannelConfig def;
    a.travel_limit = ch.boolean("travel_limit", def.travel_limit);
    a.travel_min_rad = ch.number("travel_min_rad", def.travel_min_rad);
    a.travel_max_rad = ch.number("travel_max_rad", def.travel_max_rad);
    if (!(a.travel_min_rad < a.travel_max_rad)) ch.fail("travel_max_rad", "must be > travel_min_rad");
    a.rate_limit = ch.boolean("rate_limit", def.rate_limit);
    a.rate_max_rad_s = ch.positive("rate_max_rad_s", def.rate_max_rad_s);
    a.time_constant_s = ch.nonNegative("time_constant_s", def.time_constant_s);
    a.stuck = ch.boolean("stuck", false);
  }
  return c;
}

// A raw section that another library validates: only its shape is checked here.
YAML::Node rawSection(ConfigReader& r, const std::string& key, YAML::NodeType::value expected, const char* what) {
  YAML::Node n = r.node()[key];
  r.skip(key);
  if (!n.IsDefined() || n.IsNull())
    return expected == YAML::NodeType::Sequence ? YAML::Node(YAML::NodeType::Sequence)
                                                : YAML::Node(YAML::NodeType::Map);
  if (n.Type() != expected) r.fail(key, std::string("must be ") + what);
  // The node itself, not YAML::Clone (which drops the source marks): the libraries that validate
  // it later name the line of the scenario file. `root` is this load's own document.
  return n;
}

std::string fmt(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

// Deep merge of overrides into base (maps recursively, everything else replaced).
void mergeInto(YAML::Node base, const YAML::Node& overrides) {
  for (auto it = overrides.begin(); it != overrides.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    // a handle, not a reference: `it->` returns a temporary proxy, so a reference into it would
    // dangle once this statement ends (AddressSanitizer: stack-use-after-scope)
    const YAML::Node over = it->second;
    if (over.IsMap() && base[key] && base[key].IsMap()) {
      mergeInto(base[key], over);
    } else {
      base[key] = over;  // shares the node, so that its source line is kept for messages
    }
  }
}

YAML::Node vehicleParamsToYaml(const scv::model::VehicleParams& p) {
  YAML::Node y(YAML::NodeType::Map);
  YAML::Node v(YAML::NodeType::Map);
  v["g"] = fmt(p.g);
  v["m"] = fmt(p.m);
  v["n"] = fmt(p.n);
  v["Rn"] = fmt(p.Rn);
  v["R"] = fmt(p.R);
  v["L"] = fmt(p.L);
  v["V"] = fmt(p.V);
  v["sigma"] = fmt(p.sigma);
  v["Cx0"] = fmt(p.Cx0);
  v["rho"] = fmt(p.rho);
  y["vehicle"] = v;
  YAML::Node c(YAML::NodeType::Map);
  c["model"] = p.cavity_model == scv::model::CavityModel::kFixed ? "fixed" : "logvinovich";
  c["Rc"] = fmt(p.Rc_fixed);
  c["Rc_dot"] = fmt(p.Rc_dot_fixed);
  c["radius_factor"] = fmt(p.radius_factor);
  c["rate_factor"] = fmt(p.rate_factor);
  y["cavity"] = c;
  YAML::Node m(YAML::NodeType::Map);
  m["variant"] = scv::model::toString(p.variant);
  // The plant model travels with the resolved scenario: the services re-load it from there, so a
  // frozen-parameter run (paper Fig. 5) must not silently become a nonlinear one through DDS.
  m["plant"] = scv::model::toString(p.plant);
  if (p.plant == scv::model::PlantModel::kFrozenLpv) {
    m["frozen_pi1"] = fmt(p.frozen_pi1);
    m["frozen_pi3"] = fmt(p.frozen_pi3);
  }
  y["model"] = m;
  YAML::Node poly(YAML::NodeType::Map);
  YAML::Node pi1(YAML::NodeType::Sequence), pi3(YAML::NodeType::Sequence);
  pi1.push_back(fmt(p.pi1_min));
  pi1.push_back(fmt(p.pi1_max));
  pi3.push_back(fmt(p.pi3_min));
  pi3.push_back(fmt(p.pi3_max));
  pi1.SetStyle(YAML::EmitterStyle::Flow);
  pi3.SetStyle(YAML::EmitterStyle::Flow);
  poly["pi1"] = pi1;
  poly["pi3"] = pi3;
  y["polytope"] = poly;
  YAML::Node integ(YAML::NodeType::Map);
  integ["dt"] = fmt(p.dt);
  y["integrator"] = integ;
  return y;
}

// Resolves the vehicle section: overrides validated on their own first (so that a typo is reported
// against the scenario file, key "vehicle.<...>" and line), then merged over the base file.
// `section` is the scenario's own node (YAML::Clone drops source lines).
scv::model::VehicleParams resolveVehicle(Scenario& s, const YAML::Node& section, const std::string& vehicle_file) {
  try {
    (void)scv::model::vehicleParamsFromYaml(section, s.file);
  } catch (const ConfigError& e) {
    throw ConfigError(e.file, e.key.empty() ? "vehicle" : "vehicle." + e.key, e.line, e.reason);
  }
  YAML::Node merged(YAML::NodeType::Map);
  std::string source = "<built-in vehicle defaults>";
  if (!vehicle_file.empty() && std::filesystem::exists(vehicle_file)) {
    merged = scv::common::loadYamlFile(vehicle_file);
    if (merged.IsNull()) merged = YAML::Node(YAML::NodeType::Map);
    source = vehicle_file;
    s.vehicle_file = vehicle_file;
  }
  if (!merged.IsMap())
    throw ConfigError(vehicle_file, "", scv::common::lineOf(merged), "a vehicle config must be a map");
  if (section.IsDefined() && section.IsMap()) mergeInto(merged, section);
  // Cross-key errors can only show up here (base and overrides combined).
  return scv::model::vehicleParamsFromYaml(merged, source + " + " + s.file + " vehicle:");
}

YAML::Node resolvedOf(const Scenario& s) {
  YAML::Node y(YAML::NodeType::Map);
  y["name"] = s.name;
  y["file"] = s.file;
  y["description"] = s.description;
  y["duration_s"] = fmt(s.duration_s);
  y["mode"] = s.mode;
  y["seed"] = std::to_string(s.seed);
  y["control_period_s"] = fmt(s.control_period_s);
  y["sensor_decimation"] = std::to_string(s.sensor_decimation);
  YAML::Node init(YAML::NodeType::Map);
  for (int i = 0; i < 4; ++i) init[kSensorChannelNames[i]] = fmt(s.initial_state[i]);
  y["initial_state"] = init;
  YAML::Node ref(YAML::NodeType::Map);
  ref["type"] = s.reference.type;
  ref["offset_m"] = fmt(s.reference.offset_m);
  ref["start_s"] = fmt(s.reference.start_s);
  if (s.reference.type != "constant") ref["amplitude_m"] = fmt(s.reference.amplitude_m);
  if (s.reference.type == "sine") ref["frequency_hz"] = fmt(s.reference.frequency_hz);
  y["reference"] = ref;
  YAML::Node sens(YAML::NodeType::Map);
  for (int i = 0; i < 4; ++i) {
    const auto& c = s.sensors.channel[i];
    YAML::Node ch(YAML::NodeType::Map);
    ch["enabled"] = c.enabled ? "true" : "false";
    ch["noise_std"] = fmt(c.noise_std);
    ch["bias"] = fmt(c.bias);
    ch["quantum"] = fmt(c.quantum);
    ch["dropout_probability"] = fmt(c.dropout_probability);
    sens[kSensorChannelNames[i]] = ch;
  }
  y["sensors"] = sens;
  YAML::Node act(YAML::NodeType::Map);
  for (int i = 0; i < 2; ++i) {
    const auto& c = s.actuator.channel[i];
    YAML::Node ch(YAML::NodeType::Map);
    ch["travel_limit"] = c.travel_limit ? "true" : "false";
    ch["travel_min_rad"] = fmt(c.travel_min_rad);
    ch["travel_max_rad"] = fmt(c.travel_max_rad);
    ch["rate_limit"] = c.rate_limit ? "true" : "false";
    ch["rate_max_rad_s"] = fmt(c.rate_max_rad_s);
    ch["time_constant_s"] = fmt(c.time_constant_s);
    ch["stuck"] = c.stuck ? "true" : "false";
    act[kActuatorChannelNames[i]] = ch;
  }
  y["actuator"] = act;
  y["vehicle"] = vehicleParamsToYaml(s.vehicle_params);
  y["vehicle_file"] = s.vehicle_file;
  y["mpc"] = YAML::Clone(s.mpc);
  y["can"] = YAML::Clone(s.can);
  y["faults"] = YAML::Clone(s.faults);
  y["bench"] = YAML::Clone(s.bench);
  return y;
}

}  // namespace

long Scenario::ticks() const { return std::lround(duration_s / tickPeriod()); }

std::string Scenario::controllerName() const { return mpc["controller"].as<std::string>(); }

std::string defaultVehicleFile() { return std::string(SCV_CONFIG_DIR) + "/vehicle.yaml"; }

namespace {
// What a run records grows with its ticks: about 0.85 KiB per bench tick over DDS (the topic CSVs,
// heartbeats, acks; 104.6 KB for step.yaml's 125 ticks), 0.4 KiB in process. A duration whose
// recording would pass bench.max_recording_mb is bad input, refused before anything runs or is
// written; --set bench.max_recording_mb=N raises it.
void checkRecordingSize(ConfigReader& r, const Scenario& s, double limit_mb) {
  constexpr double kBytesPerTick = 1024.0;
  const double ticks = s.duration_s / s.tickPeriod();
  const double mb = ticks * kBytesPerTick / (1024.0 * 1024.0);
  if (mb > limit_mb) {
    std::ostringstream why;
    why << s.duration_s << " s is " << std::llround(ticks) << " bench ticks, about " << std::llround(mb)
        << " MiB of recordings at ~1 KiB per tick, more than bench.max_recording_mb = " << limit_mb
        << " (--set bench.max_recording_mb=N raises it)";
    r.fail("duration_s", why.str());
  }
}
}  // namespace

Scenario loadScenario(const std::string& path, const std::vector<std::string>& set_overrides,
                      const std::string& vehicle_file_arg) {
  YAML::Node root = scv::common::loadYamlFile(path);
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError(path, "", scv::common::lineOf(root), "a scenario must be a YAML map");
  for (const std::string& o : set_overrides) scv::common::applyOverride(root, o);

  ConfigReader r(root, path);
  Scenario s;
  s.file = path;
  s.name = r.string("name", std::filesystem::path(path).stem().string());
  if (s.name.empty()) r.fail("name", "must not be empty");
  s.description = r.string("description", std::string());
  s.duration_s = r.positive("duration_s", 1.0);
  s.mode = r.choice("mode", std::string("lockstep"), {"lockstep", "realtime"});
  const int seed = r.integer("seed", 1);
  if (seed < 0) r.fail("seed", "must be >= 0");
  s.seed = static_cast<uint64_t>(seed);
  s.control_period_s = r.positive("control_period_s", 0.008);
  s.sensor_decimation = r.integer("sensor_decimation", 1);
  if (s.sensor_decimation < 1) r.fail("sensor_decimation", "must be >= 1");
  if (s.ticks() < 1) r.fail("duration_s", "shorter than one bench tick");
  ConfigReader init = r.child("initial_state");
  for (int i = 0; i < 4; ++i) s.initial_state[i] = init.number(kSensorChannelNames[i], 0.0);
  s.reference = readReference(r.child("reference"));
  s.sensors = readSensors(r.child("sensors"));
  s.actuator = readActuator(r.child("actuator"));

  s.vehicle = rawSection(r, "vehicle", YAML::NodeType::Map, "a map of config/vehicle.yaml overrides");
  s.can = rawSection(r, "can", YAML::NodeType::Map, "a map");
  s.faults = rawSection(r, "faults", YAML::NodeType::Sequence, "a list of faults");
  s.bench = rawSection(r, "bench", YAML::NodeType::Map, "a map");
  {
    // The bench: section whole (the services and the supervisor read it again for their parts),
    // for what must be refused before anything runs: a recording beyond max_recording_mb, and a
    // start outside the sample validator's sanity bounds, which would make the mpc reject every
    // sample: a run of nothing but invalid_input steps that still "completes".
    const BenchSettings bench = readBenchSettings(s);
    checkRecordingSize(r, s, bench.max_recording_mb);
    const scv::faults::SampleValidatorConfig& v = bench.validation;
    for (int i = 0; i < 4; ++i)
      if (!(s.initial_state[i] >= v.min[i] && s.initial_state[i] <= v.max[i]))
        init.fail(kSensorChannelNames[i], "must be within the sample validator's bounds [" + fmt(v.min[i]) + ", " +
                                              fmt(v.max[i]) + "] (bench.validation.bounds." + kSensorChannelNames[i] +
                                              ")");
  }

  // mpc: controller and horizon are checked here; the controller's own keys by the factory.
  {
    YAML::Node mpc = r.node()["mpc"];
    ConfigReader m = r.child("mpc");
    const std::string controller = m.choice("controller", std::string("baseline"), scv::control::controllerNames());
    const int horizon = m.integer("horizon", 3);
    if (horizon < 1) m.fail("horizon", "must be >= 1");
    if (controller == "lmi-fcv") {
      // lmi-fcv's online problem (its predictions over the horizon) takes memory and time that grow
      // about 3.3x per step of N (one construction measured: N = 8 91 MB / 1.2 s, 10 993 MB / 17 s,
      // 12 more than 7.6 GB): a horizon past mpc.lmi.max_horizon is refused before anything is built.
      int max_horizon = scv::control::LmiControllerConfig{}.max_horizon;
      if (const YAML::Node lmi = mpc["lmi"]; lmi && lmi.IsMap() && lmi["max_horizon"]) {
        ConfigReader l(lmi, path, "mpc.lmi");
        max_horizon = l.integer("max_horizon");
        if (max_horizon < 1) l.fail("max_horizon", "must be >= 1");
      }
      if (horizon > max_horizon)
        m.fail("horizon", "N = " + std::to_string(horizon) +
                              " is more than mpc.lmi.max_horizon = " + std::to_string(max_horizon) +
                              " (lmi-fcv's online problem grows about 3.3x in memory and time per step of N: "
                              "N = 10 takes ~1 GB and 17 s to build; --set mpc.lmi.max_horizon=N raises the limit)");
    }
    if (m.has("baseline") || controller == "baseline") (void)scv::control::parseBaselineConfig(mpc, path);
    if (m.has("lmpc") || controller == "lmpc") (void)scv::control::parseLmpcConfig(mpc, path);
    if (m.has("nmpc") || controller == "nmpc") (void)scv::control::parseNmpcConfig(mpc, path);
    // mpc.lmi: the LMI controllers' own section, and nmpc's fallback law; refused here with its line
    // rather than when the mpc service builds the controller
    if (controller == "lmi-fcv" || controller == "lmi-ordinary" || controller == "sfc" || controller == "nmpc")
      (void)scv::control::parseLmiControllerConfig(mpc, path);
    YAML::Node out = (mpc.IsDefined() && !mpc.IsNull()) ? YAML::Clone(mpc) : YAML::Node(YAML::NodeType::Map);
    // The controllers' own sections are validated by the factory; any other key is a typo (e.g.
    // `contoller:` would otherwise silently run the default controller). A new controller section
    // is added to kMpcSections.
    if (mpc.IsDefined() && mpc.IsMap())
      for (auto it = mpc.begin(); it != mpc.end(); ++it) {
        const std::string key = it->first.as<std::string>();
        if (std::find(std::begin(kMpcSections), std::end(kMpcSections), key) != std::end(kMpcSections)) m.skip(key);
      }
    out["controller"] = controller;
    out["horizon"] = std::to_string(horizon);
    s.mpc = out;
  }
  r.rejectUnknown();

  const std::string vehicle_file = vehicle_file_arg.empty() ? defaultVehicleFile() : vehicle_file_arg;
  if (!vehicle_file_arg.empty() && !std::filesystem::exists(vehicle_file_arg))
    throw ConfigError(vehicle_file_arg, "", 0, "vehicle config not found");
  s.vehicle_params = resolveVehicle(s, r.node()["vehicle"], vehicle_file);
  // The discrete model needs d = tau / T whole, the plant a whole number of integrator steps per tick.
  const double d = s.vehicle_params.tau() / s.control_period_s;
  if (std::abs(d - std::round(d)) > 1e-9 || std::round(d) < 1)
    r.fail("control_period_s", "the delay tau = L/V = " + fmt(s.vehicle_params.tau()) +
                                   " s must be a whole number (>= 1) of control periods");
  const double sub = s.tickPeriod() / s.vehicle_params.dt;
  if (std::abs(sub - std::round(sub)) > 1e-9 || std::round(sub) < 1)
    r.fail(r.has("sensor_decimation") ? "sensor_decimation" : "control_period_s",
           "the bench tick control_period_s / sensor_decimation = " + fmt(s.tickPeriod()) +
               " s must be a whole number of vehicle integrator steps (dt = " + fmt(s.vehicle_params.dt) + " s)");
  s.resolved = resolvedOf(s);
  return s;
}

Json yamlToJson(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return Json();
  if (n.IsSequence()) {
    Json a = Json::array();
    for (const auto& e : n) a.push(yamlToJson(e));
    return a;
  }
  if (n.IsMap()) {
    Json o = Json::object();
    for (auto it = n.begin(); it != n.end(); ++it) o.set(it->first.as<std::string>(), yamlToJson(it->second));
    return o;
  }
  const std::string& text = n.Scalar();
  if (n.Tag() != "!") {  // quoted scalars stay strings
    if (text == "true") return Json(true);
    if (text == "false") return Json(false);
    double v = 0.0;
    auto res = std::from_chars(text.data(), text.data() + text.size(), v);
    if (res.ec == std::errc() && res.ptr == text.data() + text.size() && !text.empty()) return Json(v);
  }
  return Json(text);
}

}  // namespace scv::hil
