#pragma once
// Nonlinear pitch-plane dynamics of the supercavitating vehicle with gravity and the planing force
// on delayed states:
//   dz/dt = w - V theta,  dtheta/dt = q,
//   M0 [dw/dt; dq/dt] = A0 [w; q] + B0 u + Fg + (F_plane + F_ext)/(pi rho m R^2 L) [1; s] + ...
// (corrected equations, docs/model.md). The `as-printed` variant evaluates the paper's printed
// eq. 10 instead, with pi1, pi3 taken from the state. With `model.plant: frozen-lpv` the right-hand
// side is the LPV form A(pi) x + Ad(pi) x(t - tau) + B u + G of the configured variant with pi1, pi3
// frozen (params.frozen_pi1, frozen_pi3).
#include <Eigen/Dense>

#include "scv/model/cavity.hpp"
#include "scv/model/discrete_model.hpp"
#include "scv/model/params.hpp"
#include "scv/model/planing.hpp"

namespace scv::model {

// The normalised rigid-body matrices of the corrected model (all divided by pi rho m R^2 L).
struct RigidBodyMatrices {
  Eigen::Matrix2d M0;  // [7/9, 17L/36; 17L/36, 11/60 R^2 + 133/405 L^2]
  Eigen::Matrix2d A0;  // C V [(1-n)/(mL), -n/m; -n/m, -nL/m] + V [0, 7/9; 0, 17L/36]
  Eigen::Matrix2d B0;  // C V^2 [-n/(mL), 1/(mL); -n/m, 0]
  Eigen::Vector2d Fg;  // [7/9; 17L/36] g
  double C = 0.0;      // 0.5 Cx0 (1 + sigma) (Rn/R)^2
};
RigidBodyMatrices rigidBodyMatrices(const VehicleParams& p);

// A disturbance load (fault injection): a force at a body point plus a pure moment.
struct ExternalLoad {
  double force_N = 0.0;    // normal force, N, positive down
  double arm_m = -1.0;     // where it acts, m behind the nose; < 0: at the centre of mass (17L/28)
  double moment_Nm = 0.0;  // pitching moment about the nose, N m, positive nose-up
};

class VehicleDynamics {
 public:
  explicit VehicleDynamics(const VehicleParams& p);

  // dx/dt for x = x(t), xd = x(t - tau), absolute deflections u. If planing is given, it receives
  // the planing state of (x, xd).
  Vec4 rhs(const Vec4& x, const Vec4& xd, const Vec2& u, PlaningState* planing = nullptr) const;

  // The planing state of (x, xd) as this plant sees it. Nonlinear plant: planingForce(). Frozen-LPV
  // plant: contact, h', alpha_p from the geometry (would the transom touch the wall), but pi1, pi3
  // the frozen values and force_N / force_hat the LPV planing term actually integrated, read from
  // the w row: force_hat = [(A(pi) - A0) x + Ad(pi) xd]_w / kp_w.
  PlaningState planing(const Vec4& x, const Vec4& xd) const;

  void setExternalLoad(const ExternalLoad& load);
  const ExternalLoad& externalLoad() const { return load_; }

  const VehicleParams& params() const { return p_; }
  const Cavity& cavity() const { return cavity_; }
  const PlaningGeometry& geometry() const { return geom_; }
  const RigidBodyMatrices& rigidBody() const { return rb_; }

 private:
  VehicleParams p_;
  Cavity cavity_;
  PlaningGeometry geom_;
  RigidBodyMatrices rb_;
  Eigen::Matrix2d M0inv_;
  double norm_ = 1.0;  // pi rho m R^2 L
  ExternalLoad load_;
  Eigen::Vector2d ext_hat_ = Eigen::Vector2d::Zero();  // normalised external load
  // as-printed variant: the printed LPV matrices.
  Mat4 pA0_, pA1_, pA3_, pAd1_, pAd3_;
  Mat42 pB_;
  Vec4 pG_;
  Vec4 ext_state_ = Vec4::Zero();  // M0^-1 ext_hat placed in the (w, q) rows
  // frozen-LPV plant: A(pi), Ad(pi), B, G at the frozen pi, and A(pi) - A0 (the planing part).
  Mat4 fA_ = Mat4::Zero(), fAd_ = Mat4::Zero(), fApl_ = Mat4::Zero();
  Mat42 fB_ = Mat42::Zero();
  Vec4 fG_ = Vec4::Zero();
  double fkp_w_ = 1.0;
};

}  // namespace scv::model
