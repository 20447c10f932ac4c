#include "mpc_service.hpp"

#include <cmath>
#include <thread>

#include "../common/realtime_loop.hpp"
#include "scv/dds/periodic_timer.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/sensor_emulator.hpp"

namespace scv::services {
using namespace scv::dds;

MpcService::MpcService(ServiceNode& node, const ServiceContext& ctx)
    : node_(node),
      mode_(ctx.args.mode),
      tick_period_s_(ctx.scenario.tickPeriod()),
      control_period_s_(ctx.scenario.control_period_s),
      decimation_(ctx.scenario.sensor_decimation),
      ticks_(ctx.scenario.ticks()),
      crash_(ctx.bench, "mpc"),
      reference_(ctx.scenario.reference),
      faults_(node.participant(), "mpc", ctx.scenario),
      compute_faults_(faults_.scheduled()),
      validator_(ctx.bench.validation),
      prediction_(ctx.scenario.vehicle_params, ctx.scenario.control_period_s,
                  scv::hil::controllerContext(ctx.scenario).model.d),
      residual_(ctx.bench.residual) {
  const auto design = scv::hil::controllerContext(ctx.scenario);
  // Lockstep is virtual time: a wall-clock solve budget applies in real time only (as in InProcessLoop).
  controller_ = scv::control::makeController(ctx.scenario.controllerName(), ctx.scenario.mpc, design,
                                             {.virtual_time = mode_ == Mode::kLockstep});
  controller_->reset();
  // Before the first step the actuators hold trim.
  last_.u = design.model.u_trim;
  last_.status = scv::control::ControllerStatus::kNotReady;
  command_pub_ = std::make_unique<TopicOutput<ControlCommand>>(node.participant(), "command", faults_.scheduled(),
                                                              ctx.scenario.seed, mode_ == Mode::kLockstep);
  sensor_sub_ = std::make_unique<TickInput<SensorSample>>(node.participant(), "sensor");
  // a service restarted in lockstep joins at the supervisor's tick
  first_tick_ = resumeLockstep(ctx.args, *sensor_sub_, *command_pub_);
  sensor_sub_->start();
  sensor_seq_ = std::make_unique<SequenceCheck>("sensor", "mpc");
}

void MpcService::takeSamples(std::vector<Received<SensorSample>> arrived, long tick, double t) {
  auto fresh = sensor_seq_->screen(std::move(arrived), t, tick, faults_);
  if (!fresh.empty()) pending_sample_ = std::move(fresh.back());
}

void MpcService::control(long tick, double t, long step, const SensorSample* sample, double time_left_ms) {
  faults_.dispatch(t, tick, {&compute_faults_, &command_pub_->faults()});
  faults_.advance(t, tick, {&compute_faults_});
  const scv::faults::SampleVerdict v =
      sample ? validator_.onSample(t, sample->header().t_s(), sample->value(), sample->valid()) : validator_.onNoSample(t);
  if (v.detection) faults_.publish(*v.detection, tick);
  last_step_ = step;
  if (!v.usable()) {  // no estimate to compute with: the last command is held
    last_.status = scv::control::ControllerStatus::kInvalidInput;
    last_.solve_time_ms = 0.0;
    return;
  }
  scv::control::ControlInput in;
  in.step = step;
  in.t = t;
  in.x = scv::hil::Vec4(v.x[0], v.x[1], v.x[2], v.x[3]);
  in.x_ref = reference_.at(t);
  in.time_left_ms = time_left_ms;
  // model residual: this accepted estimate against the prediction made at the previous step
  if (v.accepted)
    if (auto predicted = prediction_.predictionFor(step))
      if (auto d = residual_.update(t, v.x, toArray(*predicted))) faults_.publish(*d, tick);
  last_ = controller_->step(in);
  // only accepted estimates feed the prediction (a held one is not a measurement of this step)
  if (v.accepted) prediction_.record(step, in.x, last_.u);
  // compute.mpc_delay: the step takes that much longer. Real time: on the wall clock (it can miss
  // its deadline). Lockstep: in bench time, where the solve itself takes none, so the command misses
  // its tick: it is released `extra` later, rounded up to the tick grid (publish), and the gateway
  // holds the previous command meanwhile; reported as a compute overrun when a run of late steps begins.
  const double extra = compute_faults_.extraDelay_s(t);
  if (mode_ == Mode::kRealtime) {
    if (extra > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(extra));
  } else {
    const double late_ticks = extra > 0.0 ? std::ceil(extra / tick_period_s_ - 1e-9) : 0.0;  // 1e-9: k * T sums
    command_delay_s_ = late_ticks * tick_period_s_;
    if (command_delay_s_ > 0.0 && !overran_) {
      scv::faults::Detection d;
      d.t_s = t;
      d.signal = scv::faults::DetectionSignal::kComputeOverrun;
      d.subject = "mpc";
      d.reaction = "mpc: control step took " + std::to_string(extra) + " s longer (virtual time): command released " +
                   std::to_string(static_cast<long>(late_ticks)) + " tick(s) late, the gateway holds the previous one";
      faults_.publish(d, tick);
    }
    overran_ = command_delay_s_ > 0.0;
  }
  ++steps_;
}

void MpcService::publish(long tick, double t, bool computed, bool deadline_missed) {
  ControlCommand c;
  c.header().t_s(t);
  c.header().tick(tick);
  c.step(last_step_);
  c.computed(computed);
  c.delta_f_rad(last_.u[0]);
  c.delta_c_rad(last_.u[1]);
  c.z_ref_m(reference_.at(t)[0]);  // this tick's reference, also on held ticks
  c.status(static_cast<int>(last_.status));
  c.solve_time_ms(computed ? last_.solve_time_ms : 0.0);
  c.iterations(last_.iterations);
  c.cost_bound(last_.cost_bound);
  c.deadline_missed(deadline_missed);
  faults_.dispatch(t, tick, {&compute_faults_, &command_pub_->faults()});
  faults_.advance(t, tick, {&command_pub_->faults()});
  command_pub_->send(c, t, tick, command_delay_s_);  // 0 but in lockstep compute.mpc_delay
  command_delay_s_ = 0.0;
}

int MpcService::Run() {
  sensor_sub_->reader().waitMatched(1, std::chrono::seconds(30));
  command_pub_->waitMatched(2);  // gateway + recorder
  faults_.waitMatched();
  node_.setState(ServiceState::kReady);
  return mode_ == Mode::kLockstep ? runLockstep() : runRealtime();
}

int MpcService::runLockstep() {
  for (long k = first_tick_;; ++k) {
    auto samples = waitTickSamples(node_, *sensor_sub_, k);
    if (!samples) break;
    node_.setState(ServiceState::kRunning);
    crash_.atTick(k);
    const double t = tickTime(k, tick_period_s_);
    takeSamples(std::move(*samples), k, t);
    const bool control_step = k % decimation_ == 0;
    if (control_step) {
      control(k, t, k / decimation_, pending_sample_ ? &*pending_sample_ : nullptr);
      pending_sample_.reset();
    }
    publish(k, t, control_step, false);
    node_.ackTick(k, t);
    node_.setProgress(steps_, 0, 0.0, t);
  }
  node_.setState(ServiceState::kStopping);
  return 0;
}

int MpcService::runRealtime() {
  RealtimeLoop loop(node_, control_period_s_, tick_period_s_, RealtimePhase::kMpc);
  if (!loop.waitStart()) return 0;
  const long steps = (ticks_ + decimation_ - 1) / decimation_;
  std::optional<SensorSample> last;
  for (long j; loop.next(steps, j);) {
    crash_.atTick(j * decimation_);
    const double t = j * control_period_s_;
    // This tick's sensor sample is published at RealtimePhase::kSensor, one DDS hop before this
    // wake-up; on a loaded machine it can arrive after it, and computing on the previous tick's
    // sample adds a tick of loop delay that the paper's controllers (no actuator limits, gains of
    // tens of rad per m) do not tolerate. So wait for it, up to kMpcSampleWait of the tick (the
    // run's first sample longer: kMpcFirstSampleWait).
    const double wait = loop.first() ? RealtimePhase::kMpcFirstSampleWait : RealtimePhase::kMpcSampleWait;
    takeSamples(sensor_sub_->takeAllAwaiting(j * decimation_, loop.afterWake(j, wait)), j * decimation_, t);
    std::optional<SensorSample> fresh = std::move(pending_sample_);
    pending_sample_.reset();
    if (fresh) last = fresh;
    const bool computed = last.has_value();  // nothing to control on before the first sample
    // a period without a new sample counts towards the validator's hold time
    // The command must be out before the gateway applies it (RealtimePhase::kGateway of the tick):
    // the controller's wall-clock budget is cut to that window, less kCommandMargin for the hop.
    const int64_t command_due =
        phasedEpochNs(loop.timer().startOf(j), tick_period_s_, RealtimePhase::kGateway - RealtimePhase::kMpc);
    const double time_left_ms =
        (command_due - monotonicNowNs()) * 1e-6 - RealtimePhase::kCommandMargin * tick_period_s_ * 1e3;
    if (computed) control(j * decimation_, t, j, fresh ? &*fresh : nullptr, std::max(time_left_ms, 1e-3));
    // the mpc's deadline is the end of the gateway's wait for the command (its wake-up plus
    // RealtimePhase::kGatewayCommandWait): a later command is applied one tick late
    const bool missed =
        monotonicNowNs() > phasedEpochNs(command_due, tick_period_s_, RealtimePhase::kGatewayCommandWait);
    if (missed) ++deadline_misses_;
    // period overrun detector: reported when a run of overrunning steps begins
    if (missed && !overran_) {
      scv::faults::Detection d;
      d.t_s = t;
      d.signal = scv::faults::DetectionSignal::kComputeOverrun;
      d.subject = "mpc";
      d.reaction = "mpc: control step overran its period (command late, next period skipped)";
      faults_.publish(d, j * decimation_);
    }
    overran_ = missed;
    publish(j * decimation_, t, computed, missed);
    loop.logPeriod(j, missed);
    node_.setProgress(steps_, deadline_misses_, loop.lastIntervalS(), t);
  }
  loop.finish(steps_, deadline_misses_, steps * control_period_s_);
  return 0;
}

}  // namespace scv::services
