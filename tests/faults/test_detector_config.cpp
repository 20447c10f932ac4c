#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include "scv/faults/detector_config.hpp"

using namespace scv::faults;
using scv::common::ConfigError;
using scv::common::ConfigReader;

TEST(DetectorConfig, DefaultsWhenAbsentAndValuesWhenGiven) {
  const YAML::Node n = YAML::Load(R"(
validation:
  bounds: {z: [-5, 5], theta: [-0.3, 0.3]}
  hold_max_s: 0.024
  frozen_samples: 10
failsafe: {mode: trim, trim_rad: [0.1, -0.03]}
)");
  ConfigReader root(n, "b.yaml");
  ConfigReader v = root.child("validation");
  const auto vc = readSampleValidatorConfig(v);
  EXPECT_EQ(vc.min[0], -5.0);
  EXPECT_EQ(vc.max[2], 0.3);
  EXPECT_EQ(vc.min[1], SampleValidatorConfig{}.min[1]);  // w not given: default
  EXPECT_EQ(vc.hold_max_s, 0.024);
  EXPECT_EQ(vc.max_age_s, 0.0);
  EXPECT_EQ(vc.frozen_samples, 10);
  ConfigReader f = root.child("failsafe");
  const auto wc = readCommandWatchdogConfig(f, 0.008, {0.099326, -0.032135});
  EXPECT_EQ(wc.mode, FailSafeMode::kTrim);
  EXPECT_EQ(wc.trim_rad, (std::array<double, 2>{0.1, -0.03}));
  EXPECT_EQ(wc.timeout_periods, 2.0);
  EXPECT_EQ(wc.period_s, 0.008);
  ConfigReader t = root.child("tracking");
  EXPECT_EQ(readActuatorTrackingConfig(t).persist_s, 0.05);
  EXPECT_NO_THROW(root.rejectUnknown());
}

TEST(DetectorConfig, BadValuesNameTheKeyAndLine) {
  auto err = [](const std::string& yaml, auto&& read) {
    try {
      ConfigReader root(YAML::Load(yaml), "b.yaml");
      ConfigReader s = root.child("s");
      read(s);
      root.rejectUnknown();
    } catch (const ConfigError& e) {
      return e;
    }
    ADD_FAILURE() << yaml;
    return ConfigError("", "", 0, "");
  };
  auto validation = [](ConfigReader& r) { readSampleValidatorConfig(r); };
  auto failsafe = [](ConfigReader& r) { readCommandWatchdogConfig(r, 0.008, {0.0, 0.0}); };
  auto e = err("s:\n  bounds:\n    theta: [1, -1]\n", validation);
  EXPECT_EQ(e.key, "s.bounds.theta");
  EXPECT_EQ(e.line, 3);
  e = err("s:\n  bounds: {depth: [0, 1]}\n", validation);  // unknown channel
  EXPECT_EQ(e.key, "s.bounds.depth");
  e = err("s: {hold_max_s: -1}\n", validation);
  EXPECT_EQ(e.key, "s.hold_max_s");
  e = err("s: {mode: halt}\n", failsafe);
  EXPECT_EQ(e.key, "s.mode");
  EXPECT_NE(e.reason.find("hold"), std::string::npos);
  EXPECT_NE(e.reason.find("trim"), std::string::npos);
  e = err("s: {trim_rad: [0.1]}\n", failsafe);
  EXPECT_EQ(e.key, "s.trim_rad");
}

TEST(DetectorConfig, ResidualThresholdsAndPersistence) {
  ConfigReader root(YAML::Load("residual: {threshold: {w: 0.5, q: 2}, persist_samples: 4}\n"), "b.yaml");
  ConfigReader r = root.child("residual");
  const ResidualMonitorConfig c = readResidualMonitorConfig(r);
  EXPECT_EQ(c.threshold[1], 0.5);
  EXPECT_EQ(c.threshold[3], 2.0);
  EXPECT_EQ(c.threshold[0], ResidualMonitorConfig{}.threshold[0]);  // z not given: default
  EXPECT_EQ(c.persist_samples, 4);
  EXPECT_NO_THROW(root.rejectUnknown());
  auto key = [](const std::string& yaml) {
    try {
      ConfigReader root(YAML::Load(yaml), "b.yaml");
      ConfigReader r = root.child("residual");
      readResidualMonitorConfig(r);
      root.rejectUnknown();
    } catch (const ConfigError& e) {
      return e.key + ":" + std::to_string(e.line);
    }
    return std::string("accepted");
  };
  EXPECT_EQ(key("residual:\n  threshold: {w: 0}\n"), "residual.threshold.w:2");
  EXPECT_EQ(key("residual: {persist_samples: 0}\n"), "residual.persist_samples:1");
  EXPECT_EQ(key("residual:\n  threshold: {depth: 1}\n"), "residual.threshold.depth:2");
}
