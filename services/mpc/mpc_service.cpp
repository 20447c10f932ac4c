#include "mpc_service.hpp"

#include <cmath>
#include <thread>

#include "scv/dds/periodic_timer.hpp"

namespace scv::services {
using namespace scv::dds;

MpcService::MpcService(ServiceNode& node, const ServiceContext& ctx)
    : tick_period_s_(ctx.scenario.tickPeriod()),
      control_period_s_(ctx.scenario.control_period_s),
      decimation_(ctx.scenario.sensor_decimation),
      ticks_(ctx.scenario.ticks()),
      faults_(node.participant(), "mpc", ctx.scenario),
      // Lockstep is virtual time: a wall-clock solve budget applies in real time only (as in InProcessLoop).
      mpc_(ctx.scenario, ctx.bench, {.virtual_time = ctx.args.mode == Mode::kLockstep}, faults_.scheduled()),
      loop_(node, ctx, "mpc", steps_) {
  command_pub_ = std::make_unique<TopicOutput<ControlCommand>>(node.participant(), "command", faults_.scheduled(),
                                                               ctx.scenario.seed, loop_.lockstep());
  sensor_sub_ = std::make_unique<TickInput<SensorSample>>(node.participant(), "sensor");
  // a service restarted in lockstep joins at the supervisor's tick
  first_tick_ = resumeLockstep(ctx.args, *sensor_sub_, *command_pub_);
  sensor_sub_->start();
}

void MpcService::takeSamples(std::vector<Received<SensorSample>> arrived, long tick, double t) {
  auto fresh = sensor_seq_.screen(std::move(arrived), t, tick, faults_);
  if (!fresh.empty()) pending_sample_ = std::move(fresh.back());
}

void MpcService::control(long tick, double t, long step, const SensorSample* sample, double time_left_ms) {
  faults_.dispatch(t, tick, {&mpc_.faults(), &command_pub_->faults()});
  faults_.advance(t, tick, {&mpc_.faults()});
  std::optional<scv::hil::SensorReading> reading;
  if (sample) reading = scv::hil::SensorReading{sample->header().t_s(), sample->value(), sample->valid()};
  if (!mpc_.control(tick, t, step, reading ? &*reading : nullptr, time_left_ms, faults_).computed) return;
  // compute.mpc_delay: the step takes that much longer. Real time: on the wall clock (it can miss
  // its deadline). Lockstep: in bench time, where the solve itself takes none, so the command misses
  // its tick: it is released `extra` later, rounded up to the tick grid (publish), and the gateway
  // holds the previous command meanwhile; reported as a compute overrun when a run of late steps begins.
  const double extra = mpc_.faults().extraDelay_s(t);
  if (!loop_.lockstep()) {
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
  const scv::control::ControlOutput& last = mpc_.command();
  ControlCommand c;
  c.header().t_s(t);
  c.header().tick(tick);
  c.step(mpc_.lastStep());
  c.computed(computed);
  c.delta_f_rad(last.u[0]);
  c.delta_c_rad(last.u[1]);
  c.z_ref_m(mpc_.reference(t)[0]);  // this tick's reference, also on held ticks
  c.status(static_cast<int>(last.status));
  c.solve_time_ms(computed ? last.solve_time_ms : 0.0);
  c.iterations(last.iterations);
  c.cost_bound(last.cost_bound);
  c.deadline_missed(deadline_missed);
  faults_.dispatch(t, tick, {&mpc_.faults(), &command_pub_->faults()});
  faults_.advance(t, tick, {&command_pub_->faults()});
  command_pub_->send(c, t, tick, command_delay_s_);  // 0 but in lockstep compute.mpc_delay
  command_delay_s_ = 0.0;
}

int MpcService::Run() {
  loop_.waitReady(*sensor_sub_, *command_pub_, faults_);
  if (loop_.lockstep())
    return loop_.runLockstep(*sensor_sub_, first_tick_,
                             [this](long k, double t, auto samples) { lockstepTick(k, t, std::move(samples)); });
  const long steps = (ticks_ + decimation_ - 1) / decimation_;
  return loop_.runRealtime(control_period_s_, RealtimePhase::kMpc, steps, ServiceLoop::Deadline::kOwn,
                           [this](RealtimeLoop& loop, long j) { return realtimePeriod(loop, j); });
}

void MpcService::lockstepTick(long k, double t, std::vector<Received<SensorSample>> samples) {
  takeSamples(std::move(samples), k, t);
  const bool control_step = k % decimation_ == 0;
  if (control_step) {
    control(k, t, k / decimation_, pending_sample_ ? &*pending_sample_ : nullptr);
    pending_sample_.reset();
  }
  publish(k, t, control_step, false);
}

bool MpcService::realtimePeriod(RealtimeLoop& loop, long j) {
  const long k = j * decimation_;
  const double t = j * control_period_s_;
  // This tick's sensor sample is published at RealtimePhase::kSensor, one DDS hop before this
  // wake-up; on a loaded machine it can arrive after it, and computing on the previous tick's
  // sample adds a tick of loop delay that the paper's controllers (no actuator limits, gains of
  // tens of rad per m) do not tolerate. So wait for it, up to kMpcSampleWait of the tick (the
  // run's first sample longer: kMpcFirstSampleWait).
  const double wait = loop.first() ? RealtimePhase::kMpcFirstSampleWait : RealtimePhase::kMpcSampleWait;
  takeSamples(sensor_sub_->takeAllAwaiting(k, loop.afterWake(j, wait)), k, t);
  std::optional<SensorSample> fresh = std::move(pending_sample_);
  pending_sample_.reset();
  if (fresh) sampled_ = true;
  const bool computed = sampled_;  // nothing to control on before the first sample
  // a period without a new sample counts towards the validator's hold time
  // The command must be out before the gateway applies it (RealtimePhase::kGateway of the tick):
  // the controller's wall-clock budget is cut to that window, less kCommandMargin for the hop.
  const int64_t command_due =
      phasedEpochNs(loop.timer().startOf(j), tick_period_s_, RealtimePhase::kGateway - RealtimePhase::kMpc);
  const double time_left_ms =
      (command_due - monotonicNowNs()) * 1e-6 - RealtimePhase::kCommandMargin * tick_period_s_ * 1e3;
  if (computed) control(k, t, j, fresh ? &*fresh : nullptr, std::max(time_left_ms, 1e-3));
  // the mpc's deadline is the end of the gateway's wait for the command (its wake-up plus
  // RealtimePhase::kGatewayCommandWait): a later command is applied one tick late
  const bool missed = monotonicNowNs() > phasedEpochNs(command_due, tick_period_s_, RealtimePhase::kGatewayCommandWait);
  // period overrun detector: reported when a run of overrunning steps begins
  if (missed && !overran_) {
    scv::faults::Detection d;
    d.t_s = t;
    d.signal = scv::faults::DetectionSignal::kComputeOverrun;
    d.subject = "mpc";
    d.reaction = "mpc: control step overran its period (command late, next period skipped)";
    faults_.publish(d, k);
  }
  overran_ = missed;
  publish(k, t, computed, missed);
  return missed;
}

}  // namespace scv::services
