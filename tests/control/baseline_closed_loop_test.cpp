// The saturation-aware baseline in the in-process closed loop (nonlinear plant, the bench's
// actuator model) on config/scenarios/hil-step.yaml (travel +/-0.5 rad, 10 rad/s, 8 ms lag): every
// command within the bounds, the actuator never clips, and the step settles, also for the 0.05 m
// step and the +/-20 % cavity; with the saturation awareness switched off the loop diverges.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"

namespace {
struct Figures {
  scv::hil::RunSummary summary;
  bool within = true;
  long clipped_ticks = 0;  // the actuator model clipped travel or rate
  double max_abs_u = 0.0;
};

Figures run(const std::string& file, const std::vector<std::string>& sets) {
  const auto s = scv::hil::loadScenario(std::string(SCV_CONFIG_DIR) + "/scenarios/" + file, sets);
  scv::hil::InProcessLoop loop(s);
  Figures f;
  Eigen::Vector2d prev = scv::hil::controllerContext(s).model.u_trim;
  loop.run([&](const scv::hil::TickRecord& r) {
    for (int c = 0; c < 2; ++c)
      if (r.actuator.travel_saturated[c] || r.actuator.rate_saturated[c]) {
        ++f.clipped_ticks;
        break;
      }
    if (!r.control_step) return;
    for (int c = 0; c < 2; ++c) {
      const auto& a = s.actuator.channel[static_cast<std::size_t>(c)];
      const double u = r.command.u[c];
      f.max_abs_u = std::max(f.max_abs_u, std::abs(u));
      if (u < a.travel_min_rad || u > a.travel_max_rad ||
          std::abs(u - prev[c]) / s.control_period_s > a.rate_max_rad_s * (1 + 1e-9))
        f.within = false;
    }
    prev = r.command.u;
  });
  f.summary = loop.summary();
  std::printf("%s %s: settling %.3f s, overshoot %.2f %%, peak planing force %.0f N, max |u| %.3f rad\n", file.c_str(),
              sets.empty() ? "" : sets.back().c_str(), f.summary.settling_time_s.value_or(-1),
              f.summary.overshoot_pct.value_or(-1), f.summary.peak_planing_force_N, f.max_abs_u);
  return f;
}
}  // namespace

TEST(BaselineClosedLoop, HilStepSettlesWithinTheLimits) {
  for (const std::vector<std::string>& sets :
       std::vector<std::vector<std::string>>{{},
                                             {"reference.amplitude_m=0.05"},
                                             {"vehicle.cavity.radius_factor=0.8"},
                                             {"vehicle.cavity.radius_factor=1.2"},
                                             {"reference.amplitude_m=-1"}}) {
    const Figures f = run("hil-step.yaml", sets);
    ASSERT_TRUE(f.summary.settling_time_s.has_value()) << (sets.empty() ? "nominal" : sets[0]);
    EXPECT_LT(*f.summary.settling_time_s, 0.8);
    EXPECT_LT(*f.summary.overshoot_pct, 10.0);
    EXPECT_TRUE(f.within);
    EXPECT_EQ(f.clipped_ticks, 0);  // the servo can follow every command
    EXPECT_EQ(f.summary.status_counts.at("invalid_input"), 0);
  }
}

TEST(BaselineClosedLoop, WithoutSaturationAwarenessTheLimitedLoopDiverges) {
  const Figures f = run("hil-step.yaml", {"mpc.baseline.saturation=off"});
  EXPECT_FALSE(f.summary.settling_time_s.has_value());
  EXPECT_GT(f.clipped_ticks, 10);
  EXPECT_GT(f.summary.peak_planing_force_N, 1e4);
}

TEST(BaselineClosedLoop, HilSineTracksWithinTheLimits) {
  const Figures f = run("hil-sine-2pi.yaml", {});
  EXPECT_TRUE(f.within);
  EXPECT_EQ(f.clipped_ticks, 0);
  ASSERT_TRUE(f.summary.rms_depth_error_m.has_value());
  EXPECT_LT(*f.summary.rms_depth_error_m, 0.8);  // a lagging but bounded tracking (the reference's rms is 0.71 m)
}
