#include "sensor_service.hpp"

#include <cmath>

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
  for (long k = 0;; ++k) {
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
  auto start = node_.waitStart();
  if (!start || start->phase() == static_cast<int>(ClockPhase::kStop)) return 0;
  PeriodicTimer timer =
      realtimeTimer(tick_period_s_, start->epoch_monotonic_ns(), tick_period_s_, RealtimePhase::kSensor);
  node_.setState(ServiceState::kRunning);
  while (!shutdownRequested() && !node_.stopReceived()) {
    const uint64_t misses_before = timer.deadlineMisses();
    const long k = timer.waitNext();
    if (k >= ticks_) break;
    node_.logPeriod(k, timer.wakeLatencyNs(), timer.lastIntervalNs(), timer.deadlineMisses() > misses_before);
    crash_.atTick(k);
    onTick(k, tickTime(k, tick_period_s_), truth_sub_->takeAll());
    node_.setProgress(samples_, timer.deadlineMisses(), timer.lastIntervalNs() * 1e-9, tickTime(k, tick_period_s_));
  }
  node_.setProgress(samples_, timer.deadlineMisses(), timer.lastIntervalNs() * 1e-9, tickTime(ticks_, tick_period_s_));
  node_.setState(ServiceState::kStopping);
  node_.waitStop();
  return 0;
}

}  // namespace scv::services
