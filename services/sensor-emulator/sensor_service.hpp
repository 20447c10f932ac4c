#pragma once
// scv-sensor-emulator: samples the plant truth through scv::hil::SensorEmulator (per-channel noise,
// bias, quantisation, dropout; seeded) and publishes SensorSample. Lockstep: one sample per truth
// sample, in tick order. Real time: every bench tick, the newest truth.
#include <memory>

#include "../common/service_faults.hpp"
#include "../common/service_setup.hpp"
#include "scv/dds/participant.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/hil/sensor_emulator.hpp"

namespace scv::services {

class SensorEmulatorService {
 public:
  SensorEmulatorService(scv::dds::ServiceNode& node, const ServiceContext& ctx);
  int Run();

 private:
  int runLockstep();
  int runRealtime();
  void sampleAndPublish(long tick, double t, const scv::dds::PlantTruth& truth);

  scv::dds::ServiceNode& node_;
  // publications
  std::unique_ptr<scv::dds::Writer<scv::dds::SensorSample>> sample_pub_;
  // subscriptions
  std::unique_ptr<scv::dds::Reader<scv::dds::PlantTruth>> truth_sub_;
  // parameters
  scv::dds::Mode mode_;
  double tick_period_s_;
  long ticks_;
  CrashSwitch crash_;
  // the emulator
  scv::hil::SensorEmulator emulator_;
  scv::hil::SensorConfig nominal_sensors_;
  // sensor faults (docs/faults.md): scheduled from faults:, live from the fault-command topic
  ServiceFaults faults_;
  scv::faults::SensorFaultApplier sensor_faults_;
  // perf counters
  uint64_t samples_ = 0;
};

}  // namespace scv::services
