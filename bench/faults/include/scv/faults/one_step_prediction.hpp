#pragma once
// The mpc's one-step prediction for its model-residual monitor (scv::faults::ResidualMonitor,
// docs/faults.md "Detection and fail-safe"): from the estimate x(k) of control step k, the
// estimate x(k-d) of d steps before it and the command u(k) held over [kT, (k+1)T],
//   x^(k+1) = A(pi) x(k) + Ad(pi) x(k-d) + B u(k) + G
// with the controller's own LPV model (paper eq. 10; scv::model::buildLpvModel of the scenario's
// vehicle) sampled by ZOH at T, as scv::model::discretize does for the polytope's vertices, at the
// scheduling parameter pi = (pi1, pi3) of the planing state of (x(k), x(k-d)) for the nominal
// cavity. Inside the cavity pi = 0 and this is the controller's in-cavity vertex exactly (the
// nonlinear plant is that model there); in a wall contact it is the LPV model at the contact's pi.
// Why not a fixed vertex: the pi = 0 vertex alone takes every nominal wall contact for a fault (a
// fault-free sfc step has a q residual of 14.6 rad/s against it), and the polytope as a whole
// would explain a changed cavity away. What remains in the residual is what the nominal model
// does not know: an external load, a changed cavity radius or speed, a sensor lag, plus the
// model's own mismatch in contact (pi and x(t - tau) frozen over T) and sensor noise.
//
// Header-only (scv_model only), beside the ResidualMonitor it feeds, so that tests check it against
// the nonlinear plant without the mpc around it.
#include <array>
#include <cmath>
#include <deque>
#include <optional>
#include <stdexcept>

#include "scv/model/cavity.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/planing.hpp"

namespace scv::faults {

class OneStepPrediction {
 public:
  using Vec4 = scv::model::Vec4;
  using Vec2 = scv::model::Vec2;

  // The vehicle the mpc's model is built from (the scenario's, nominal), the control period T
  // and the delay in steps d (of the controller's discrete model: tau = d T).
  OneStepPrediction(const scv::model::VehicleParams& vehicle, double T, int d)
      : d_(d),
        T_(T),
        lpv_(scv::model::buildLpvModel(vehicle)),
        geometry_(scv::model::planingGeometry(vehicle, scv::model::cavityAtTransom(vehicle))),
        inside_(scv::model::sampleZoh(lpv_.A(0.0, 0.0), lpv_.Ad(0.0, 0.0), lpv_.B, lpv_.G, T)) {
    if (d < 1 || !(T > 0.0)) throw std::invalid_argument("one-step prediction: needs T > 0 and d >= 1");
  }

  // Control step `step` had the accepted estimate x and applies command u until the next step.
  // Steps must be recorded in increasing order; a step that is skipped (no accepted estimate)
  // breaks the history: the next prediction needs d + 1 consecutive estimates again.
  void record(long step, const Vec4& x, const Vec2& u) {
    if (!history_.empty() && history_.back().step != step - 1) history_.clear();
    history_.push_back({step, x});
    while (static_cast<int>(history_.size()) > d_ + 1) history_.pop_front();
    prediction_.reset();
    if (static_cast<int>(history_.size()) != d_ + 1 || !x.allFinite() || !u.allFinite()) return;
    const Vec4& xd = history_.front().x;
    const scv::model::PlaningState ps = scv::model::planingForce(geometry_, x, xd);
    const scv::model::SampledPair m =
        ps.contact == scv::model::Contact::kInside
            ? inside_
            : scv::model::sampleZoh(lpv_.A(ps.pi1, ps.pi3), lpv_.Ad(ps.pi1, ps.pi3), lpv_.B, lpv_.G, T_);
    const Vec4 predicted = m.A * x + m.Ad * xd + m.B * u + m.G;
    // Trusted only where the nominal model is exact: inside the cavity at step k AND at the
    // predicted step k+1 (planing state of x^(k+1) with the known x(k+1-d)). In a wall contact
    // the LPV model frozen over T is far off (the paper's own controllers ride the wall: a
    // fault-free sfc step reaches a w residual of 1.4 m/s, lmi-fcv 8.7 m/s), so such steps are
    // not compared; a fault that pushes the vehicle into a contact the nominal model does not
    // expect (a smaller cavity, a force pulse at rest) is still seen, from inside.
    const Vec4& xd_next = history_[1].x;
    const bool inside_next =
        scv::model::planingForce(geometry_, predicted, xd_next).contact == scv::model::Contact::kInside;
    prediction_ = Prediction{step + 1, predicted, ps.contact == scv::model::Contact::kInside && inside_next};
  }
  // The prediction of x(step), if the previous step was recorded with a full history and the
  // prediction is trusted (see record); nullopt otherwise (no residual check at that step).
  std::optional<Vec4> predictionFor(long step) const {
    if (prediction_ && prediction_->step == step && prediction_->trusted) return prediction_->x;
    return std::nullopt;
  }
  // Any prediction of x(step), trusted or not (tests, diagnostics).
  std::optional<Vec4> anyPredictionFor(long step) const {
    if (prediction_ && prediction_->step == step) return prediction_->x;
    return std::nullopt;
  }
  void reset() {
    history_.clear();
    prediction_.reset();
  }

 private:
  struct Entry {
    long step;
    Vec4 x;
  };
  struct Prediction {
    long step;
    Vec4 x;
    bool trusted;
  };
  int d_;
  double T_;
  scv::model::LpvModel lpv_;
  scv::model::PlaningGeometry geometry_;
  scv::model::SampledPair inside_;  // the ZOH model at pi = 0, sampled once
  std::deque<Entry> history_;
  std::optional<Prediction> prediction_;
};

inline std::array<double, 4> toArray(const scv::model::Vec4& v) { return {v[0], v[1], v[2], v[3]}; }

}  // namespace scv::faults
