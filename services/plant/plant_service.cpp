#include "plant_service.hpp"

#include <cmath>
#include <stdexcept>

#include "../common/realtime_loop.hpp"
#include "scv/dds/periodic_timer.hpp"
#include "scv/faults/hil_adapters.hpp"

namespace scv::services {
using namespace scv::dds;

PlantService::PlantService(ServiceNode& node, const ServiceContext& ctx)
    : node_(node),
      mode_(ctx.args.mode),
      tick_period_s_(ctx.scenario.tickPeriod()),
      ticks_(ctx.scenario.ticks()),
      crash_(ctx.bench, "plant") {
  plant_ = std::make_unique<scv::model::VehiclePlant>(ctx.scenario.vehicle_params, ctx.scenario.initial_state);
  const double n = tick_period_s_ / plant_->dt();
  substeps_ = static_cast<int>(std::lround(n));
  if (substeps_ < 1 || std::abs(n - substeps_) > 1e-9)
    throw std::invalid_argument("the bench tick (" + std::to_string(tick_period_s_) +
                                " s) is not a multiple of the integrator step (" + std::to_string(plant_->dt()) + " s)");
  u_held_ = trimInput(ctx.scenario);
  faults_ = std::make_unique<ServiceFaults>(node.participant(), "plant", ctx.scenario);
  plant_faults_ = std::make_unique<scv::faults::PlantFaultApplier>(faults_->scheduled(),
                                                                    scv::hil::controllerContext(ctx.scenario).V,
                                                                    ctx.scenario.seed);
  truth_pub_ = std::make_unique<TopicOutput<PlantTruth>>(node.participant(), "truth", faults_->scheduled(),
                                                         ctx.scenario.seed, mode_ == Mode::kLockstep);
  actuator_sub_ = std::make_unique<TickInput<ActuatorState>>(node.participant(), "actuator");
  actuator_sub_->start();
  actuator_seq_ = std::make_unique<SequenceCheck>("actuator", "plant");
}

void PlantService::publishTruth(long tick, double t) {
  const auto& x = plant_->state();
  const auto& pl = plant_->lastPlaning();
  PlantTruth s;
  s.header().t_s(t);
  s.header().tick(tick);
  s.z_m(x[0]);
  s.w_mps(x[1]);
  s.theta_rad(x[2]);
  s.q_radps(x[3]);
  s.planing_force_N(pl.force_N);
  s.contact(static_cast<int>(pl.contact));
  s.h_prime(pl.h);
  s.pi1(pl.pi1);
  s.pi3(pl.pi3);
  faults_->dispatch(t, tick, {plant_faults_.get(), &truth_pub_->faults()});
  faults_->advance(t, tick, {&truth_pub_->faults()});
  truth_pub_->send(s, t, tick);
}

void PlantService::takeActuator(std::vector<Received<ActuatorState>> arrived, long tick, double t) {
  const auto fresh = actuator_seq_->screen(std::move(arrived), t, tick, *faults_);
  // none (dropped or delayed by a comm fault): the last actuator state is held
  if (!fresh.empty()) u_held_ = scv::model::Vec2(fresh.back().delta_f_rad(), fresh.back().delta_c_rad());
}

void PlantService::integrateTick(long tick, double t, const scv::model::Vec2& u) {
  faults_->dispatch(t, tick, {plant_faults_.get(), &truth_pub_->faults()});
  faults_->advance(t, tick, {plant_faults_.get()});
  scv::faults::applyPlantFaults(*plant_faults_, *plant_, t, &plant_applied_);
  for (int i = 0; i < substeps_; ++i) plant_->step(u);
}

int PlantService::Run() {
  // Ready once the actuator state writer (gateway) and the truth readers (sensor + recorder) matched.
  actuator_sub_->reader().waitMatched(1, std::chrono::seconds(30));
  truth_pub_->waitMatched(2);
  faults_->waitMatched();
  node_.setState(ServiceState::kReady);
  return mode_ == Mode::kLockstep ? runLockstep() : runRealtime();
}

int PlantService::runLockstep() {
  while (auto clock = node_.waitClock()) {
    if (clock->phase() == static_cast<int>(ClockPhase::kStop)) break;
    const long k = clock->header().tick();
    const double t = tickTime(k, tick_period_s_);
    node_.setState(ServiceState::kRunning);
    crash_.atTick(k);
    publishTruth(k, t);
    auto act = waitTickSamples(node_, *actuator_sub_, k);
    if (!act) break;
    takeActuator(std::move(*act), k, t);
    integrateTick(k, t, u_held_);
    node_.ackTick(k, t);
    ++ticks_done_;
    node_.setProgress(ticks_done_, 0, 0.0, t);
  }
  node_.setState(ServiceState::kStopping);
  return 0;
}

int PlantService::runRealtime() {
  RealtimeLoop loop(node_, tick_period_s_, tick_period_s_, RealtimePhase::kPlant);
  if (!loop.waitStart()) return 0;
  long plant_tick = 0;  // the plant's state is that of t = plant_tick * T
  for (long k; loop.next(ticks_, k);) {
    loop.logWake(k);
    crash_.atTick(k);
    // The tick that just elapsed is integrated with the newest actuator state, the one the gateway
    // computed during that tick from the truth published at its start (RealtimePhase); periods lost
    // to a deadline miss still pass in the plant, with that actuator state held.
    takeActuator(actuator_sub_->takeAll(), k, tickTime(k, tick_period_s_));
    while (plant_tick < k) {
      integrateTick(plant_tick, tickTime(plant_tick, tick_period_s_), u_held_);
      ++plant_tick;
    }
    publishTruth(k, tickTime(k, tick_period_s_));
    ++ticks_done_;
    node_.setProgress(ticks_done_, loop.timer().deadlineMisses(), loop.lastIntervalS(), tickTime(k, tick_period_s_));
  }
  deadline_misses_ = loop.timer().deadlineMisses();
  loop.finish(ticks_done_, deadline_misses_, tickTime(ticks_done_, tick_period_s_));
  return 0;
}

}  // namespace scv::services
