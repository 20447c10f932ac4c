#pragma once
// scv-sensor-emulator: samples the plant truth through scv::hil::SensorEmulator (per-channel noise,
// bias, quantisation, dropout; seeded) and publishes SensorSample (through the sensor topic's fault
// queue). Lockstep: one sample per tick, of the newest truth received up to that tick's truth mark
// (the last truth again if a comm fault left none). Real time: every bench tick, the newest truth.
// sensor.latency is the SensorFaultApplier's: the value of delay_s ago from its reading history.
#include <memory>

#include "../common/service_faults.hpp"
#include "../common/service_setup.hpp"
#include "../common/topic_output.hpp"
#include "scv/dds/participant.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/dds/tick_input.hpp"
#include "scv/hil/sensor_emulator.hpp"

namespace scv::services {

class SensorEmulatorService {
 public:
  SensorEmulatorService(scv::dds::ServiceNode& node, const ServiceContext& ctx);
  int Run();

 private:
  int runLockstep();
  int runRealtime();
  // One tick: the truths received (sequence-checked, the newest kept), then a sample of the newest
  // truth so far (none before the first truth arrived), through the fault queue.
  void onTick(long tick, double t, std::vector<scv::dds::Received<scv::dds::PlantTruth>> arrived);

  scv::dds::ServiceNode& node_;
  // publications
  std::unique_ptr<TopicOutput<scv::dds::SensorSample>> sample_pub_;  // comm faults on "sensor"
  // subscriptions
  std::unique_ptr<scv::dds::TickInput<scv::dds::PlantTruth>> truth_sub_;
  std::optional<scv::dds::PlantTruth> last_truth_;
  // parameters
  scv::dds::Mode mode_;
  long first_tick_ = 0;  // lockstep: the first tick this process takes (> 0: restarted, --resume)
  double tick_period_s_;
  long ticks_;
  CrashSwitch crash_;
  // the emulator
  scv::hil::SensorEmulator emulator_;
  scv::hil::SensorConfig nominal_sensors_;
  // sensor faults (docs/faults.md): scheduled from faults:, live from the fault-command topic
  ServiceFaults faults_;
  scv::faults::SensorFaultApplier sensor_faults_;
  SequenceCheck truth_seq_{"truth", "sensor-emulator"};
  // perf counters
  uint64_t samples_ = 0;
};

}  // namespace scv::services
