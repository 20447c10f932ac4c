#pragma once
// The mpc's structured model residual (docs/faults.md "Fault isolation"): the one-step prediction
// (one_step_prediction.hpp) and the ResidualMonitor on its residual, plus a sensor-step test that
// names the faulty channel.
//
// Why a test at the onset: the prediction of x(k) is made from readings up to k-1, so a step of
// size D on channel j's reading at sample k0 shows at k0 as exactly D e_j (nothing else moves),
// while a plant or actuator fault enters through the dynamics, in w and q first. After the onset
// the step propagates through the one-step map (D (I - A) e_j inside the cavity; with a z or theta
// step the biased z(k) - z(k-d) fakes a wall contact and the nominal prediction is no longer
// comparable), and one sample of one channel over threshold is also what noise or a spike gives.
// So the onset opens a hypothesis, "channel j's readings stepped by D", tested with a dedicated
// prediction that excludes channel j: a copy of the nominal prediction at the onset (its history
// is still clean) that takes channel j from its own prediction instead of the readings, and the
// other channels as measured. For persist_samples - 1 compared samples after the onset:
//   - every other channel within threshold (the model explains them without channel j: a plant
//     fault keeps pushing w and q, and a step on j no longer enters their prediction);
//   - channel j's departure e_j from its own open-loop prediction over threshold (the step
//     persists: noise or a spike comes back) and within threshold of D (a step, not dynamics:
//     a force on w makes e_w grow step by step).
// Confirmed, it is reported as `sensor_residual` naming the channel, and from then on the residual
// is that of the readings with the step (the mean of e_j over the test) removed from channel j, so
// the step's propagation (the fake contact) is not reported again as a model residual. The end of
// the step (channel j back by -D) is the same test on the compensated readings and brings the
// offset back to 0.
//
// Without an onset on one channel this is the ResidualMonitor on the nominal prediction, number
// for number.
#include <optional>

#include "scv/faults/detectors.hpp"
#include "scv/faults/one_step_prediction.hpp"

namespace scv::faults {

class StructuredResidual {
 public:
  using Vec4 = scv::model::Vec4;
  using Vec2 = scv::model::Vec2;

  // The mpc's model (OneStepPrediction: vehicle, T, d) and the thresholds (bench.residual).
  StructuredResidual(const scv::model::VehicleParams& vehicle, double T, int d, ResidualMonitorConfig config = {});

  // Control step `step` at bench time t has the accepted estimate x: compared with the
  // predictions made at the previous step. Returns a `model_residual` or `sensor_residual`
  // detection on the transitions worth reporting.
  std::optional<Detection> check(double t, long step, const Vec4& x);
  // The command u computed at that step (after check): feeds the predictions of the next step.
  void record(long step, const Vec4& x, const Vec2& u);

  // The sensor offsets currently removed from the readings, per channel z, w, theta, q (0: none).
  const Vec4& offsets() const { return offset_; }
  // The residual (compensated readings - nominal prediction) of the last compared step, if the
  // last check compared (tests, diagnostics).
  const std::optional<Vec4>& lastResidual() const { return last_residual_; }
  struct Counts {
    int opened = 0;     // sensor-step hypotheses opened by an onset on one channel
    int confirmed = 0;  // reported as sensor_residual
    int rejected = 0;   // the compensated readings did not fit the model
  };
  const Counts& counts() const { return counts_; }

 private:
  struct Candidate {
    int channel = 0;
    double step = 0.0;             // D: the step seen at the onset, channel unit
    Vec4 base;                     // the offsets at the onset (the readings it is tested on are x - base)
    OneStepPrediction prediction;  // excludes channel j's readings from the onset on
    double excluded = 0.0;         // its prediction of channel j at the step being checked
    long onset_step = 0;
    int within = 0;      // compared samples that fit the hypothesis since the onset
    double sum_e = 0.0;  // sum of e_j over the onset and those samples
  };
  bool withinThreshold(const Vec4& r) const;
  std::optional<Detection> reject();
  Detection confirm(double t, long step, const Vec4& x);

  ResidualMonitorConfig cfg_;
  int d_;
  OneStepPrediction nominal_;
  ResidualMonitor monitor_;
  Vec4 offset_ = Vec4::Zero();
  std::optional<Candidate> candidate_;
  std::optional<Detection> withheld_;  // a model_residual noticed while a hypothesis was open
  std::optional<Vec4> last_residual_;
  Counts counts_;
};

}  // namespace scv::faults
