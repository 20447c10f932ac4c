// The mpc's one-step prediction (scv/faults/one_step_prediction.hpp) and the residual monitor
// with its default thresholds (docs/faults.md "Detection and fail-safe"):
//  - inside the cavity the prediction equals the nonlinear plant (scv_model's DDE RK4
//    integration, an independent computation) to integration accuracy;
//  - the fault-free residual envelope of step.yaml (the in-process golden loop) stays below the
//    default thresholds, so a fault-free run raises no residual alarm;
//  - an external force pulse of the default size (plant.force_pulse, 200 N for 0.05 s) makes the
//    residual exceed its threshold long enough to be reported.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "scv/faults/detectors.hpp"
#include "scv/faults/one_step_prediction.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/plant.hpp"

using scv::faults::OneStepPrediction;
using scv::faults::toArray;

namespace {

const std::string kStep = std::string(SCV_SOURCE_DIR) + "/config/scenarios/step.yaml";

struct Envelope {
  std::array<double, 4> max_abs{};  // per channel, over the run
  std::vector<scv::faults::Detection> detections;
  long predicted = 0;
};

// Runs a scenario through the in-process loop and feeds the mpc's residual monitor exactly as the
// service does: the estimate of each control step (the sensor reading) and the command computed
// at it.
// trusted_only: compare only where the prediction is trusted (inside the cavity at both ends), as
// the service does; false: every prediction, to measure the model's mismatch in wall contacts.
Envelope residualEnvelope(const std::string& scenario, const std::vector<std::string>& sets = {},
                          bool trusted_only = true) {
  const scv::hil::Scenario s = scv::hil::loadScenario(scenario, sets);
  scv::hil::InProcessLoop loop(s);
  OneStepPrediction prediction(s.vehicle_params, s.control_period_s, scv::hil::controllerContext(s).model.d);
  scv::faults::ResidualMonitor monitor;
  Envelope e;
  loop.run([&](const scv::hil::TickRecord& r) {
    if (!r.control_step) return;
    const scv::model::Vec4 x = scv::hil::stateFromReading(r.sensor);
    if (auto p =
            trusted_only ? prediction.predictionFor(r.control_index) : prediction.anyPredictionFor(r.control_index)) {
      ++e.predicted;
      for (int c = 0; c < 4; ++c) e.max_abs[c] = std::max(e.max_abs[c], std::abs(x[c] - (*p)[c]));
      if (auto d = monitor.update(r.t, toArray(x), toArray(*p))) e.detections.push_back(*d);
    }
    prediction.record(r.control_index, x, r.command.u);
  });
  std::printf("residual envelope %s: z %.3g m, w %.3g m/s, theta %.3g rad, q %.3g rad/s (%ld predictions)\n",
              (scenario + (sets.empty() ? "" : " " + sets.back())).c_str(), e.max_abs[0], e.max_abs[1], e.max_abs[2],
              e.max_abs[3], e.predicted);
  return e;
}

}  // namespace

TEST(OneStepPrediction, EqualsTheNonlinearPlantInsideTheCavity) {
  const scv::hil::Scenario s = scv::hil::loadScenario(kStep);
  const auto model = scv::hil::controllerContext(s).model;
  OneStepPrediction prediction(s.vehicle_params, model.T, model.d);
  // a small disturbance from trim that stays inside the cavity for the steps compared
  scv::model::VehiclePlant plant(s.vehicle_params, scv::model::Vec4(0.0, 0.05, 0.0, 0.1));
  const long substeps = std::lround(model.T / plant.dt());
  ASSERT_NEAR(substeps * plant.dt(), model.T, 1e-12);
  int compared = 0;
  for (long k = 0; k < 12; ++k) {
    const scv::model::Vec4 x = plant.state();
    ASSERT_EQ(plant.lastPlaning().contact, scv::model::Contact::kInside) << "step " << k;
    if (auto p = prediction.predictionFor(k)) {
      ++compared;
      // RK4 over 8 ms in steps of dt: the local error is far below these (1e-9 of the values)
      EXPECT_NEAR((*p)[0], x[0], 1e-9) << "z at step " << k;
      EXPECT_NEAR((*p)[1], x[1], 1e-8) << "w at step " << k;
      EXPECT_NEAR((*p)[2], x[2], 1e-9) << "theta at step " << k;
      EXPECT_NEAR((*p)[3], x[3], 1e-8) << "q at step " << k;
    }
    const scv::model::Vec2 u = model.u_trim + scv::model::Vec2(0.002 * std::sin(0.7 * k), -0.001 * k);
    prediction.record(k, x, u);
    for (long i = 0; i < substeps; ++i) plant.step(u);
  }
  EXPECT_EQ(compared, 12 - model.d - 1);  // steps 0..d build the history
}

TEST(OneStepPrediction, ASkippedStepBreaksTheHistory) {
  const scv::hil::Scenario s = scv::hil::loadScenario(kStep);
  const auto model = scv::hil::controllerContext(s).model;
  OneStepPrediction prediction(s.vehicle_params, model.T, model.d);
  const scv::model::Vec4 x = scv::model::Vec4::Zero();
  for (long k = 0; k <= model.d; ++k) prediction.record(k, x, model.u_trim);
  ASSERT_TRUE(prediction.predictionFor(model.d + 1).has_value());
  EXPECT_FALSE(prediction.predictionFor(model.d + 2).has_value());
  // at trim, at rest, x^ = x: the trim cancels gravity
  EXPECT_LT(prediction.predictionFor(model.d + 1)->cwiseAbs().maxCoeff(), 1e-12);
  prediction.record(model.d + 2, x, model.u_trim);  // step d + 1 skipped
  EXPECT_FALSE(prediction.predictionFor(model.d + 3).has_value());
}

// The measured envelope is written in docs/faults.md; the thresholds must stay above it.
TEST(ResidualEnvelope, FaultFreeStepRaisesNoResidualAlarm) {
  const Envelope e = residualEnvelope(kStep);
  EXPECT_GT(e.predicted, 100);
  EXPECT_TRUE(e.detections.empty()) << e.detections.front().reaction;
  const scv::faults::ResidualMonitorConfig defaults;
  for (int c = 0; c < 4; ++c) EXPECT_LT(e.max_abs[c], defaults.threshold[c]) << "channel " << c;
}

TEST(ResidualEnvelope, FaultFreeSineRaisesNoResidualAlarm) {
  const Envelope sine = residualEnvelope(std::string(SCV_SOURCE_DIR) + "/config/scenarios/sine-2pi.yaml");
  EXPECT_TRUE(sine.detections.empty()) << sine.detections.front().reaction;
  EXPECT_LT(sine.max_abs[1], 1e-6);  // no wall contact: the model is exact up to RK4 error
}

// The sfc controller rides the cavity wall and lmi-fcv's limit-free 1 m step hits it hard: in
// contact the LPV model frozen over T is far outside its one-step accuracy (measured here, so the
// doc's numbers stay true), which is why the service compares only trusted (in-cavity) predictions.
// With that rule the paper's controllers raise no alarm on a fault-free step.
TEST(ResidualEnvelope, WallContactsAreOutsideTheModelAndAreNotCompared) {
  const scv::faults::ResidualMonitorConfig defaults;
  const Envelope sfc_all = residualEnvelope(kStep, {"mpc.controller=sfc"}, false);
  EXPECT_FALSE(sfc_all.detections.empty());
  EXPECT_GT(sfc_all.max_abs[1], 0.5);
  const Envelope sfc = residualEnvelope(kStep, {"mpc.controller=sfc"});
  EXPECT_GT(sfc.predicted, 50);  // most steps are still compared
  EXPECT_TRUE(sfc.detections.empty()) << sfc.detections.front().reaction;
  const Envelope fcv = residualEnvelope(kStep, {"mpc.controller=lmi-fcv", "mpc.horizon=3"});
  EXPECT_GT(fcv.predicted, 50);
  EXPECT_TRUE(fcv.detections.empty()) << fcv.detections.front().reaction;
  for (int c = 0; c < 4; ++c) {
    EXPECT_LT(sfc.max_abs[c], defaults.threshold[c]) << "sfc channel " << c;
    EXPECT_LT(fcv.max_abs[c], defaults.threshold[c]) << "lmi-fcv channel " << c;
  }
}

// plant.force_pulse with its defaults (200 N at the centre of mass for 0.05 s) on the vehicle at
// trim: the residual exceeds the default threshold on every step of the pulse, so the monitor
// (3 consecutive steps) reports it while the pulse lasts.
TEST(ResidualEnvelope, DefaultForcePulseExceedsTheDefaultThreshold) {
  const scv::hil::Scenario s = scv::hil::loadScenario(kStep);
  const auto model = scv::hil::controllerContext(s).model;
  OneStepPrediction prediction(s.vehicle_params, model.T, model.d);
  scv::faults::ResidualMonitor monitor;
  scv::model::VehiclePlant plant(s.vehicle_params);
  const long substeps = std::lround(model.T / plant.dt());
  std::optional<scv::faults::Detection> detected;
  std::array<double, 4> peak{};
  for (long k = 0; k < 20; ++k) {
    const double t = k * model.T;
    const scv::model::Vec4 x = plant.state();
    if (auto p = prediction.predictionFor(k)) {
      for (int c = 0; c < 4; ++c) peak[c] = std::max(peak[c], std::abs(x[c] - (*p)[c]));
      if (auto d = monitor.update(t, toArray(x), toArray(*p)); d && !detected) detected = d;
    }
    prediction.record(k, x, model.u_trim);
    scv::model::ExternalLoad load;
    if (k >= 8 && k < 8 + 6) load.force_N = 200.0;  // 6 steps = 0.048 s
    plant.setExternalLoad(load);
    for (long i = 0; i < substeps; ++i) plant.step(model.u_trim);
  }
  std::printf("force pulse 200 N residual peak: z %.3g w %.3g theta %.3g q %.3g\n", peak[0], peak[1], peak[2], peak[3]);
  ASSERT_TRUE(detected.has_value());
  EXPECT_GE(detected->t_s, 9 * model.T - 1e-12);
  EXPECT_LE(detected->t_s, 14 * model.T + 1e-12);
}
