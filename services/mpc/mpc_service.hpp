#pragma once
// scv-mpc: runs the controller named by mpc.controller (scv::control::makeController) every control
// period T (every sensor_decimation-th bench tick) on the newest sensor sample, and publishes the
// command. Between control steps the held command is republished (computed = false) so that the
// actuator gateway gets one command per bench tick. Lockstep: one command per sensor sample.
// Real time: its own 1/T timer (125 Hz at T = 8 ms) with absolute deadlines; a step that ends after
// its deadline is flagged (deadline_missed) and counted.
#include <memory>

#include "../common/service_faults.hpp"
#include "../common/service_setup.hpp"
#include "one_step_prediction.hpp"
#include "../common/topic_output.hpp"
#include "scv/faults/detectors.hpp"
#include "scv/control/controller.hpp"
#include "scv/dds/participant.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/dds/tick_input.hpp"
#include "scv/hil/reference.hpp"

namespace scv::services {

class MpcService {
 public:
  MpcService(scv::dds::ServiceNode& node, const ServiceContext& ctx);
  int Run();

 private:
  int runLockstep();
  int runRealtime();
  // Runs the controller for control step `step` on `sample` (or holds when `sample` is null).
  // time_left_ms: real time, the wall-clock window left for this step's command (ControlInput)
  void control(long tick, double t, long step, const scv::dds::SensorSample* sample, double time_left_ms = 0.0);
  void publish(long tick, double t, bool computed, bool deadline_missed);

  scv::dds::ServiceNode& node_;
  // publications
  std::unique_ptr<TopicOutput<scv::dds::ControlCommand>> command_pub_;  // comm faults on "command"
  // subscriptions: sensor samples, sequence-checked; the newest since the last control step is the
  // one the next step uses (none: validator_.onNoSample)
  std::unique_ptr<scv::dds::TickInput<scv::dds::SensorSample>> sensor_sub_;
  std::unique_ptr<SequenceCheck> sensor_seq_;
  std::optional<scv::dds::SensorSample> pending_sample_;
  void takeSamples(std::vector<scv::dds::Received<scv::dds::SensorSample>> arrived, long tick, double t);
  // parameters
  scv::dds::Mode mode_;
  long first_tick_ = 0;  // lockstep: the first tick this process takes (> 0: restarted, --resume)
  double tick_period_s_;
  double control_period_s_;
  int decimation_;
  long ticks_;
  CrashSwitch crash_;
  // the controller and its reference
  std::unique_ptr<scv::control::Controller> controller_;
  scv::hil::ReferenceGenerator reference_;
  scv::control::ControlOutput last_;
  // faults (docs/faults.md): compute delay; every sample through the validator (NaN/out of range
  // rejected, the last good estimate held for at most hold_max_s, then the command is held); the
  // model residual of every accepted estimate against the one-step prediction of the previous
  // step (settings: the scenario's bench.validation and bench.residual)
  ServiceFaults faults_;
  scv::faults::ComputeFaultApplier compute_faults_;
  scv::faults::SampleValidator validator_;
  OneStepPrediction prediction_;
  scv::faults::ResidualMonitor residual_;
  bool overran_ = false;  // the previous step missed its deadline (real time) or its tick (lockstep compute delay)
  double command_delay_s_ = 0.0;  // lockstep compute.mpc_delay of this tick's command (bench time, tick grid)
  long last_step_ = -1;
  // perf counters
  uint64_t steps_ = 0;
  uint64_t deadline_misses_ = 0;
};

}  // namespace scv::services
