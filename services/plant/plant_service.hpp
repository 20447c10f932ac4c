#pragma once
// scv-plant: integrates the nonlinear delay model (scv::model::VehiclePlant), publishes the truth
// state, takes the actuator state. Lockstep: on BenchClock(k) publish truth(k) (through the truth
// topic's fault queue, then its mark), wait for the actuator topic's mark of tick k, integrate
// [t_k, t_k + T] with the newest actuator state (the last one held if a fault left none), answer
// TickAck(k). Real time: every period publish the truth and integrate one period with the newest
// actuator state held.
#include <memory>

#include "../common/service_faults.hpp"
#include "../common/service_setup.hpp"
#include "../common/topic_output.hpp"
#include "scv/dds/participant.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/dds/tick_input.hpp"
#include "scv/model/plant.hpp"

namespace scv::services {

class PlantService {
 public:
  PlantService(scv::dds::ServiceNode& node, const ServiceContext& ctx);
  int Run();

 private:
  int runLockstep();
  int runRealtime();
  void publishTruth(long tick, double t);
  // [t, t + tick period] with u held, the plant faults active at t applied first
  void integrateTick(long tick, double t, const scv::model::Vec2& u);
  // The actuator states received this tick (sequence-checked); the newest becomes u_held_.
  void takeActuator(std::vector<scv::dds::Received<scv::dds::ActuatorState>> arrived, long tick, double t);

  scv::dds::ServiceNode& node_;
  // publications
  std::unique_ptr<TopicOutput<scv::dds::PlantTruth>> truth_pub_;  // comm faults on "truth"
  // subscriptions
  std::unique_ptr<scv::dds::TickInput<scv::dds::ActuatorState>> actuator_sub_;
  std::unique_ptr<SequenceCheck> actuator_seq_;
  // parameters
  scv::dds::Mode mode_;
  double tick_period_s_;
  long ticks_;
  int substeps_;  // integrator steps per tick
  CrashSwitch crash_;
  // the model
  std::unique_ptr<scv::model::VehiclePlant> plant_;
  scv::model::Vec2 u_held_;
  // plant faults (docs/faults.md): cavity radius, speed, external force/moment
  std::unique_ptr<ServiceFaults> faults_;
  std::unique_ptr<scv::faults::PlantFaultApplier> plant_faults_;
  scv::faults::PlantPerturbation plant_applied_;
  // perf counters
  uint64_t ticks_done_ = 0;
  uint64_t deadline_misses_ = 0;
};

}  // namespace scv::services
