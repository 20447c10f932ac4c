#pragma once
// Scenario files (config/scenarios/*.yaml): one strict YAML file per run, every key documented in
// docs/hil.md. Unknown or ill-typed keys, and bad values, throw scv::common::ConfigError naming the
// file, the dotted key and the line (the CLI exits 2).
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <string>
#include <vector>

#include "scv/common/json.hpp"
#include "scv/hil/actuator_model.hpp"
#include "scv/hil/reference.hpp"
#include "scv/hil/sensor_emulator.hpp"
#include "scv/hil/types.hpp"
#include "scv/model/params.hpp"

namespace scv::hil {

struct Scenario {
  std::string name;                 // `name:`, default: the file's stem
  std::string file;                 // path it was loaded from
  std::string description;          // free text
  double duration_s = 1.0;          // simulated time; the run has round(duration / tick) ticks
  std::string mode = "lockstep";    // "lockstep" | "realtime"
  uint64_t seed = 1;                // sensor noise (and any other randomness) seed
  double control_period_s = 0.008;  // T
  // Bench ticks per control step: the bench (plant, sensor, actuator) runs at
  // control_period_s / sensor_decimation and the controller every sensor_decimation-th tick.
  int sensor_decimation = 1;
  Vec4 initial_state = Vec4::Zero();  // plant state at t = 0 (the delayed history is held at it)
  ReferenceSpec reference;
  SensorConfig sensors;
  ActuatorConfig actuator;
  // vehicle: overrides of config/vehicle.yaml with the same layout (sections vehicle, cavity, model,
  // polytope, integrator), deep-merged over it and validated by scv_model's loader.
  YAML::Node vehicle;
  std::string vehicle_file;                  // the base file (config/vehicle.yaml; none: built-in defaults)
  scv::model::VehicleParams vehicle_params;  // the resolved parameters (base file + overrides)
  YAML::Node mpc;       // mpc.controller and mpc.horizon validated; the rest goes to makeController
  YAML::Node can;       // raw; validated by the CAN library
  YAML::Node faults;    // raw list; validated by the faults library
  YAML::Node bench;     // raw; execution settings of the DDS bench (domain, timeouts), validated there
  YAML::Node resolved;  // the fully resolved configuration (defaults filled in), for summary.json

  double tickPeriod() const { return control_period_s / sensor_decimation; }
  long ticks() const;                  // number of bench ticks in the run
  std::string controllerName() const;  // mpc.controller
};

// Loads and validates path after applying every "a.b=value" of set_overrides (in order).
// vehicle_file: the base vehicle config; empty = SCV_CONFIG_DIR/vehicle.yaml (built-in defaults
// if that does not exist). Also checks that the delay L/V is a whole number of control periods and
// that the integrator step divides the bench tick.
Scenario loadScenario(const std::string& path, const std::vector<std::string>& set_overrides = {},
                      const std::string& vehicle_file = "");

// The default base vehicle config: SCV_CONFIG_DIR/vehicle.yaml.
std::string defaultVehicleFile();

// YAML -> JSON for summary.json: maps keep their order, scalars that parse as numbers or booleans
// become numbers / booleans, the rest strings.
scv::common::Json yamlToJson(const YAML::Node& n);

}  // namespace scv::hil
