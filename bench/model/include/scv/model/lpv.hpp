#pragma once
// LPV time-delay form of the vehicle (paper eq. 10):
//   dx/dt = A(pi1, pi3) x(t) + Ad(pi1, pi3) x(t - tau) + B u + G,
//   A = A0 + pi1 A_pi1 + pi3 A_pi3,  Ad = pi1 Ad_pi1 + pi3 Ad_pi3,
// its polytope, the trim input and the sampled-data (ZOH / forward Euler) discretisation.
#include <string>
#include <vector>

#include "scv/model/discrete_model.hpp"
#include "scv/model/params.hpp"

namespace scv::model {

struct LpvModel {
  ModelVariant variant = ModelVariant::kCorrected;
  double V = 75.0;
  double tau = 0.024;
  Mat4 A0 = Mat4::Zero();
  Mat4 A_pi1 = Mat4::Zero(), A_pi3 = Mat4::Zero();
  Mat4 Ad_pi1 = Mat4::Zero(), Ad_pi3 = Mat4::Zero();
  Mat42 B = Mat42::Zero();
  Vec4 G = Vec4::Zero();
  Vec2 kp = Vec2::Zero();    // M0^-1 [1; L]: how a normalised planing force enters (dw/dt, dq/dt)
  Mat24 Cd = Mat24::Zero();  // [1, 0, 0, 0; 0, -1/V, 1, 0]
  // true when Ad(pi) = kp [pi3, pi1] Cd exactly (corrected variant); the printed Ad is not rank-1
  // in that way (its w and theta columns are not in the ratio -1/V : 1).
  bool delay_factored = true;
  std::vector<PolytopeVertex> vertices;  // (pi1_min,pi3_min), (pi1_max,pi3_min), (pi1_min,pi3_max), (pi1_max,pi3_max)

  Mat4 A(double pi1, double pi3) const { return A0 + pi1 * A_pi1 + pi3 * A_pi3; }
  Mat4 Ad(double pi1, double pi3) const { return pi1 * Ad_pi1 + pi3 * Ad_pi3; }
};

// Built from the parameters (corrected) or the printed numbers (as-printed).
LpvModel buildLpvModel(const VehicleParams& p);

// u* = -B_wq^-1 G_wq: holds x = 0 (and any constant depth) inside the cavity.
// Corrected, Table 1: [0.099326, -0.032135] rad. Throws std::runtime_error if B_wq is singular.
Vec2 trimInput(const LpvModel& lpv);

// The polytope's vertices from the configured bounds (order as in LpvModel::vertices).
std::vector<PolytopeVertex> polytopeVertices(const VehicleParams& p);

// Sample-time model at period T, d = tau/T. method "zoh": x(k-d), u(k) and G held over the sample,
//   A_k = e^{A T},  [Ad_k B_k G_k] = (int_0^T e^{A s} ds) [Ad B G]   (augmented matrix exponential);
// "euler": A_k = I + T A, Ad_k = T Ad, B_k = T B, G_k = T G. The vertices map separately.
// Throws std::invalid_argument when tau/T is not an integer within 1e-9 (unless allow_rounding: d =
// round(tau/T), which must be >= 1), for T <= 0 or an unknown method.
DiscreteDelayModel discretize(const LpvModel& lpv, double T, const std::string& method = "zoh",
                              bool allow_rounding = false);

// The continuous pair (A, Ad) at (pi1, pi3) -> its sampled form (exposed for tests and tools).
struct SampledPair {
  Mat4 A, Ad;
  Mat42 B;
  Vec4 G;
};
SampledPair sampleZoh(const Mat4& A, const Mat4& Ad, const Mat42& B, const Vec4& G, double T);

// Largest pi1 = V^2 gamma1(h')/(mL) over h' >= 0 and largest pi3 = pi1 gamma2/gamma3 over bottom
// contact, for the cavity of p (golden-section search on a bracketing grid); used by docs/tests to
// compare with the paper's box.
struct PiSupremum {
  double pi1 = 0.0, h_at_pi1 = 0.0;
  double pi3 = 0.0, h_at_pi3 = 0.0;
};
PiSupremum piSupremum(const VehicleParams& p);

}  // namespace scv::model
