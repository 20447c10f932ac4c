#pragma once
// scv-plant: integrates the nonlinear delay model (scv::hil::PlantTick around
// scv::model::VehiclePlant), publishes the truth state, takes the actuator state. Lockstep: on
// BenchClock(k) publish truth(k) (through the truth topic's fault queue, then its mark), wait for
// the actuator topic's mark of tick k, integrate [t_k, t_k + T] with the newest actuator state (the
// last one held if a fault left none), answer TickAck(k). Real time: every period publish the
// truth and integrate one period with the newest actuator state held.
#include <memory>
#include <vector>

#include "../common/service_faults.hpp"
#include "../common/service_loop.hpp"
#include "../common/service_setup.hpp"
#include "../common/topic_output.hpp"
#include "scv/dds/participant.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/dds/tick_input.hpp"
#include "scv/hil/plant_tick.hpp"

namespace scv::services {

class PlantService {
 public:
  PlantService(scv::dds::ServiceNode& node, const ServiceContext& ctx);
  int Run();

 private:
  bool realtimePeriod(long k);
  void publishTruth(long tick, double t);
  // [t, t + tick period] with u held, the plant faults active at t applied first
  void integrateTick(long tick, double t, const scv::model::Vec2& u);
  // The actuator states received this tick (sequence-checked); the newest becomes u_held_.
  void takeActuator(std::vector<scv::dds::Received<scv::dds::ActuatorState>> arrived, long tick, double t);

  // publications
  std::unique_ptr<TopicOutput<scv::dds::PlantTruth>> truth_pub_;  // comm faults on "truth"
  // subscriptions
  std::unique_ptr<scv::dds::TickInput<scv::dds::ActuatorState>> actuator_sub_;
  SequenceCheck actuator_seq_{"actuator", "plant"};
  // parameters
  double tick_period_s_;
  long ticks_;
  // the model and its faults (docs/faults.md): cavity radius, speed, external force/moment
  ServiceFaults faults_;
  scv::hil::PlantTick plant_;
  scv::model::Vec2 u_held_;
  long plant_tick_ = 0;  // real time: the plant's state is that of t = plant_tick_ * T
  // perf counters
  uint64_t ticks_done_ = 0;
  ServiceLoop loop_;
};

}  // namespace scv::services
