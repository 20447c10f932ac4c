// In-process closed loop (scv_model's nonlinear VehiclePlant + lmi-fcv N = 3, no DDS) on the 1 m
// depth step: the depth settles in the 2 % band, every step is solved (no fallback), no NaN.
#include <gtest/gtest.h>

#include <cmath>

#include "lmi_test_model.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/model/plant.hpp"

using namespace scv::control;

TEST(LmiClosedLoop, LmiFcvSettlesTheOneMetreStep) {
  const scv::model::VehicleParams params =
      scv::model::loadVehicleParams(std::string(SCV_CONFIG_DIR) + "/vehicle.yaml");
  const ControllerContext ctx = testgen::designContext();
  LmiControllerConfig cfg;
  cfg.horizon = 3;
  cfg.time_budget_ms = 0.0;  // the result must not depend on the load of the test machine
  LmiController c(LmiController::Kind::kFcv, ctx, cfg);
  scv::model::VehiclePlant plant(params);
  const int substeps = static_cast<int>(std::lround(0.008 / plant.dt()));
  ASSERT_NEAR(substeps * plant.dt(), 0.008, 1e-12);
  const double z_ref = 1.0, band = 0.02;
  const int steps = 125;  // 1 s
  double last_outside = 0.0;
  int fallbacks = 0;
  std::string statuses;
  for (int k = 0; k < steps; ++k) {
    ControlInput in;
    in.step = k;
    in.t = k * 0.008;
    in.x = plant.state();
    in.x_ref << z_ref, 0.0, 0.0, 0.0;
    const ControlOutput out = c.step(in);
    ASSERT_TRUE(out.u.allFinite()) << "step " << k;
    if (out.status == ControllerStatus::kFallback || out.status == ControllerStatus::kTimeout) {
      ++fallbacks;
      statuses += " step " + std::to_string(k) + ": " + scv::sdp::toString(c.lastResult().status);
    }
    for (int s = 0; s < substeps; ++s) plant.step(out.u);
    ASSERT_TRUE(plant.state().allFinite()) << "step " << k;
    if (std::fabs(plant.state()[0] - z_ref) > band * z_ref) last_outside = (k + 1) * 0.008;
  }
  EXPECT_EQ(fallbacks, 0) << statuses;
  EXPECT_LT(last_outside, 0.9) << "still outside the 2 % band at t = " << last_outside << " s";
  EXPECT_NEAR(plant.state()[0], z_ref, band * z_ref);
}
