#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "scv/common/config.hpp"
#include "scv/faults/fault_schedule.hpp"
#include "scv/hil/scenario.hpp"

using scv::common::ConfigError;
using scv::hil::loadScenario;
using scv::hil::Scenario;

namespace {

std::string scenarioPath(const std::string& name) { return std::string(SCV_CONFIG_DIR) + "/scenarios/" + name; }

// Writes text to a fresh file in the test's temp dir and returns its path.
std::string writeTemp(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / ("scv_hil_scenario_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

// Expects loadScenario to fail with exactly this key and line, naming the file in what().
void expectError(const std::string& text, const std::string& key, int line, std::vector<std::string> sets = {}) {
  const std::string path = writeTemp("bad.yaml", text);
  try {
    loadScenario(path, sets);
    FAIL() << "no error for key " << key;
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key, key) << e.what();
    EXPECT_EQ(e.line, line) << e.what();
    EXPECT_EQ(e.file, path) << e.what();
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(Scenario, StepFileLoads) {
  const Scenario s = loadScenario(scenarioPath("step.yaml"));
  EXPECT_EQ(s.name, "step");
  EXPECT_EQ(s.duration_s, 1.0);
  EXPECT_EQ(s.mode, "lockstep");
  EXPECT_EQ(s.control_period_s, 0.008);
  EXPECT_EQ(s.sensor_decimation, 1);
  EXPECT_EQ(s.ticks(), 125);
  EXPECT_EQ(s.reference.type, "step");
  EXPECT_EQ(s.reference.amplitude_m, 1.0);
  EXPECT_EQ(s.controllerName(), "baseline");
  EXPECT_EQ(s.mpc["horizon"].as<int>(), 3);
  EXPECT_FALSE(s.actuator.channel[0].travel_limit);
  EXPECT_EQ(s.sensors.channel[0].noise_std, 0.0);
}

TEST(Scenario, SineFilesHaveThePaperFrequencies) {
  const Scenario a = loadScenario(scenarioPath("sine-6pi.yaml"));
  EXPECT_EQ(a.reference.type, "sine");
  EXPECT_EQ(a.reference.frequency_hz, 3.0);  // sin(6 pi t) = sin(2 pi 3 t)
  EXPECT_EQ(a.reference.amplitude_m, 1.0);
  const Scenario b = loadScenario(scenarioPath("sine-2pi.yaml"));
  EXPECT_EQ(b.reference.frequency_hz, 1.0);
}

// The constrained scenarios (issue #16): the actuator model's default limits and an 8 ms servo lag
// on both channels, and their .variants files name existing keys (each variant loads).
TEST(Scenario, HilFilesLoadWithTheRealisticServo) {
  for (const char* name : {"hil-step", "hil-sine-2pi"}) {
    const Scenario s = loadScenario(scenarioPath(std::string(name) + ".yaml"));
    EXPECT_EQ(s.name, name);
    for (const auto& c : s.actuator.channel) {
      EXPECT_TRUE(c.travel_limit);
      EXPECT_TRUE(c.rate_limit);
      EXPECT_EQ(c.travel_min_rad, -0.5);
      EXPECT_EQ(c.travel_max_rad, 0.5);
      EXPECT_EQ(c.rate_max_rad_s, 10.0);
      EXPECT_EQ(c.time_constant_s, 0.008);
    }
    std::ifstream variants(scenarioPath(std::string(name) + ".variants"));
    ASSERT_TRUE(variants) << name;
    int n = 0;
    for (std::string line; std::getline(variants, line);) {
      if (line.empty() || line[0] == '#') continue;
      const auto colon = line.find(':');
      ASSERT_NE(colon, std::string::npos) << line;
      std::vector<std::string> sets;
      std::istringstream words(line.substr(colon + 1));
      for (std::string w; words >> w;)
        if (w != "--set") sets.push_back(w);
      EXPECT_NO_THROW(loadScenario(scenarioPath(std::string(name) + ".yaml"), sets)) << line;
      ++n;
    }
    EXPECT_EQ(n, 3) << name;  // nominal and the +/-20 % cavity
  }
  EXPECT_EQ(loadScenario(scenarioPath("hil-step.yaml")).duration_s, 1.5);
  EXPECT_EQ(loadScenario(scenarioPath("hil-sine-2pi.yaml")).reference.type, "sine");
}

TEST(Scenario, DefaultsApplyToAnEmptyFileAndAreResolved) {
  const Scenario s = loadScenario(writeTemp("my-run.yaml", "# nothing\n"));
  EXPECT_EQ(s.name, "my-run");  // the file's stem
  EXPECT_EQ(s.duration_s, 1.0);
  EXPECT_EQ(s.seed, 1u);
  EXPECT_EQ(s.reference.type, "step");
  EXPECT_EQ(s.controllerName(), "baseline");
  EXPECT_EQ(s.resolved["control_period_s"].as<double>(), 0.008);
  EXPECT_EQ(s.resolved["sensors"]["q"]["noise_std"].as<double>(), 0.0);
  EXPECT_EQ(s.resolved["actuator"]["fin"]["rate_max_rad_s"].as<double>(), 10.0);
  EXPECT_EQ(s.resolved["mpc"]["horizon"].as<int>(), 3);
  EXPECT_TRUE(s.faults.IsSequence());
  const std::string json = scv::hil::yamlToJson(s.resolved).dump(0);
  EXPECT_NE(json.find("\"duration_s\":1,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"enabled\":true"), std::string::npos) << json;
}

TEST(Scenario, OverridesAreAppliedBeforeValidation) {
  const Scenario s = loadScenario(scenarioPath("step.yaml"),
                                  {"duration_s=0.5", "sensors.z.noise_std=0.001", "reference.amplitude_m=2"});
  EXPECT_EQ(s.duration_s, 0.5);
  EXPECT_EQ(s.sensors.channel[0].noise_std, 0.001);
  EXPECT_EQ(s.reference.amplitude_m, 2.0);
  EXPECT_EQ(s.resolved["duration_s"].as<double>(), 0.5);
  // an override of an unknown key is rejected like a typo in the file (no line: it came from --set)
  expectError("duration_s: 1\n", "sensors.zz", 0, {"sensors.zz.noise_std=1"});
}

TEST(Scenario, ControllerSectionsArePassedThrough) {
  const Scenario s = loadScenario(writeTemp("m.yaml", "mpc:\n  controller: baseline\n  lmi: {anything: 1}\n"));
  EXPECT_EQ(s.mpc["lmi"]["anything"].as<int>(), 1);  // validated by the LMI controllers, not here
}

TEST(Scenario, DecimationSetsTheTick) {
  const Scenario s =
      loadScenario(writeTemp("d.yaml", "control_period_s: 0.008\nsensor_decimation: 4\nduration_s: 0.1\n"));
  EXPECT_DOUBLE_EQ(s.tickPeriod(), 0.002);
  EXPECT_EQ(s.ticks(), 50);
}

TEST(Scenario, UnknownKeysAreReportedWithFileKeyAndLine) {
  expectError("duration_s: 1.0\nduraton_s: 2\n", "duraton_s", 2);
  expectError("reference:\n  type: step\n  amplitud_m: 1\n", "reference.amplitud_m", 3);
  expectError("sensors:\n  z: {noise_std: 0.1}\n  depth: {noise_std: 0.1}\n", "sensors.depth", 3);
  expectError("actuator:\n  fin:\n    rate_limt: true\n", "actuator.fin.rate_limt", 3);
  expectError("mpc:\n  controller: baseline\n  baseline:\n    q_weight: [1, 1, 1, 1]\n", "mpc.baseline.q_weight", 4);
  expectError("mpc:\n  contoller: lmi-fcv\n", "mpc.contoller", 2);  // not silently the default controller
}

TEST(Scenario, IllTypedValuesAreReported) {
  expectError("name: x\nduration_s: long\n", "duration_s", 2);
  expectError("seed: 1.5\n", "seed", 1);
  expectError("sensors:\n  z:\n    enabled: maybe\n", "sensors.z.enabled", 3);
  expectError("reference: 1.0\n", "reference", 1);
  expectError("faults: {a: 1}\n", "faults", 1);
  expectError("vehicle: [1, 2]\n", "vehicle", 1);
  expectError("mpc:\n  baseline:\n    q_weights: [1, 2]\n", "mpc.baseline.q_weights", 3);
}

TEST(Scenario, BadValuesAreReported) {
  expectError("duration_s: -1\n", "duration_s", 1);
  expectError("duration_s: 0.1\nduration_s: 0.2\n", "duration_s", 2);  // duplicate key
  // a start the sample validator rejects, against its default bounds or the scenario's own
  expectError("initial_state:\n  z: 1e308\n", "initial_state.z", 2);
  expectError("initial_state:\n  theta: 2\n", "initial_state.theta", 2);
  expectError("initial_state:\n  z: 5\nbench:\n  validation: {bounds: {z: [-1, 1]}}\n", "initial_state.z", 2);
  expectError("vehicle:\n  integrator: {dt: 1e-12}\n", "vehicle.integrator.dt", 2);
  expectError("mode: fast\n", "mode", 1);
  expectError("\ncontrol_period_s: 0\n", "control_period_s", 2);
  expectError("sensor_decimation: 0\n", "sensor_decimation", 1);
  expectError("reference:\n  type: ramp\n", "reference.type", 2);
  expectError("reference:\n  type: step\n  frequency_hz: 3\n", "reference.frequency_hz", 3);
  expectError("reference:\n  type: sine\n  frequency_hz: -3\n", "reference.frequency_hz", 3);
  expectError("sensors:\n  w: {noise_std: -0.1}\n", "sensors.w.noise_std", 2);
  expectError("sensors:\n  w: {dropout_probability: 1.5}\n", "sensors.w.dropout_probability", 2);
  expectError("actuator:\n  cavitator: {travel_min_rad: 0.2, travel_max_rad: 0.1}\n",
              "actuator.cavitator.travel_max_rad", 2);
  expectError("mpc:\n  controller: pid\n", "mpc.controller", 2);
  expectError("mpc:\n  horizon: 0\n", "mpc.horizon", 2);
  expectError("mpc:\n  baseline: {r_weights: [1, 0]}\n", "mpc.baseline.r_weights", 2);
}

TEST(Scenario, MissingFileAndSyntaxErrorsAreConfigErrors) {
  EXPECT_THROW(loadScenario("/nonexistent/scenario.yaml"), ConfigError);
  const std::string path = writeTemp("syntax.yaml", "a: [1, 2\nb: 3\n");
  try {
    loadScenario(path);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file, path);
    EXPECT_GT(e.line, 0);
  }
  expectError("- 1\n- 2\n", "", 1);
}

TEST(Scenario, VehicleOverridesAreMergedOverTheVehicleConfig) {
  const Scenario s = loadScenario(writeTemp("v.yaml", "vehicle:\n  cavity: {radius_factor: 1.2}\n"));
  EXPECT_EQ(s.vehicle_params.radius_factor, 1.2);
  EXPECT_EQ(s.vehicle_params.V, 75.0);  // from config/vehicle.yaml / defaults
  EXPECT_EQ(s.resolved["vehicle"]["cavity"]["radius_factor"].as<double>(), 1.2);
  EXPECT_EQ(s.resolved["vehicle"]["vehicle"]["L"].as<double>(), 1.8);
}

TEST(Scenario, VehicleErrorsNameTheScenarioKeyAndLine) {
  expectError("name: v\nvehicle:\n  vehicle:\n    VV: 60\n", "vehicle.vehicle.VV", 4);
  expectError("vehicle:\n  cavity: {radius_factor: -1}\n", "vehicle.cavity.radius_factor", 2);
}

TEST(Scenario, DelayMustBeAWholeNumberOfControlPeriods) {
  // tau = L/V = 1.8/75 = 0.024 s: T = 0.008 (d = 3) is fine, T = 0.005 is not.
  expectError("control_period_s: 0.005\n", "control_period_s", 1);
  // 1.8 / 60 = 0.03 s is not a multiple of 8 ms either
  expectError("vehicle:\n  vehicle: {V: 60}\n", "control_period_s", 0);
}

TEST(Scenario, TheResolvedConfigurationLoadsBackToItself) {
  const Scenario a =
      loadScenario(scenarioPath("sine-6pi.yaml"), {"sensors.z.noise_std=0.003", "vehicle.cavity.radius_factor=0.8"});
  YAML::Node copy = YAML::Clone(a.resolved);
  copy.remove("file");  // provenance, not scenario keys
  copy.remove("vehicle_file");
  const std::string path = writeTemp("resolved.yaml", YAML::Dump(copy));
  const Scenario b = loadScenario(path);
  YAML::Node rb = YAML::Clone(b.resolved);
  rb.remove("file");
  rb.remove("vehicle_file");
  EXPECT_EQ(scv::hil::yamlToJson(copy).dump(0),
            scv::hil::yamlToJson(rb).dump(0));  // same content (emitter styles may differ)
  EXPECT_EQ(b.sensors.channel[0].noise_std, 0.003);
  EXPECT_EQ(b.vehicle_params.radius_factor, 0.8);
}

// The sections other libraries validate later (faults:, bench:) keep their source lines, so a bad
// fault or bench key in a scenario is reported at its line in the file (it used to be line 1: the
// sections were YAML::Clone'd, which drops the marks).
TEST(Scenario, PassedThroughSectionsKeepTheirLinesForLaterErrors) {
  const std::string path = writeTemp("lines.yaml",
                                     "name: lines\n"
                                     "bench:\n"
                                     "  validation: {hold_max_s: 0.04}\n"
                                     "faults:\n"
                                     "  - {kind: sensor.bias, target: z, params: {offset: 0.1}}\n"
                                     "  - {kind: sensor.bogus, target: z}\n");
  const Scenario s = loadScenario(path);
  EXPECT_EQ(scv::common::lineOf(s.bench["validation"]), 3);
  try {
    (void)scv::faults::parseFaults(s.faults, s.file);
    FAIL() << "sensor.bogus accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key, "faults[1].kind") << e.what();
    EXPECT_EQ(e.line, 6) << e.what();
  }
}

// A duration whose recordings would pass bench.max_recording_mb (default 1024 MiB, ~1 KiB per
// bench tick) is bad input at load time, naming duration_s and its line; the limit can be raised.
TEST(Scenario, DurationBeyondTheRecordingLimitIsRefused) {
  expectError("name: long\nduration_s: 1e9\n", "duration_s", 2);
  expectError("name: long\nduration_s: 2147483647\n", "duration_s", 2);
  // 1024 MiB at 1 KiB per 8 ms tick: 1048576 ticks = 8388.6 s
  EXPECT_NO_THROW(loadScenario(writeTemp("ok.yaml", "name: ok\nduration_s: 8000\n")));
  expectError("name: long\nduration_s: 9000\n", "duration_s", 2);
  EXPECT_NO_THROW(
      loadScenario(writeTemp("raised.yaml", "name: r\nduration_s: 9000\nbench: {max_recording_mb: 2048}\n")));
  expectError("name: r\nduration_s: 1\nbench:\n  max_recording_mb: -1\n", "bench.max_recording_mb", 4);
}

// lmi-fcv's horizon past mpc.lmi.max_horizon (default 10) is refused at load, naming mpc.horizon
// and its line, before the online problem (~3.3x memory per step of N) is built; the limit can be
// raised, and the other controllers, which do not use N that way, are not limited.
TEST(Scenario, LmiFcvHorizonBeyondItsLimitIsRefused) {
  expectError("name: h\nmpc:\n  controller: lmi-fcv\n  horizon: 1000\n", "mpc.horizon", 4);
  expectError("name: h\nmpc:\n  controller: lmi-fcv\n  horizon: 11\n", "mpc.horizon", 4);
  EXPECT_NO_THROW(loadScenario(writeTemp("h10.yaml", "name: h\nmpc: {controller: lmi-fcv, horizon: 10}\n")));
  EXPECT_NO_THROW(loadScenario(
      writeTemp("h12.yaml", "name: h\nmpc: {controller: lmi-fcv, horizon: 12, lmi: {max_horizon: 12}}\n")));
  EXPECT_NO_THROW(loadScenario(writeTemp("base.yaml", "name: h\nmpc: {controller: baseline, horizon: 1000}\n")));
  expectError("name: h\nmpc:\n  controller: lmi-fcv\n  lmi:\n    max_horizon: 0\n", "mpc.lmi.max_horizon", 5);
  // the LMI controllers' section is validated at load, with its line (not when the mpc builds the law)
  expectError("name: h\nmpc:\n  controller: lmi-fcv\n  lmi:\n    q_weigths: [1, 1, 1, 1]\n", "mpc.lmi.q_weigths", 5);
  expectError("name: h\nmpc:\n  controller: sfc\n  lmi: 3\n", "mpc.lmi", 4);
}
