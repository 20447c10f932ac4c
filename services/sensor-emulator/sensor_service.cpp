#include "sensor_service.hpp"

#include "scv/dds/periodic_timer.hpp"

namespace scv::services {
using namespace scv::dds;

SensorEmulatorService::SensorEmulatorService(ServiceNode& node, const ServiceContext& ctx)
    : tick_period_s_(ctx.scenario.tickPeriod()),
      ticks_(ctx.scenario.ticks()),
      faults_(node.participant(), "sensor-emulator", ctx.scenario),
      sensor_(ctx.scenario, faults_.scheduled()),
      loop_(node, ctx, "sensor-emulator", samples_) {
  sample_pub_ = std::make_unique<TopicOutput<SensorSample>>(node.participant(), "sensor", faults_.scheduled(),
                                                            ctx.scenario.seed, loop_.lockstep());
  truth_sub_ = std::make_unique<TickInput<PlantTruth>>(node.participant(), "truth");
  // a service restarted in lockstep joins at the supervisor's tick
  first_tick_ = resumeLockstep(ctx.args, *truth_sub_, *sample_pub_);
  truth_sub_->start();
}

void SensorEmulatorService::onTick(long tick, double t, std::vector<Received<PlantTruth>> arrived) {
  faults_.dispatch(t, tick, {&sensor_.faults(), &sample_pub_->faults()});
  faults_.advance(t, tick, {&sensor_.faults(), &sample_pub_->faults()});
  auto fresh = truth_seq_.screen(std::move(arrived), t, tick, faults_);
  if (!fresh.empty()) last_truth_ = std::move(fresh.back());
  if (!last_truth_) {  // nothing to sample before the first truth: only what the fault queue releases
    sample_pub_->release(t, tick);
    return;
  }
  const PlantTruth& truth = *last_truth_;
  const scv::hil::SensorReading r =
      sensor_.sample(t, scv::hil::Vec4(truth.z_m(), truth.w_mps(), truth.theta_rad(), truth.q_radps()));
  SensorSample s;
  s.header().t_s(t);
  s.header().tick(tick);
  s.value(r.value);
  s.valid(r.valid);
  sample_pub_->send(s, t, tick);
  ++samples_;
}

int SensorEmulatorService::Run() {
  loop_.waitReady(*truth_sub_, *sample_pub_, faults_);
  if (loop_.lockstep())
    return loop_.runLockstep(*truth_sub_, first_tick_,
                             [this](long k, double t, auto truths) { onTick(k, t, std::move(truths)); });
  return loop_.runRealtime(
      tick_period_s_, RealtimePhase::kSensor, ticks_, ServiceLoop::Deadline::kWakeUp,
      [this](RealtimeLoop& loop, long k) {
        // this tick's truth, published at RealtimePhase::kPlant, may still be on
        // its way (the run's first one longer: kSensorFirstTruthWait)
        const double wait = loop.first() ? RealtimePhase::kSensorFirstTruthWait : RealtimePhase::kSensorTruthWait;
        onTick(k, tickTime(k, tick_period_s_), truth_sub_->takeAllAwaiting(k, loop.afterWake(k, wait)));
        return false;
      });
}

}  // namespace scv::services
