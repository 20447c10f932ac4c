#pragma once
// The sensor emulator's part of a bench tick, shared by the sensor-emulator service and
// InProcessLoop: a reading of the truth through SensorEmulator (noise, bias, quantisation,
// dropout; seeded) with the sensor faults active at t applied (docs/faults.md).
#include <vector>

#include "scv/faults/appliers.hpp"
#include "scv/faults/fault_spec.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/hil/sensor_emulator.hpp"

namespace scv::hil {

class SensorTick {
 public:
  SensorTick(const Scenario& s, const std::vector<scv::faults::FaultSpec>& faults);

  // One reading of `truth` at bench time t; the faults' schedule must have been advanced to t.
  SensorReading sample(double t, const Vec4& truth);

  scv::faults::SensorFaultApplier& faults() { return faults_; }

 private:
  SensorEmulator emulator_;
  SensorConfig nominal_;
  scv::faults::SensorFaultApplier faults_;
};

}  // namespace scv::hil
