#include "scv/model/dynamics.hpp"

#include <cmath>

#include "scv/model/lpv.hpp"

namespace scv::model {

RigidBodyMatrices rigidBodyMatrices(const VehicleParams& p) {
  RigidBodyMatrices r;
  const double L = p.L, R = p.R, m = p.m, n = p.n, V = p.V;
  r.C = 0.5 * p.Cx0 * (1.0 + p.sigma) * (p.Rn / R) * (p.Rn / R);
  r.M0 << 7.0 / 9.0, 17.0 * L / 36.0, 17.0 * L / 36.0, 11.0 / 60.0 * R * R + 133.0 / 405.0 * L * L;
  r.A0 << r.C * V * (1.0 - n) / (m * L), -r.C * V * n / m, -r.C * V * n / m, -r.C * V * n * L / m;
  // Coriolis terms of the body-fixed normal velocity of the nose (w) at forward speed V.
  r.A0(0, 1) += V * 7.0 / 9.0;
  r.A0(1, 1) += V * 17.0 * L / 36.0;
  r.B0 << -r.C * V * V * n / (m * L), r.C * V * V / (m * L), -r.C * V * V * n / m, 0.0;
  r.Fg << 7.0 / 9.0 * p.g, 17.0 * L / 36.0 * p.g;
  return r;
}

VehicleDynamics::VehicleDynamics(const VehicleParams& p)
    : p_(p), cavity_(cavityAtTransom(p)), geom_(planingGeometry(p, cavity_)), rb_(rigidBodyMatrices(p)) {
  validateVehicleParams(p_);
  M0inv_ = rb_.M0.inverse();
  norm_ = M_PI * p_.rho * p_.m * p_.R * p_.R * p_.L;
  if (p_.variant == ModelVariant::kAsPrinted) {
    const LpvModel lpv = buildLpvModel(p_);
    pA0_ = lpv.A0;
    pA1_ = lpv.A_pi1;
    pA3_ = lpv.A_pi3;
    pAd1_ = lpv.Ad_pi1;
    pAd3_ = lpv.Ad_pi3;
    pB_ = lpv.B;
    pG_ = lpv.G;
  }
  if (p_.plant == PlantModel::kFrozenLpv) {
    const LpvModel lpv = buildLpvModel(p_);
    fA_ = lpv.A(p_.frozen_pi1, p_.frozen_pi3);
    fAd_ = lpv.Ad(p_.frozen_pi1, p_.frozen_pi3);
    fApl_ = p_.frozen_pi1 * lpv.A_pi1 + p_.frozen_pi3 * lpv.A_pi3;
    fB_ = lpv.B;
    fG_ = lpv.G;
    fkp_w_ = lpv.kp(0);  // non-zero for both variants (-4.41578 corrected, -4.41 printed)
  }
  setExternalLoad(ExternalLoad{});
}

PlaningState VehicleDynamics::planing(const Vec4& x, const Vec4& xd) const {
  PlaningState ps = planingForce(geom_, x, xd);
  if (p_.plant != PlantModel::kFrozenLpv) return ps;
  ps.pi1 = p_.frozen_pi1;
  ps.pi3 = p_.frozen_pi3;
  ps.pi2 = p_.frozen_pi1 > 0 ? p_.frozen_pi3 / p_.frozen_pi1 : 0.0;
  ps.force_hat = (fApl_.row(1).dot(x) + fAd_.row(1).dot(xd)) / fkp_w_;
  ps.force_N = ps.force_hat * norm_;
  return ps;
}

void VehicleDynamics::setExternalLoad(const ExternalLoad& load) {
  load_ = load;
  const double arm = load.arm_m < 0 ? 17.0 * p_.L / 28.0 : load.arm_m;
  ext_hat_ << load.force_N / norm_, (load.force_N * arm + load.moment_Nm) / norm_;
  const Eigen::Vector2d a = M0inv_ * ext_hat_;
  ext_state_ << 0.0, a(0), 0.0, a(1);
}

Vec4 VehicleDynamics::rhs(const Vec4& x, const Vec4& xd, const Vec2& u, PlaningState* planing) const {
  if (p_.plant == PlantModel::kFrozenLpv) {
    if (planing) *planing = this->planing(x, xd);
    return fA_ * x + fAd_ * xd + fB_ * u + fG_ + ext_state_;
  }
  const PlaningState ps = planingForce(geom_, x, xd);
  if (planing) *planing = ps;
  Vec4 dx;
  if (p_.variant == ModelVariant::kAsPrinted) {
    dx = (pA0_ + ps.pi1 * pA1_ + ps.pi3 * pA3_) * x + (ps.pi1 * pAd1_ + ps.pi3 * pAd3_) * xd + pB_ * u + pG_ +
         ext_state_;
    return dx;
  }
  const Eigen::Vector2d wq(x(1), x(3));
  Eigen::Vector2d f = rb_.A0 * wq + rb_.B0 * u + rb_.Fg + ext_hat_;
  f(0) += ps.force_hat;
  f(1) += ps.force_hat * p_.L;  // the planing force acts at the transom, s = L
  const Eigen::Vector2d acc = M0inv_ * f;
  dx << x(1) - p_.V * x(2), acc(0), x(3), acc(1);
  return dx;
}

}  // namespace scv::model
