// In-process closed loop (scv_model's nonlinear plant + lmi-fcv N = 3, no DDS) on the 1 m depth
// step: the depth settles in the 2 % band and every step is solved or certified.
#include <gtest/gtest.h>

#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"

TEST(LmiClosedLoop, LmiFcvSettlesTheOneMetreStep) {
  // No time budget: the run must not depend on the load of the test machine.
  const scv::hil::Scenario s = scv::hil::loadScenario(std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml",
                                                      {"mpc.controller=lmi-fcv", "mpc.horizon=3",
                                                       "mpc.lmi.time_budget_ms=0"});
  scv::hil::InProcessLoop loop(s);
  bool all_finite = true;
  loop.run([&](const scv::hil::TickRecord& r) { all_finite = all_finite && r.command.u.allFinite(); });
  const scv::hil::RunSummary sum = loop.summary();
  EXPECT_TRUE(all_finite);
  ASSERT_TRUE(sum.settling_time_s.has_value()) << "did not settle in the 2 % band";
  EXPECT_LT(*sum.settling_time_s, 0.8);
  EXPECT_EQ(sum.status_counts.at("fallback"), 0);
  EXPECT_EQ(sum.status_counts.at("timeout"), 0);
}
