// The saturation-aware baseline (mpc.baseline.saturation): when it is on, its commands stay within
// the context's travel and rate limits, the clipped command is what it remembers, and with it off
// (or without limits) it is the unconstrained LQR law, unchanged.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <random>

#include "scv/common/config.hpp"
#include "scv/control/baseline.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/params.hpp"

using Eigen::Vector2d;
using Eigen::Vector4d;
using scv::control::BaselineConfig;
using scv::control::BaselineController;
using scv::control::ControlInput;
using scv::control::ControllerContext;
using scv::control::ControllerStatus;

namespace {
ControllerContext context(bool limits, double time_constant_s = 0.0) {
  const scv::model::VehicleParams p;
  ControllerContext ctx;
  ctx.model = scv::model::discretize(scv::model::buildLpvModel(p), 0.008, "zoh");
  ctx.V = p.V;
  for (auto& c : ctx.limits.channel) {
    c.travel_limit = limits;
    c.rate_limit = limits;
    c.travel_min_rad = -0.5;
    c.travel_max_rad = 0.5;
    c.rate_max_rad_s = 10.0;
    c.time_constant_s = time_constant_s;
  }
  return ctx;
}
ControlInput input(long k, const Vector4d& x, const Vector4d& r) {
  ControlInput in;
  in.step = k;
  in.t = 0.008 * k;
  in.x = x;
  in.x_ref = r;
  return in;
}
BaselineConfig withSaturation(BaselineConfig::Saturation s) {
  BaselineConfig c;
  c.saturation = s;
  return c;
}
}  // namespace

TEST(BaselineSaturation, AutoFollowsTheContextsLimits) {
  const BaselineController free(context(false)), limited(context(true));
  EXPECT_FALSE(free.saturationAware());
  EXPECT_EQ(free.gain().cols(), 16);
  EXPECT_TRUE(limited.saturationAware());
  EXPECT_EQ(limited.gain().cols(), 20);  // + servo position and previous command
  // one limit on one channel is enough
  ControllerContext one = context(false);
  one.limits.channel[1].rate_limit = true;
  EXPECT_TRUE(BaselineController(one).saturationAware());
  EXPECT_TRUE(BaselineController(context(false), withSaturation(BaselineConfig::Saturation::kOn)).saturationAware());
  EXPECT_FALSE(BaselineController(context(true), withSaturation(BaselineConfig::Saturation::kOff)).saturationAware());
}

TEST(BaselineSaturation, OffWithLimitsIsTheUnconstrainedLaw) {
  BaselineController off(context(true), withSaturation(BaselineConfig::Saturation::kOff));
  BaselineController plain(context(false));
  EXPECT_EQ(off.gain(), plain.gain());
  for (long k = 0; k < 8; ++k) {
    const Vector4d x(0.02 * k, 0.3, -0.01 * k, 0.1);
    const auto a = off.step(input(k, x, Vector4d(1, 0, 0, 0)));
    const auto b = plain.step(input(k, x, Vector4d(1, 0, 0, 0)));
    EXPECT_EQ(a.u, b.u) << k;  // bit for bit: the old behaviour
    EXPECT_EQ(a.status, b.status);
  }
  // and that law leaves the limits on a 1 m error (so the bounds test below is not vacuous)
  BaselineController probe(context(false));
  const auto u = probe.step(input(0, Vector4d::Zero(), Vector4d(1, 0, 0, 0))).u;
  EXPECT_GT(std::abs(u[0] - context(false).model.u_trim[0]), 0.08);
}

TEST(BaselineSaturation, CommandsStayWithinTravelAndRate) {
  for (double tc : {0.0, 0.008}) {
    const ControllerContext ctx = context(true, tc);
    BaselineController c(ctx);
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> big(-3.0, 3.0);
    Vector2d prev = ctx.model.u_trim;  // the actuator starts at trim
    double max_rate = 0.0, max_abs = 0.0;
    for (long k = 0; k < 400; ++k) {
      // wild states and references: the unconstrained law would ask for radians per step
      const Vector4d x(big(rng), 10 * big(rng), big(rng), 20 * big(rng));
      const Vector4d r(k % 50 < 25 ? 2.0 : -2.0, 0, 0, 0);
      const auto out = c.step(input(k, x, r));
      ASSERT_TRUE(out.u.allFinite());
      for (int i = 0; i < 2; ++i) {
        EXPECT_GE(out.u[i], -0.5) << k;
        EXPECT_LE(out.u[i], 0.5) << k;
        const double rate = std::abs(out.u[i] - prev[i]) / 0.008;
        EXPECT_LE(rate, 10.0 * (1 + 1e-12)) << k << " channel " << i;
        max_rate = std::max(max_rate, rate);
        max_abs = std::max(max_abs, std::abs(out.u[i]));
      }
      prev = out.u;
    }
    // the bounds were reached (the clip acted)
    EXPECT_GT(max_rate, 9.99);
    EXPECT_EQ(max_abs, 0.5);
  }
}

TEST(BaselineSaturation, TheClippedCommandIsRemembered) {
  // Rate clipping from trim: on a 1 m error the first commands move at exactly the rate bound,
  // each from the previous clipped one (not from the unconstrained value).
  const ControllerContext ctx = context(true);
  BaselineController c(ctx);
  Vector2d prev = ctx.model.u_trim;
  const auto u0 = c.step(input(0, Vector4d::Zero(), Vector4d(1, 0, 0, 0))).u;
  EXPECT_NEAR(std::abs(u0[0] - prev[0]), 10.0 * 0.008, 1e-15);
  prev = u0;
  const auto u1 = c.step(input(1, Vector4d::Zero(), Vector4d(1, 0, 0, 0))).u;
  EXPECT_NEAR(std::abs(u1[0] - prev[0]), 10.0 * 0.008, 1e-15);
  // a rejected sample holds the clipped command
  const auto held = c.step(input(2, Vector4d(NAN, 0, 0, 0), Vector4d(1, 0, 0, 0)));
  EXPECT_EQ(held.status, ControllerStatus::kInvalidInput);
  EXPECT_EQ(held.u, u1);
  // reset starts from trim again
  c.reset();
  EXPECT_EQ(c.step(input(0, Vector4d::Zero(), Vector4d(1, 0, 0, 0))).u, u0);
}

TEST(BaselineSaturation, AtTheReferenceTheCommandIsTrim) {
  BaselineController c(context(true, 0.008));
  const Vector4d x(0.4, 0, 0, 0);
  for (long k = 0; k < 6; ++k) EXPECT_LT((c.step(input(k, x, x)).u - context(true).model.u_trim).norm(), 1e-15);
}

TEST(BaselineSaturation, ConfigKeysAreValidatedWithKeyAndLine) {
  const BaselineConfig c = scv::control::parseBaselineConfig(
      YAML::Load("baseline:\n  saturation: off\n  rate_weights: [5, 7]\n  saturation_q_weights: [2, 0, 3, 0]\n"),
      "s.yaml");
  EXPECT_EQ(c.saturation, BaselineConfig::Saturation::kOff);
  EXPECT_EQ(c.rate_weights, Vector2d(5, 7));
  EXPECT_EQ(c.saturation_q_weights, Vector4d(2, 0, 3, 0));
  EXPECT_EQ(scv::control::parseBaselineConfig(YAML::Load("baseline: {saturation: on}"), "s.yaml").saturation,
            BaselineConfig::Saturation::kOn);
  EXPECT_EQ(scv::control::parseBaselineConfig(YAML::Load("controller: baseline"), "s.yaml").saturation,
            BaselineConfig::Saturation::kAuto);
  const std::pair<const char*, const char*> bad[] = {
      {"baseline:\n  saturation: maybe\n", "mpc.baseline.saturation"},
      {"baseline:\n  rate_weights: [1, 0]\n", "mpc.baseline.rate_weights"},
      {"baseline:\n  saturation_q_weights: [0, 1, 1, 1]\n", "mpc.baseline.saturation_q_weights"}};
  for (const auto& [text, key] : bad) {
    try {
      scv::control::parseBaselineConfig(YAML::Load(text), "s.yaml");
      FAIL() << text;
    } catch (const scv::common::ConfigError& e) {
      EXPECT_EQ(e.key, key);
      EXPECT_EQ(e.line, 2);
      EXPECT_EQ(e.file, "s.yaml");
    }
  }
}
