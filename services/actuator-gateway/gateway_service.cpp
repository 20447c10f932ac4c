#include "gateway_service.hpp"

#include "can_actuator.hpp"
#include "scv/dds/periodic_timer.hpp"

namespace scv::services {
using namespace scv::dds;

namespace {
std::unique_ptr<scv::hil::Actuator> makeActuator(const ServiceContext& ctx, const scv::hil::Vec2& trim) {
  if (auto can = makeCanActuator(ctx, trim)) return can;
  return std::make_unique<scv::hil::ModelActuator>(ctx.scenario.actuator, trim);
}
}  // namespace

ActuatorGatewayService::ActuatorGatewayService(ServiceNode& node, const ServiceContext& ctx)
    : tick_period_s_(ctx.scenario.tickPeriod()),
      decimation_(ctx.scenario.sensor_decimation),
      ticks_(ctx.scenario.ticks()),
      faults_(node.participant(), "actuator-gateway", ctx.scenario),
      gateway_([&] {
        const scv::hil::Vec2 trim = trimInput(ctx.scenario);
        return scv::hil::GatewayTick(ctx.scenario, ctx.bench, faults_.scheduled(), trim, makeActuator(ctx, trim));
      }()),
      loop_(node, ctx, "actuator-gateway", steps_) {
  actuator_pub_ = std::make_unique<TopicOutput<ActuatorState>>(node.participant(), "actuator", faults_.scheduled(),
                                                               ctx.scenario.seed, loop_.lockstep());
  command_sub_ = std::make_unique<TickInput<ControlCommand>>(node.participant(), "command");
  // a service restarted in lockstep joins at the supervisor's tick
  first_tick_ = resumeLockstep(ctx.args, *command_sub_, *actuator_pub_);
  command_sub_->start();
}

void ActuatorGatewayService::tick(long k, double t, std::vector<Received<ControlCommand>> received) {
  faults_.dispatch(t, k, {&gateway_.faults(), &actuator_pub_->faults()});
  faults_.advance(t, k, {&gateway_.faults(), &actuator_pub_->faults()});
  std::vector<scv::hil::GatewayCommand> commands;
  for (const ControlCommand& cmd : command_seq_.screen(std::move(received), t, k, faults_))  // in arrival order
    commands.push_back({cmd.header().t_s(), {cmd.delta_f_rad(), cmd.delta_c_rad()}});
  publish(k, t, gateway_.step(k, t, commands, faults_));
}

void ActuatorGatewayService::publish(long tick, double t, const scv::hil::ActuatorOutput& out) {
  ActuatorState s;
  s.header().t_s(t);
  s.header().tick(tick);
  s.delta_f_rad(out.applied[0]);
  s.delta_c_rad(out.applied[1]);
  s.travel_saturated(out.travel_saturated);
  s.rate_saturated(out.rate_saturated);
  actuator_pub_->send(s, t, tick);
  ++steps_;
}

int ActuatorGatewayService::Run() {
  loop_.waitReady(*command_sub_, *actuator_pub_, faults_);
  const int rc =
      loop_.lockstep()
          ? loop_.runLockstep(*command_sub_, first_tick_,
                              [this](long k, double t, auto cmds) { tick(k, t, std::move(cmds)); })
          : loop_.runRealtime(
                tick_period_s_, RealtimePhase::kGateway, ticks_, ServiceLoop::Deadline::kWakeUp,
                [this](RealtimeLoop& loop, long k) {
                  const double t = tickTime(k, tick_period_s_);
                  // On a control step, wait a little for this tick's command
                  // (RealtimePhase::kGatewayCommandWait): one that arrives just
                  // after the wake-up is still applied in its own tick.
                  if (k % decimation_ == 0)
                    tick(k, t, command_sub_->takeAllAwaiting(k, loop.afterWake(k, RealtimePhase::kGatewayCommandWait)));
                  else
                    tick(k, t, command_sub_->takeAll());
                  return false;
                });
  gateway_.actuator().finish();
  return rc;
}

}  // namespace scv::services
