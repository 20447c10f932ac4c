#include "scv/hil/sensor_tick.hpp"

#include "scv/hil/fault_adapters.hpp"

namespace scv::hil {

SensorTick::SensorTick(const Scenario& s, const std::vector<scv::faults::FaultSpec>& faults)
    : emulator_(s.sensors, s.seed), nominal_(s.sensors), faults_(faults, s.seed) {}

SensorReading SensorTick::sample(double t, const Vec4& truth) {
  return sampleWithFaults(faults_, emulator_, nominal_, t, truth);
}

}  // namespace scv::hil
