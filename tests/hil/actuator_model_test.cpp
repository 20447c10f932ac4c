#include <gtest/gtest.h>

#include <cmath>

#include "scv/hil/actuator_model.hpp"

using scv::hil::ActuatorChannelConfig;
using scv::hil::ActuatorConfig;
using scv::hil::ActuatorModel;
using scv::hil::ActuatorOutput;
using scv::hil::Vec2;

TEST(ActuatorModel, WithoutLimitsOrLagTheCommandIsApplied) {
  ActuatorModel a(ActuatorConfig{}, Vec2(0.1, -0.03));
  EXPECT_EQ(a.applied(), Vec2(0.1, -0.03));
  const ActuatorOutput o = a.step(0.008, Vec2(0.7, -0.9));
  EXPECT_EQ(o.applied, Vec2(0.7, -0.9));
  EXPECT_FALSE(o.travel_saturated[0] || o.travel_saturated[1] || o.rate_saturated[0] || o.rate_saturated[1]);
}

TEST(ActuatorModel, LagMatchesClosedFormFirstOrderResponse) {
  // y(t) = c + (y0 - c) exp(-t / tau) for a held command c; the discrete update is exact at the
  // grid points, so the only error is rounding (~1e-16 per step).
  const double tau = 0.02, dt = 0.001, y0 = 0.05, c = 0.2;
  ActuatorConfig cfg;
  cfg.channel[0].time_constant_s = tau;
  cfg.channel[1].time_constant_s = 2 * tau;
  ActuatorModel a(cfg, Vec2(y0, y0));
  for (int k = 1; k <= 200; ++k) {
    const ActuatorOutput o = a.step(dt, Vec2(c, c));
    const double t = k * dt;
    EXPECT_NEAR(o.applied[0], c + (y0 - c) * std::exp(-t / tau), 1e-14) << "k=" << k;
    EXPECT_NEAR(o.applied[1], c + (y0 - c) * std::exp(-t / (2 * tau)), 1e-14) << "k=" << k;
  }
  // Independent of the step size: one step of 0.05 s equals fifty of 0.001 s.
  ActuatorModel b(cfg, Vec2(y0, y0));
  EXPECT_NEAR(b.step(0.05, Vec2(c, c)).applied[0], c + (y0 - c) * std::exp(-0.05 / tau), 1e-15);
}

TEST(ActuatorModel, RateLimitGivesARampAndFlagsIt) {
  ActuatorConfig cfg;
  cfg.channel[0].rate_limit = true;
  cfg.channel[0].rate_max_rad_s = 5.0;  // 0.04 rad per 8 ms step
  ActuatorModel a(cfg);
  for (int k = 1; k <= 5; ++k) {
    const ActuatorOutput o = a.step(0.008, Vec2(0.18, 0.3));
    if (k <= 4) {
      EXPECT_NEAR(o.applied[0], 0.04 * k, 1e-15);
      EXPECT_TRUE(o.rate_saturated[0]);
    } else {
      EXPECT_NEAR(o.applied[0], 0.18, 1e-15);  // the last 0.02 is within the limit
      EXPECT_FALSE(o.rate_saturated[0]);
    }
    EXPECT_EQ(o.applied[1], 0.3);  // the other channel is unlimited
    EXPECT_FALSE(o.rate_saturated[1]);
  }
}

TEST(ActuatorModel, RateLimitActsOnTheLaggedMotion) {
  ActuatorConfig cfg;
  cfg.channel[0].rate_limit = true;
  cfg.channel[0].rate_max_rad_s = 1.0;
  cfg.channel[0].time_constant_s = 0.01;
  ActuatorModel a(cfg);
  const double dt = 0.008;
  // the lag would move (1 - e^-0.8) * 1 = 0.55 rad; the rate limit allows 0.008
  ActuatorOutput o = a.step(dt, Vec2(1.0, 0.0));
  EXPECT_NEAR(o.applied[0], 0.008, 1e-15);
  EXPECT_TRUE(o.rate_saturated[0]);
  // near the target the lag's move is smaller than the limit
  a.reset(Vec2(0.999, 0.0));
  o = a.step(dt, Vec2(1.0, 0.0));
  EXPECT_NEAR(o.applied[0], 1.0 - 0.001 * std::exp(-0.8), 1e-15);
  EXPECT_FALSE(o.rate_saturated[0]);
}

TEST(ActuatorModel, TravelLimitClampsAndFlags) {
  ActuatorConfig cfg;
  cfg.channel[1].travel_limit = true;
  cfg.channel[1].travel_min_rad = -0.2;
  cfg.channel[1].travel_max_rad = 0.25;
  ActuatorModel a(cfg);
  ActuatorOutput o = a.step(0.008, Vec2(1.0, 1.0));
  EXPECT_EQ(o.applied[1], 0.25);
  EXPECT_TRUE(o.travel_saturated[1]);
  EXPECT_EQ(o.applied[0], 1.0);
  EXPECT_FALSE(o.travel_saturated[0]);
  o = a.step(0.008, Vec2(0.0, -3.0));
  EXPECT_EQ(o.applied[1], -0.2);
  EXPECT_TRUE(o.travel_saturated[1]);
  o = a.step(0.008, Vec2(0.0, 0.1));
  EXPECT_EQ(o.applied[1], 0.1);
  EXPECT_FALSE(o.travel_saturated[1]);
}

TEST(ActuatorModel, RunTimeFaultsStuckAndReducedTravel) {
  ActuatorModel a(ActuatorConfig{}, Vec2(0.1, 0.2));
  ActuatorChannelConfig stuck;
  stuck.stuck = true;
  a.setChannelConfig(0, stuck);
  ActuatorOutput o = a.step(0.008, Vec2(0.5, 0.5));
  EXPECT_EQ(o.applied[0], 0.1);
  EXPECT_EQ(o.applied[1], 0.5);
  ActuatorChannelConfig reduced;
  reduced.travel_limit = true;
  reduced.travel_min_rad = -0.3;
  reduced.travel_max_rad = 0.3;
  a.setChannelConfig(1, reduced);
  o = a.step(0.008, Vec2(0.5, 0.5));
  EXPECT_EQ(o.applied[1], 0.3);
  EXPECT_TRUE(o.travel_saturated[1]);
}

TEST(ActuatorModel, NonFiniteCommandHoldsPosition) {
  ActuatorModel a(ActuatorConfig{}, Vec2(0.1, 0.2));
  const ActuatorOutput o = a.step(0.008, Vec2(std::nan(""), INFINITY));
  EXPECT_EQ(o.applied, Vec2(0.1, 0.2));
  EXPECT_TRUE(o.travel_saturated[0]);
  EXPECT_TRUE(o.travel_saturated[1]);
}

TEST(ActuatorModel, RejectsBadConfigAndStep) {
  ActuatorConfig cfg;
  cfg.channel[0].travel_min_rad = 0.5;
  cfg.channel[0].travel_max_rad = 0.1;
  EXPECT_THROW(ActuatorModel{cfg}, std::invalid_argument);
  cfg = ActuatorConfig{};
  cfg.channel[1].time_constant_s = -1;
  EXPECT_THROW(ActuatorModel{cfg}, std::invalid_argument);
  ActuatorModel a{ActuatorConfig{}};
  EXPECT_THROW(a.step(0.0, Vec2::Zero()), std::invalid_argument);
  EXPECT_THROW(a.step(NAN, Vec2::Zero()), std::invalid_argument);
}
