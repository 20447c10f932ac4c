#include <gtest/gtest.h>

#include <cmath>
#include <csignal>

#include "scv/faults/appliers.hpp"

using namespace scv::faults;

namespace {
FaultSpec spec(const std::string& id, const std::string& kind, const std::string& target, double start,
               std::optional<double> dur = std::nullopt, std::map<std::string, double> p = {}) {
  return FaultSpec{id, kind, target, start, dur, std::move(p)};
}
constexpr double kT = 0.008;
}  // namespace

TEST(ActuatorFaults, StuckAtAnAngleOverridesTheCommandOnlyOnItsChannel) {
  ActuatorFaultApplier a({spec("s", "actuator.stuck", "fin", 0.1, 0.1, {{"angle_rad", 0.2}})}, 1);
  std::array<double, 2> pos{0.0, 0.0};
  pos = a.constrain(0.05, kT, {0.1, -0.03}, pos);
  EXPECT_EQ(pos, (std::array<double, 2>{0.1, -0.03}));
  pos = a.constrain(0.15, kT, {0.05, -0.02}, pos);
  EXPECT_EQ(pos, (std::array<double, 2>{0.2, -0.02}));
  pos = a.constrain(0.25, kT, {0.05, -0.02}, pos);
  EXPECT_EQ(pos, (std::array<double, 2>{0.05, -0.02}));
}

TEST(ActuatorFaults, StuckWithoutAngleHoldsThePositionAtItsStart) {
  ActuatorFaultApplier a({spec("s", "actuator.stuck", "cavitator", 0.1)}, 1);
  std::array<double, 2> pos{0.0, 0.0};
  pos = a.constrain(0.09, kT, {0.1, -0.05}, pos);
  for (double t : {0.1, 0.2, 0.3}) {
    pos = a.constrain(t, kT, {0.1, 0.3}, pos);
    EXPECT_DOUBLE_EQ(pos[1], -0.05) << t;
  }
  const auto f = a.channel(1, 0.4, 123.0);  // the latch does not follow later positions
  EXPECT_TRUE(f.stuck);
  EXPECT_DOUBLE_EQ(*f.stuck_angle_rad, -0.05);
  EXPECT_FALSE(a.channel(0, 0.4, 0.0).stuck);
}

TEST(ActuatorFaults, ReducedRateAndTravelLimitTheMotion) {
  ActuatorFaultApplier a({spec("r", "actuator.rate_limit", "fin", 0.0, std::nullopt, {{"rate_rad_s", 1.0}}),
                          spec("t", "actuator.travel", "cavitator", 0.0, std::nullopt, {{"max_rad", 0.05}}),
                          spec("t2", "actuator.travel", "cavitator", 0.0, std::nullopt, {{"max_rad", 0.08}})},
                         1);
  std::array<double, 2> pos{0.0, 0.0};
  pos = a.constrain(0.0, kT, {0.5, -0.2}, pos);
  EXPECT_DOUBLE_EQ(pos[0], 1.0 * kT);  // one step of the reduced rate
  EXPECT_DOUBLE_EQ(pos[1], -0.05);     // the smaller travel of the two faults
  for (int k = 1; k < 10; ++k) pos = a.constrain(k * kT, kT, {0.5, 0.2}, pos);
  EXPECT_NEAR(pos[0], 10 * kT, 1e-15);
  EXPECT_DOUBLE_EQ(pos[1], 0.05);
  const auto f = a.channel(0, 0.0, 0.0);
  EXPECT_DOUBLE_EQ(*f.rate_max_rad_s, 1.0);
  EXPECT_FALSE(f.travel_max_rad);
}

TEST(ActuatorFaults, NonFiniteCommandHoldsThePosition) {
  ActuatorFaultApplier a({}, 1);
  const auto pos = a.constrain(0.0, kT, {std::nan(""), 0.1}, {0.07, 0.0});
  EXPECT_DOUBLE_EQ(pos[0], 0.07);
}

TEST(ActuatorFaults, CanTransmitFailureFailsTheGivenFractionOfFramesDeterministically) {
  auto run = [](uint64_t seed) {
    ActuatorFaultApplier a({spec("c", "actuator.can_tx_failure", "can", 1.0, 1.0, {{"probability", 0.4}})}, seed);
    std::vector<bool> fails;
    for (int k = 0; k < 375; ++k) fails.push_back(a.canTransmitFails(k * kT));  // 0 .. 3 s
    return fails;
  };
  const auto f = run(3);
  EXPECT_EQ(f, run(3));
  EXPECT_NE(f, run(4));
  int in = 0, out = 0;
  for (int k = 0; k < 375; ++k) (k * kT >= 1.0 - 1e-9 && k * kT < 2.0 - 1e-9 ? in : out) += f[k];
  EXPECT_EQ(out, 0);
  EXPECT_NEAR(in, 0.4 * 125, 5 * std::sqrt(125 * 0.24));  // Binomial(125, 0.4), 5 sd
  ActuatorFaultApplier all({spec("c", "actuator.can_tx_failure", "can", 0.0)}, 1);
  EXPECT_TRUE(all.canFaultActive(0.5));
  for (int k = 0; k < 20; ++k) EXPECT_TRUE(all.canTransmitFails(k * kT));  // default probability 1
}

TEST(PlantFaults, RadiusStepAndRampChangeTheCavityRadiusFactor) {
  PlantFaultApplier p({spec("s", "plant.radius_step", "plant", 1.0, 1.0, {{"factor", 0.8}}),
                       spec("r", "plant.radius_ramp", "plant", 3.0, std::nullopt, {{"factor", 1.2}, {"ramp_s", 2.0}})},
                      75.0);
  EXPECT_DOUBLE_EQ(p.at(0.5).radius_factor, 1.0);
  EXPECT_DOUBLE_EQ(p.at(1.5).radius_factor, 0.8);
  EXPECT_DOUBLE_EQ(p.at(2.5).radius_factor, 1.0);
  EXPECT_DOUBLE_EQ(p.at(3.0).radius_factor, 1.0);
  EXPECT_NEAR(p.at(4.0).radius_factor, 1.1, 1e-12);  // half way
  EXPECT_NEAR(p.at(9.0).radius_factor, 1.2, 1e-12);  // then holds
}

TEST(PlantFaults, SpeedChangeAndForcePulse) {
  PlantFaultApplier p(
      {spec("v", "plant.speed", "plant", 1.0, std::nullopt, {{"speed_m_s", 60.0}, {"ramp_s", 1.0}}),
       spec("f", "plant.force_pulse", "plant", 0.5, std::nullopt, {{"force_n", 300.0}, {"moment_nm", -20.0}})},
      75.0);
  EXPECT_FALSE(p.at(0.9).speed_m_s);
  EXPECT_DOUBLE_EQ(*p.at(1.5).speed_m_s, 67.5);
  EXPECT_DOUBLE_EQ(*p.at(3.0).speed_m_s, 60.0);
  EXPECT_DOUBLE_EQ(p.at(0.52).force_n, 300.0);  // default pulse length 0.05 s
  EXPECT_DOUBLE_EQ(p.at(0.52).moment_nm, -20.0);
  EXPECT_DOUBLE_EQ(p.at(0.56).force_n, 0.0);
}

TEST(ProcessFaults, KillAndPauseBecomeSupervisorActionsAndEndWithRestartAndResume) {
  ProcessFaultApplier p({spec("k", "process.kill", "mpc", 1.0, 0.5),
                         spec("p", "process.pause", "sensor-emulator", 2.0, 0.25), spec("x", "sensor.bias", "z", 0.0)});
  EXPECT_EQ(p.schedule().faults().size(), 2u);
  EXPECT_TRUE(p.step(0.9).empty());
  std::vector<FaultEvent> ev;
  auto a = p.step(1.0, &ev);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].action, ProcessAction::kKill);
  EXPECT_EQ(a[0].service, "mpc");
  EXPECT_EQ(a[0].signal, SIGKILL);
  EXPECT_EQ(ev.size(), 1u);
  EXPECT_TRUE(p.isDown("mpc", 1.2));
  a = p.step(1.5);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].action, ProcessAction::kRestart);
  EXPECT_FALSE(p.isDown("mpc", 1.5));
  a = p.step(2.3);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].action, ProcessAction::kPause);
  EXPECT_EQ(a[0].signal, SIGSTOP);
  EXPECT_EQ(a[1].action, ProcessAction::kResume);
  EXPECT_EQ(a[1].signal, SIGCONT);
  EXPECT_EQ(a[1].service, "sensor-emulator");
}

TEST(ProcessFaults, LiveKillWithoutDurationLastsUntilCleared) {
  ProcessFaultApplier p({});
  FaultCommand kill;
  kill.spec = spec("live-k", "kill", "actuator-gateway", 0.0, std::nullopt, {{"signal", 15}});
  EXPECT_EQ(p.handle(kill, 4.0).status, CommandResult::Status::kAccepted);
  auto a = p.step(4.0);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].signal, SIGTERM);
  EXPECT_TRUE(p.step(100.0).empty());
  FaultCommand clear;
  clear.action = FaultCommand::Action::kClear;
  EXPECT_EQ(p.handle(clear, 100.0).status, CommandResult::Status::kAccepted);
  a = p.step(100.008);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].action, ProcessAction::kRestart);
}

TEST(ComputeFaults, ExtraMpcDelayAddsUpWhileActive) {
  ComputeFaultApplier c({spec("a", "compute.mpc_delay", "mpc", 1.0, 1.0, {{"delay_s", 0.004}}),
                         spec("b", "compute.mpc_delay", "mpc", 1.5, 1.0)});
  EXPECT_DOUBLE_EQ(c.extraDelay_s(0.5), 0.0);
  EXPECT_DOUBLE_EQ(c.extraDelay_s(1.2), 0.004);
  EXPECT_DOUBLE_EQ(c.extraDelay_s(1.7), 0.009);  // + default 5 ms
  EXPECT_DOUBLE_EQ(c.extraDelay_s(2.2), 0.005);
}
