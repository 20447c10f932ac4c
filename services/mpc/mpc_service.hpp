#pragma once
// scv-mpc: runs the mpc's control step (scv::hil::MpcTick: validator, controller, residual) every
// control period T (every sensor_decimation-th bench tick) on the newest sensor sample, and
// publishes the command. Between control steps the held command is republished (computed = false)
// so that the actuator gateway gets one command per bench tick. Lockstep: one command per sensor
// sample. Real time: its own 1/T timer (125 Hz at T = 8 ms) with absolute deadlines; a step that
// ends after its deadline is flagged (deadline_missed) and counted.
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
#include "scv/hil/mpc_tick.hpp"

namespace scv::services {

class MpcService {
 public:
  MpcService(scv::dds::ServiceNode& node, const ServiceContext& ctx);
  int Run();

 private:
  // Lockstep: tick k's samples; on a control tick, the step on the newest. Real time: period j.
  void lockstepTick(long k, double t, std::vector<scv::dds::Received<scv::dds::SensorSample>> samples);
  bool realtimePeriod(RealtimeLoop& loop, long j);
  // The control step `step` on `sample` (nullptr: none arrived) and its compute faults.
  // time_left_ms: real time, the wall-clock window left for this step's command (ControlInput)
  void control(long tick, double t, long step, const scv::dds::SensorSample* sample, double time_left_ms = 0.0);
  void publish(long tick, double t, bool computed, bool deadline_missed);
  void takeSamples(std::vector<scv::dds::Received<scv::dds::SensorSample>> arrived, long tick, double t);

  // publications
  std::unique_ptr<TopicOutput<scv::dds::ControlCommand>> command_pub_;  // comm faults on "command"
  // subscriptions: sensor samples, sequence-checked; the newest since the last control step is the
  // one the next step uses (none: the validator's onNoSample)
  std::unique_ptr<scv::dds::TickInput<scv::dds::SensorSample>> sensor_sub_;
  SequenceCheck sensor_seq_{"sensor", "mpc"};
  std::optional<scv::dds::SensorSample> pending_sample_;
  // parameters
  long first_tick_ = 0;  // lockstep: the first tick this process takes (> 0: restarted, --resume)
  double tick_period_s_;
  double control_period_s_;
  int decimation_;
  long ticks_;
  // the control step, and the faults (docs/faults.md): compute delay, the detectors' reports
  ServiceFaults faults_;
  scv::hil::MpcTick mpc_;
  bool overran_ = false;  // the previous step missed its deadline (real time) or its tick (lockstep compute delay)
  double command_delay_s_ = 0.0;  // lockstep compute.mpc_delay of this tick's command (bench time, tick grid)
  bool sampled_ = false;          // real time: a sample has arrived (nothing to control on before)
  // perf counters
  uint64_t steps_ = 0;
  ServiceLoop loop_;
};

}  // namespace scv::services
