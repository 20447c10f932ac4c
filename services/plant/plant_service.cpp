#include "plant_service.hpp"

#include "scv/dds/periodic_timer.hpp"

namespace scv::services {
using namespace scv::dds;

PlantService::PlantService(ServiceNode& node, const ServiceContext& ctx)
    : tick_period_s_(ctx.scenario.tickPeriod()),
      ticks_(ctx.scenario.ticks()),
      faults_(node.participant(), "plant", ctx.scenario),
      plant_(ctx.scenario, faults_.scheduled()),
      u_held_(trimInput(ctx.scenario)),
      loop_(node, ctx, "plant", ticks_done_) {
  truth_pub_ = std::make_unique<TopicOutput<PlantTruth>>(node.participant(), "truth", faults_.scheduled(),
                                                         ctx.scenario.seed, loop_.lockstep());
  actuator_sub_ = std::make_unique<TickInput<ActuatorState>>(node.participant(), "actuator");
  actuator_sub_->start();
}

void PlantService::publishTruth(long tick, double t) {
  const auto& x = plant_.state();
  const auto& pl = plant_.planing();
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
  faults_.dispatch(t, tick, {&plant_.faults(), &truth_pub_->faults()});
  faults_.advance(t, tick, {&truth_pub_->faults()});
  truth_pub_->send(s, t, tick);
}

void PlantService::takeActuator(std::vector<Received<ActuatorState>> arrived, long tick, double t) {
  const auto fresh = actuator_seq_.screen(std::move(arrived), t, tick, faults_);
  // none (dropped or delayed by a comm fault): the last actuator state is held
  if (!fresh.empty()) u_held_ = scv::model::Vec2(fresh.back().delta_f_rad(), fresh.back().delta_c_rad());
}

void PlantService::integrateTick(long tick, double t, const scv::model::Vec2& u) {
  faults_.dispatch(t, tick, {&plant_.faults(), &truth_pub_->faults()});
  faults_.advance(t, tick, {&plant_.faults()});
  plant_.integrate(t, u);
}

int PlantService::Run() {
  // Ready once the actuator state writer (gateway) and the truth readers (sensor + recorder) matched.
  loop_.waitReady(*actuator_sub_, *truth_pub_, faults_);
  if (loop_.lockstep())
    return loop_.runLockstepOnClock(
        *actuator_sub_, [this](long k, double t) { publishTruth(k, t); },
        [this](long k, double t, auto act) {
          takeActuator(std::move(act), k, t);
          integrateTick(k, t, u_held_);
          ++ticks_done_;
        });
  return loop_.runRealtime(tick_period_s_, RealtimePhase::kPlant, ticks_, ServiceLoop::Deadline::kWakeUp,
                           [this](RealtimeLoop&, long k) { return realtimePeriod(k); });
}

bool PlantService::realtimePeriod(long k) {
  // The tick that just elapsed is integrated with the newest actuator state, the one the gateway
  // computed during that tick from the truth published at its start (RealtimePhase); periods lost
  // to a deadline miss still pass in the plant, with that actuator state held.
  takeActuator(actuator_sub_->takeAll(), k, tickTime(k, tick_period_s_));
  for (; plant_tick_ < k; ++plant_tick_) integrateTick(plant_tick_, tickTime(plant_tick_, tick_period_s_), u_held_);
  publishTruth(k, tickTime(k, tick_period_s_));
  ++ticks_done_;
  return false;
}

}  // namespace scv::services
