#include "scv/faults/detector_config.hpp"

#include <cstdio>

namespace scv::faults {
namespace {
std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}
}  // namespace

SampleValidatorConfig readSampleValidatorConfig(scv::common::ConfigReader& r) {
  SampleValidatorConfig c;
  scv::common::ConfigReader b = r.child("bounds");
  for (int ch = 0; ch < 4; ++ch) {
    const std::string& name = sensorChannels()[ch];
    const auto v = b.numbers(name, std::vector<double>{c.min[ch], c.max[ch]}, 2);
    if (!(v[0] < v[1]))
      b.fail(name, "bounds must be [low, high] with low < high, got [" + fmt(v[0]) + ", " + fmt(v[1]) + "]");
    c.min[ch] = v[0];
    c.max[ch] = v[1];
  }
  c.hold_max_s = r.nonNegative("hold_max_s", c.hold_max_s);
  c.max_age_s = r.nonNegative("max_age_s", c.max_age_s);
  c.frozen_samples = r.integer("frozen_samples", c.frozen_samples);
  if (c.frozen_samples < 0) r.fail("frozen_samples", "must be >= 0 (0: no frozen-channel check)");
  return c;
}

CommandWatchdogConfig readCommandWatchdogConfig(scv::common::ConfigReader& r, double period_s,
                                                const std::array<double, 2>& default_trim) {
  CommandWatchdogConfig c;
  c.period_s = period_s;
  c.mode =
      r.choice("mode", std::string("hold"), {"hold", "trim"}) == "hold" ? FailSafeMode::kHold : FailSafeMode::kTrim;
  c.timeout_periods = r.positive("timeout_periods", c.timeout_periods);
  const auto trim = r.numbers("trim_rad", std::vector<double>{default_trim[0], default_trim[1]}, 2);
  c.trim_rad = {trim[0], trim[1]};
  return c;
}

ActuatorTrackingConfig readActuatorTrackingConfig(scv::common::ConfigReader& r) {
  ActuatorTrackingConfig c;
  c.tolerance_rad = r.positive("tolerance_rad", c.tolerance_rad);
  c.persist_s = r.nonNegative("persist_s", c.persist_s);
  return c;
}

ResidualMonitorConfig readResidualMonitorConfig(scv::common::ConfigReader& r) {
  ResidualMonitorConfig c;
  scv::common::ConfigReader th = r.child("threshold");
  for (int ch = 0; ch < 4; ++ch) c.threshold[ch] = th.positive(sensorChannels()[ch], c.threshold[ch]);
  c.persist_samples = r.integer("persist_samples", c.persist_samples);
  if (c.persist_samples < 1) r.fail("persist_samples", "must be >= 1");
  return c;
}

}  // namespace scv::faults
