// The servo model against closed-form responses.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>

#include "scv/can/frame.hpp"
#include "scv/can/servo_model.hpp"

using namespace scv::can;

TEST(ServoModel, LagMatchesTheFirstOrderStepResponse) {
  ServoConfig c;
  c.time_constant_s = 0.02;
  c.rate_limit_rad_s = 0;
  c.travel_rad = 0;
  ServoModel m(c);
  const double dt = 0.008;
  for (int k = 1; k <= 50; ++k) {
    const ServoOutput o = m.step(dt, Eigen::Vector2d(0.1, -0.05));
    // Exact for a held command: p(t) = c (1 - exp(-t / tau)).
    EXPECT_NEAR(o.position[0], 0.1 * (1 - std::exp(-k * dt / 0.02)), 1e-14);
    EXPECT_NEAR(o.position[1], -0.05 * (1 - std::exp(-k * dt / 0.02)), 1e-14);
    EXPECT_FALSE(o.rate_limited[0] || o.travel_limited[0]);
  }
}

TEST(ServoModel, RateLimitGivesARampThenTheLagTakesOver) {
  ServoConfig c;
  c.time_constant_s = 0.0;  // no lag: the rate limit alone
  c.rate_limit_rad_s = 2.0;
  c.travel_rad = 0;
  ServoModel m(c);
  for (int k = 1; k <= 6; ++k) {
    const ServoOutput o = m.step(0.008, Eigen::Vector2d(0.1, 0));
    EXPECT_NEAR(o.position[0], std::min(0.1, 2.0 * 0.008 * k), 1e-15);
    EXPECT_EQ(o.rate_limited[0], 2.0 * 0.008 * k < 0.1) << k;
    EXPECT_FALSE(o.rate_limited[1]);
  }
}

TEST(ServoModel, TravelClampsCommandAndPosition) {
  ServoConfig c;
  c.time_constant_s = 0;
  c.rate_limit_rad_s = 0;
  c.travel_rad = 0.3;
  ServoModel m(c);
  const ServoOutput o = m.step(0.008, Eigen::Vector2d(0.5, -0.7));
  EXPECT_DOUBLE_EQ(o.position[0], 0.3);
  EXPECT_DOUBLE_EQ(o.position[1], -0.3);
  EXPECT_TRUE(o.travel_limited[0] && o.travel_limited[1]);
}

TEST(ServoConfigParse, KeysAndErrors) {
  const ServoConfig c = parseServoConfig(YAML::Load("{time_constant_s: 0.01, travel_rad: 0.4}"), "s.yaml");
  EXPECT_DOUBLE_EQ(c.time_constant_s, 0.01);
  EXPECT_DOUBLE_EQ(c.travel_rad, 0.4);
  EXPECT_THROW(parseServoConfig(YAML::Load("{tau: 0.01}"), "s.yaml"), CanConfigError);
  EXPECT_THROW(parseServoConfig(YAML::Load("{travel_rad: -1}"), "s.yaml"), CanConfigError);
  EXPECT_THROW(parseServoConfig(YAML::Load("{period_s: 0}"), "s.yaml"), CanConfigError);
}
