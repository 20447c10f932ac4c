// lmpc in the in-process closed loop (nonlinear plant, the bench's actuator model) on the 1 m step
// with the documented actuator limits on: every command within travel and rate, and the step settles.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "scv/control/lmpc.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"

namespace {
const std::vector<std::string> kLimitsOn = {"actuator.fin.travel_limit=true", "actuator.fin.rate_limit=true",
                                            "actuator.cavitator.travel_limit=true",
                                            "actuator.cavitator.rate_limit=true", "mpc.controller=lmpc"};

struct LoopFigures {
  scv::hil::RunSummary summary;
  double max_abs_u = 0.0, max_rate = 0.0;  // over the commands (absolute deflection, rad; rad/s)
  bool within = true;
  std::string first_violation;
};

LoopFigures run(std::vector<std::string> sets) {
  const auto s = scv::hil::loadScenario(std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml", sets);
  scv::hil::InProcessLoop loop(s);
  const double T = s.control_period_s;
  LoopFigures f;
  Eigen::Vector2d prev = scv::hil::controllerContext(s).model.u_trim;  // the actuator starts at trim
  loop.run([&](const scv::hil::TickRecord& r) {
    if (!r.control_step) return;
    const Eigen::Vector2d u = r.command.u;
    for (int c = 0; c < 2; ++c) {
      const auto& a = s.actuator.channel[static_cast<std::size_t>(c)];
      const double rate = std::fabs(u[c] - prev[c]) / T;
      f.max_abs_u = std::max(f.max_abs_u, std::fabs(u[c]));
      f.max_rate = std::max(f.max_rate, rate);
      // 1e-9: the clip to the bounds is exact; only the rate's division by T rounds.
      const bool ok = (!a.travel_limit || (u[c] >= a.travel_min_rad && u[c] <= a.travel_max_rad)) &&
                      (!a.rate_limit || rate <= a.rate_max_rad_s * (1.0 + 1e-9));
      if (!ok && f.within) {
        f.within = false;
        f.first_violation = "t = " + std::to_string(r.t) + " channel " + std::to_string(c) +
                            " u = " + std::to_string(u[c]) + " rate = " + std::to_string(rate);
      }
    }
    prev = u;
  });
  f.summary = loop.summary();
  const auto& m = f.summary;
  std::printf(
      "settling %.3f s, overshoot %.2f %%, peak planing force %.0f N, %ld wall contacts, max |u| %.3f rad, max rate "
      "%.2f rad/s\n",
      m.settling_time_s.value_or(-1.0), m.overshoot_pct.value_or(-1.0), m.peak_planing_force_N, m.wall_contacts,
      f.max_abs_u, f.max_rate);
  return f;
}
}  // namespace

// The independent implementation (the yardstick) settles the nominal step in 0.37 s. Ours takes
// the travel range as absolute deflections (the trim is part of it: the fin has 0.40 rad above
// trim, not 0.5); with the range centred on the trim instead it settles in 0.36 s, so the yardstick
// most likely bounded the deviation. +-0.05 s (6 control steps) admits that difference and no
// different controller (the horizon-25 MPC without the Riccati terminal weight: 0.44 s).
TEST(LmpcClosedLoop, StaysWithinTravelAndRateAndSettlesTheStep) {
  const LoopFigures f = run(kLimitsOn);
  EXPECT_TRUE(f.within) << f.first_violation;
  EXPECT_LE(f.max_abs_u, 0.5);
  EXPECT_LE(f.max_rate, 10.0 * (1.0 + 1e-9));
  ASSERT_TRUE(f.summary.settling_time_s.has_value());
  EXPECT_NEAR(*f.summary.settling_time_s, 0.37, 0.05);
  EXPECT_EQ(f.summary.status_counts.at("fallback"), 0);
  EXPECT_EQ(f.summary.status_counts.at("infeasible"), 0);
  EXPECT_EQ(f.summary.status_counts.at("timeout"), 0);  // virtual time: no budget
}

// A tighter rate (8 rad/s on both channels) is met too, and still settles (yardstick: 0.39 s; the
// same tolerance for the same reason).
TEST(LmpcClosedLoop, SlowerRateIsMet) {
  std::vector<std::string> sets = kLimitsOn;
  sets.push_back("actuator.fin.rate_max_rad_s=8");
  sets.push_back("actuator.cavitator.rate_max_rad_s=8");
  const LoopFigures f = run(sets);
  EXPECT_TRUE(f.within) << f.first_violation;
  EXPECT_LE(f.max_rate, 8.0 * (1.0 + 1e-9));
  ASSERT_TRUE(f.summary.settling_time_s.has_value());
  EXPECT_NEAR(*f.summary.settling_time_s, 0.39, 0.05);
}
