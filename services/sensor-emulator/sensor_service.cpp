#include "sensor_service.hpp"

#include <cmath>

#include "../common/realtime_loop.hpp"
#include "scv/dds/periodic_timer.hpp"
#include "scv/faults/hil_adapters.hpp"

namespace scv::services {
using namespace scv::dds;

SensorEmulatorService::SensorEmulatorService(ServiceNode& node, const ServiceContext& ctx)
    : node_(node),
      mode_(ctx.args.mode),
      tick_period_s_(ctx.scenario.tickPeriod()),
      ticks_(ctx.scenario.ticks()),
      crash_(ctx.bench, "sensor-emulator"),
      emulator_(ctx.scenario.sensors, ctx.scenario.seed),
      nominal_sensors_(ctx.scenario.sensors),
      faults_(node.participant(), "sensor-emulator", ctx.scenario),
      sensor_faults_(faults_.scheduled(), ctx.scenario.seed) {
  sample_pub_ = std::make_unique<TopicOutput<SensorSample>>(node.participant(), "sensor", faults_.scheduled(),
                                                            ctx.scenario.seed, mode_ == Mode::kLockstep);
  truth_sub_ = std::make_unique<TickInput<PlantTruth>>(node.participant(), "truth");
  // a service restarted in lockstep joins at the supervisor's tick
  first_tick_ = resumeLockstep(ctx.args, *truth_sub_, *sample_pub_);
  truth_sub_->start();
}

void SensorEmulatorService::onTick(long tick, double t, std::vector<Received<PlantTruth>> arrived) {
  faults_.dispatch(t, tick, {&sensor_faults_, &sample_pub_->faults()});
  faults_.advance(t, tick, {&sensor_faults_, &sample_pub_->faults()});
  auto fresh = truth_seq_.screen(std::move(arrived), t, tick, faults_);
  if (!fresh.empty()) last_truth_ = std::move(fresh.back());
  if (!last_truth_) {  // nothing to sample before the first truth: only what the fault queue releases
    sample_pub_->release(t, tick);
    return;
  }
  const PlantTruth& truth = *last_truth_;
  const scv::hil::Vec4 x(truth.z_m(), truth.w_mps(), truth.theta_rad(), truth.q_radps());
  const scv::hil::SensorReading r = scv::faults::sampleWithFaults(sensor_faults_, emulator_, nominal_sensors_, t, x);
  SensorSample s;
  s.header().t_s(t);
  s.header().tick(tick);
  s.value(r.value);
  s.valid(r.valid);
  sample_pub_->send(s, t, tick);
  ++samples_;
}

int SensorEmulatorService::Run() {
  truth_sub_->reader().waitMatched(1, std::chrono::seconds(30));
  sample_pub_->waitMatched(2);  // mpc + recorder
  faults_.waitMatched();
  node_.setState(ServiceState::kReady);
  return mode_ == Mode::kLockstep ? runLockstep() : runRealtime();
}

int SensorEmulatorService::runLockstep() {
  for (long k = first_tick_;; ++k) {
    auto truths = waitTickSamples(node_, *truth_sub_, k);
    if (!truths) break;
    node_.setState(ServiceState::kRunning);
    crash_.atTick(k);
    const double t = tickTime(k, tick_period_s_);
    onTick(k, t, std::move(*truths));
    node_.ackTick(k, t);
    node_.setProgress(samples_, 0, 0.0, t);
  }
  node_.setState(ServiceState::kStopping);
  return 0;
}

int SensorEmulatorService::runRealtime() {
  RealtimeLoop loop(node_, tick_period_s_, tick_period_s_, RealtimePhase::kSensor);
  if (!loop.waitStart()) return 0;
  for (long k; loop.next(ticks_, k);) {
    loop.logWake(k);
    crash_.atTick(k);
    // this tick's truth, published at RealtimePhase::kPlant, may still be on its way (the run's
    // first one longer: kSensorFirstTruthWait)
    const double wait = loop.first() ? RealtimePhase::kSensorFirstTruthWait : RealtimePhase::kSensorTruthWait;
    onTick(k, tickTime(k, tick_period_s_), truth_sub_->takeAllAwaiting(k, loop.afterWake(k, wait)));
    node_.setProgress(samples_, loop.timer().deadlineMisses(), loop.lastIntervalS(), tickTime(k, tick_period_s_));
  }
  loop.finish(samples_, loop.timer().deadlineMisses(), tickTime(ticks_, tick_period_s_));
  return 0;
}

}  // namespace scv::services
