#pragma once
// Reading the detectors' settings from a config section (wherever the services keep it, e.g. the
// scenario's `bench:` section), with scv_common's strict reader: unknown keys, bad values and
// inverted bounds are ConfigErrors naming file, key and line. The functions read keys of `r`;
// the caller calls r.rejectUnknown() when its whole section is read.
#include <array>

#include "scv/common/config.hpp"
#include "scv/faults/detectors.hpp"

namespace scv::faults {

// validation: {bounds: {z: [lo, hi], w: [lo, hi], theta: [lo, hi], q: [lo, hi]},
//              hold_max_s: 0.04, max_age_s: 0, frozen_samples: 0}   (defaults: SampleValidatorConfig)
SampleValidatorConfig readSampleValidatorConfig(scv::common::ConfigReader& r);

// failsafe: {mode: hold | trim, timeout_periods: 2, trim_rad: [delta_f, delta_c]}
// period_s: the control period (not configurable here: it is the scenario's control_period_s);
// default_trim: the model's trim u*.
CommandWatchdogConfig readCommandWatchdogConfig(scv::common::ConfigReader& r, double period_s,
                                                const std::array<double, 2>& default_trim);

// tracking: {tolerance_rad: 0.01, persist_s: 0.05}
ActuatorTrackingConfig readActuatorTrackingConfig(scv::common::ConfigReader& r);

// residual: {threshold: {z: 0.002, w: 0.04, theta: 0.002, q: 0.1}, persist_samples: 3}
// (defaults: ResidualMonitorConfig; thresholds > 0, persist_samples >= 1)
ResidualMonitorConfig readResidualMonitorConfig(scv::common::ConfigReader& r);

}  // namespace scv::faults
