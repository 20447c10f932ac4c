// In-process closed loop (scv_model's nonlinear VehiclePlant + lmi-fcv N = 3, no DDS) on the 1 m
// depth step: the depth settles in the 2 % band, every step is solved (no fallback), no NaN.
#include <gtest/gtest.h>

#include <cmath>

#include "lmi_test_model.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/model/plant.hpp"

using namespace scv::control;

TEST(LmiClosedLoop, LmiFcvSettlesTheOneMetreStep) {
  const ControllerContext ctx = testgen::designContext();
  LmiController c(LmiController::Kind::kFcv, ctx, testgen::unbudgetedConfig());
  testgen::StepLoop loop;  // z_ref = 1 m
  ASSERT_NEAR(loop.substeps * loop.plant.dt(), 0.008, 1e-12);
  const double z_ref = 1.0, band = 0.02;
  const int steps = 125;  // 1 s
  double last_outside = 0.0;
  int fallbacks = 0;
  std::string statuses;
  for (int k = 0; k < steps; ++k) {
    const ControlOutput out = c.step(loop.input(k));
    ASSERT_TRUE(out.u.allFinite()) << "step " << k;
    if (out.status == ControllerStatus::kFallback || out.status == ControllerStatus::kTimeout) {
      ++fallbacks;
      statuses += " step " + std::to_string(k) + ": " + scv::sdp::toString(c.lastResult().status);
    }
    loop.advance(out.u);
    ASSERT_TRUE(loop.plant.state().allFinite()) << "step " << k;
    if (std::fabs(loop.plant.state()[0] - z_ref) > band * z_ref) last_outside = (k + 1) * 0.008;
  }
  EXPECT_EQ(fallbacks, 0) << statuses;
  EXPECT_LT(last_outside, 0.9) << "still outside the 2 % band at t = " << last_outside << " s";
  EXPECT_NEAR(loop.plant.state()[0], z_ref, band * z_ref);
}
