#pragma once
// scv-sensor-emulator: samples the plant truth through scv::hil::SensorTick (per-channel noise,
// bias, quantisation, dropout; seeded; the sensor faults) and publishes SensorSample (through the
// sensor topic's fault queue). Lockstep: one sample per tick, of the newest truth received up to
// that tick's truth mark (the last truth again if a comm fault left none). Real time: every bench
// tick, the newest truth. sensor.latency is the SensorFaultApplier's: the value of delay_s ago
// from its reading history.
#include <memory>
#include <optional>
#include <vector>

#include "../common/service_faults.hpp"
#include "../common/service_loop.hpp"
#include "../common/service_setup.hpp"
#include "../common/topic_output.hpp"
#include "scv/dds/participant.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/dds/tick_input.hpp"
#include "scv/hil/sensor_tick.hpp"

namespace scv::services {

class SensorEmulatorService {
 public:
  SensorEmulatorService(scv::dds::ServiceNode& node, const ServiceContext& ctx);
  int Run();

 private:
  // One tick: the truths received (sequence-checked, the newest kept), then a sample of the newest
  // truth so far (none before the first truth arrived), through the fault queue.
  void onTick(long tick, double t, std::vector<scv::dds::Received<scv::dds::PlantTruth>> arrived);

  // publications
  std::unique_ptr<TopicOutput<scv::dds::SensorSample>> sample_pub_;  // comm faults on "sensor"
  // subscriptions
  std::unique_ptr<scv::dds::TickInput<scv::dds::PlantTruth>> truth_sub_;
  SequenceCheck truth_seq_{"truth", "sensor-emulator"};
  std::optional<scv::dds::PlantTruth> last_truth_;
  // parameters
  long first_tick_ = 0;  // lockstep: the first tick this process takes (> 0: restarted, --resume)
  double tick_period_s_;
  long ticks_;
  // the emulator and its faults (docs/faults.md): scheduled from faults:, live from the fault-command topic
  ServiceFaults faults_;
  scv::hil::SensorTick sensor_;
  // perf counters
  uint64_t samples_ = 0;
  ServiceLoop loop_;
};

}  // namespace scv::services
