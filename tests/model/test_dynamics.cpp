// The nonlinear right-hand side against the LPV form, and the planing force's physics.
#include <gtest/gtest.h>

#include "scv/model/dynamics.hpp"
#include "scv/model/lpv.hpp"

using namespace scv::model;

namespace {
Vec4 lpvRhs(const LpvModel& m, double pi1, double pi3, const Vec4& x, const Vec4& xd, const Vec2& u) {
  return m.A(pi1, pi3) * x + m.Ad(pi1, pi3) * xd + m.B * u + m.G;
}
// Random states with gamma3 = z + L theta - z_tau of a chosen size.
void randomPair(double gamma3, double L, Vec4& x, Vec4& xd) {
  x = Vec4::Random();
  x(0) *= 0.5;
  x(2) *= 0.05;
  xd = Vec4::Random();
  xd(2) *= 0.05;
  xd(0) = x(0) + L * x(2) - gamma3;
}
}  // namespace

TEST(Dynamics, InsideTheCavityEqualsPiZeroLpv) {
  VehicleParams p;
  const VehicleDynamics dyn(p);
  const LpvModel m = buildLpvModel(p);
  const double clearance = dyn.cavity().Rc - p.R;
  for (int t = 0; t < 200; ++t) {
    Vec4 x, xd;
    randomPair(clearance * (2.0 * t / 199 - 1) * 0.999, p.L, x, xd);
    const Vec2 u = 0.1 * Vec2::Random();
    PlaningState ps;
    const Vec4 f = dyn.rhs(x, xd, u, &ps);
    ASSERT_EQ(ps.contact, Contact::kInside);
    EXPECT_EQ(ps.force_N, 0.0);
    EXPECT_EQ(ps.pi1, 0.0);
    const Vec4 ref = lpvRhs(m, 0, 0, x, xd, u);
    // Same numbers through different arithmetic (M0^-1 applied to the sum vs. the product
    // matrices): agreement to round-off of the largest term.
    EXPECT_LT((f - ref).cwiseAbs().maxCoeff(), 1e-12 * (1 + 100 * x.norm() + 1000 * u.norm()));
  }
}

TEST(Dynamics, InContactEqualsLpvWithPiFromTheState) {
  VehicleParams p;
  const VehicleDynamics dyn(p);
  const LpvModel m = buildLpvModel(p);
  const double clearance = dyn.cavity().Rc - p.R;
  int bottom = 0, top = 0;
  for (int t = 0; t < 200; ++t) {
    const double sign = t % 2 ? 1.0 : -1.0;
    Vec4 x, xd;
    randomPair(sign * (clearance + 1e-4 + 0.1 * t / 199), p.L, x, xd);
    const Vec2 u = 0.1 * Vec2::Random();
    PlaningState ps;
    const Vec4 f = dyn.rhs(x, xd, u, &ps);
    ASSERT_EQ(ps.contact, sign > 0 ? Contact::kBottom : Contact::kTop);
    (sign > 0 ? bottom : top)++;
    EXPECT_GT(ps.pi1, 0.0);
    EXPECT_GT(ps.pi3, 0.0);  // pi2 = gamma2/gamma3 > 0 for both walls
    const Vec4 ref = lpvRhs(m, ps.pi1, ps.pi3, x, xd, u);
    const double scale = 1 + (m.A(ps.pi1, ps.pi3).cwiseAbs() * x.cwiseAbs()).maxCoeff() +
                         (m.Ad(ps.pi1, ps.pi3).cwiseAbs() * xd.cwiseAbs()).maxCoeff() + 1000 * u.norm();
    EXPECT_LT((f - ref).cwiseAbs().maxCoeff(), 1e-13 * scale) << "t=" << t;
  }
  EXPECT_EQ(bottom, 100);
  EXPECT_EQ(top, 100);
}

TEST(Dynamics, PlaningForcePhysics) {
  VehicleParams p;
  const VehicleDynamics dyn(p);
  const Cavity c = dyn.cavity();
  const double clearance = c.Rc - p.R;
  // Bottom contact (transom below the delayed cavity centre): the wall pushes up (F < 0).
  Vec4 x(0, 0, 0, 0), xd(-(clearance + 0.01), 0, 0, 0);
  PlaningState ps = planingForce(dyn.geometry(), x, xd);
  EXPECT_EQ(ps.contact, Contact::kBottom);
  EXPECT_NEAR(ps.h, 0.01 / p.R, 1e-12);
  EXPECT_NEAR(ps.alpha, -c.Rc_dot / p.V, 1e-15);  // only the cavity contraction
  EXPECT_LT(ps.force_N, 0.0);
  // F = -pi rho R^2 V^2 gamma1 alpha in newtons, gamma1 from its formula.
  const double Rp = clearance / p.R, h = ps.h;
  const double g1 = (1 + h) / (1 + 2 * h) * (1 - std::pow(Rp / (Rp + h), 2));
  EXPECT_NEAR(ps.force_N, -M_PI * p.rho * p.R * p.R * p.V * p.V * g1 * (-c.Rc_dot / p.V), 1e-9);
  EXPECT_NEAR(ps.force_hat, ps.force_N / (M_PI * p.rho * p.m * p.R * p.R * p.L), 1e-12);
  // Top contact: pushed down (F > 0), mirror image.
  PlaningState top = planingForce(dyn.geometry(), x, -xd);
  EXPECT_EQ(top.contact, Contact::kTop);
  EXPECT_NEAR(top.force_N, -ps.force_N, 1e-9);
  // The force vanishes continuously at the contact boundary (gamma1(0) = 0).
  Vec4 xb(0, 0, 0, 0), xdb(-(clearance + 1e-12), 0, 0, 0);
  EXPECT_LT(std::abs(planingForce(dyn.geometry(), xb, xdb).force_N), 1e-6);
  // Inside: exactly nothing.
  EXPECT_EQ(planingForce(dyn.geometry(), x, Vec4(-0.5 * clearance, 1, 0.1, 3)).force_N, 0.0);
}

TEST(Dynamics, PlaningForceActsAtTheTransom) {
  // A planing force F at s = L changes M0 [dw; dq] by F_hat [1; L].
  VehicleParams p;
  const VehicleDynamics dyn(p);
  const double clearance = dyn.cavity().Rc - p.R;
  const Vec4 x = Vec4::Zero(), xd(-(clearance + 0.02), 0, 0, 0);
  const Vec2 u(0.1, -0.03);
  PlaningState ps;
  const Vec4 with = dyn.rhs(x, xd, u, &ps);
  const Vec4 without = dyn.rhs(x, Vec4::Zero(), u);
  const Eigen::Vector2d d(with(1) - without(1), with(3) - without(3));
  const Eigen::Vector2d expect = dyn.rigidBody().M0.inverse() * Eigen::Vector2d(1, p.L) * ps.force_hat;
  EXPECT_LT((d - expect).norm(), 1e-9 * expect.norm());
}

TEST(Dynamics, ForceAtCentreOfMassOnlyTranslates) {
  // Independent physics: a force through the centre of mass (17L/28 behind the nose) accelerates
  // the body by F / m_b (m_b = 7/9 pi rho m R^2 L) without pitching it; a pure moment M pitches it
  // (and moves the nose) according to M0.
  VehicleParams p;
  VehicleDynamics dyn(p);
  const Vec4 x = Vec4::Zero();
  const Vec2 u = Vec2::Zero();
  const Vec4 base = dyn.rhs(x, x, u);
  dyn.setExternalLoad(ExternalLoad{100.0, -1.0, 0.0});
  const Vec4 f = dyn.rhs(x, x, u) - base;
  const double mb = 7.0 / 9.0 * M_PI * p.rho * p.m * p.R * p.R * p.L;
  // The nose's w: w_cg = w + s_cg q; dq = 0 and dw = F/m_b.
  EXPECT_NEAR(f(3), 0.0, 1e-12);
  EXPECT_NEAR(f(1), 100.0 / mb, 1e-9);
  dyn.setExternalLoad(ExternalLoad{0.0, -1.0, 10.0});
  const Vec4 g = dyn.rhs(x, x, u) - base;
  EXPECT_GT(g(3), 0.0);  // nose-up moment, nose-up pitch acceleration
  // Centre of mass does not accelerate under a pure moment: dw + s_cg dq = 0.
  EXPECT_NEAR(g(1) + 17.0 * p.L / 28.0 * g(3), 0.0, 1e-9 * std::abs(g(3)));
}

TEST(Dynamics, AsPrintedVariantEvaluatesPrintedLpv) {
  VehicleParams p;
  p.variant = ModelVariant::kAsPrinted;
  const VehicleDynamics dyn(p);
  const LpvModel m = buildLpvModel(p);
  const double clearance = dyn.cavity().Rc - p.R;
  for (double g3 : {0.0, clearance + 0.03, -(clearance + 0.05)}) {
    Vec4 x, xd;
    randomPair(g3, p.L, x, xd);
    const Vec2 u(0.05, -0.02);
    PlaningState ps;
    const Vec4 f = dyn.rhs(x, xd, u, &ps);
    EXPECT_LT((f - lpvRhs(m, ps.pi1, ps.pi3, x, xd, u)).norm(), 1e-9 * (1 + f.norm()));
  }
}
