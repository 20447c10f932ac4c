// Ipopt trim against closed forms.
#include <gtest/gtest.h>

#include "scv/model/lpv.hpp"
#include "scv/model/trim.hpp"
#include "test_numbers.hpp"

using namespace scv::model;

TEST(SolveTrim, LevelFlightMatchesClosedFormOfTheNotes) {
  VehicleParams p;
  const VehicleDynamics dyn(p);
  TrimRequest req;
  req.pitch = 0.0;
  const TrimResult r = solveTrim(dyn, req);
  ASSERT_TRUE(r.converged) << r.status;
  // Independent: u* = -B_wq^-1 G_wq (a 2x2 solve) and the notes' printed digits.
  const Vec2 closed = trimInput(buildLpvModel(p));
  EXPECT_LT((r.u - closed).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_TRUE(scv::test::matchesPrinted(r.u(0), "0.099326"));
  EXPECT_TRUE(scv::test::matchesPrinted(r.u(1), "-0.032135"));
  EXPECT_EQ(r.planing.contact, Contact::kInside);
  EXPECT_LT(r.residual, 1e-9);
}

TEST(SolveTrim, FreePitchMinimisesEffort) {
  // Inside the cavity the steady equations are affine in theta: u(theta) = -B^-1 (A_wq [V theta; 0] + G),
  // so min |u|^2 is a convex quadratic with minimiser theta* = -(a.b)/(a.a) (u = a theta + b).
  // theta* (0.034) puts the tail on the wall (L theta* > Rc - R), so with |theta| <= 0.02 (inside
  // the cavity: L 0.02 = 0.036 < 0.0394) the constrained optimum is the bound, in closed form.
  VehicleParams p;
  const VehicleDynamics dyn(p);
  const LpvModel m = buildLpvModel(p);
  Eigen::Matrix2d Bwq;
  Bwq << m.B(1, 0), m.B(1, 1), m.B(3, 0), m.B(3, 1);
  const Eigen::Vector2d a = -Bwq.inverse() * Eigen::Vector2d(m.A0(1, 1) * p.V, m.A0(3, 1) * p.V);
  const Eigen::Vector2d b = -Bwq.inverse() * Eigen::Vector2d(m.G(1), m.G(3));
  const double theta_star = -a.dot(b) / a.dot(a);
  const double clearance = cavityAtTransom(p).Rc - p.R;
  ASSERT_GT(p.L * theta_star, clearance);
  TrimRequest req;  // pitch free, level (depth rate 0)
  req.max_pitch = 0.02;
  ASSERT_LT(p.L * req.max_pitch, clearance);
  const TrimResult r = solveTrim(dyn, req);
  ASSERT_TRUE(r.converged) << r.status;
  EXPECT_NEAR(r.x(2), 0.02, 1e-7);
  EXPECT_LT((r.u - (a * 0.02 + b)).norm(), 1e-6);
  EXPECT_NEAR(r.x(1), p.V * 0.02, 1e-5);  // dz/dt = w - V theta = 0
  EXPECT_EQ(r.planing.contact, Contact::kInside);
  // With the pitch free up to 0.2 rad the optimum moves onto the wall, with planing: a nonlinear
  // trim. It needs less effort than both the bounded one and the level-pitch u*.
  TrimRequest wide;
  const TrimResult w = solveTrim(dyn, wide);
  ASSERT_TRUE(w.converged) << w.status;
  EXPECT_EQ(w.planing.contact, Contact::kBottom);
  EXPECT_LT(w.u.squaredNorm(), r.u.squaredNorm());
  EXPECT_LT(w.u.squaredNorm(), trimInput(m).squaredNorm());
  const Vec4 dx = dyn.rhs(w.x, w.x, w.u);  // level: x(t - tau) = x(t)
  EXPECT_LT(dx.cwiseAbs().maxCoeff(), 1e-8);
}

TEST(SolveTrim, DescentWithPlaningForceActive) {
  // A steady descent at 1.7 m/s with the tail planing: gamma3 = zdot tau + L theta > Rc - R.
  VehicleParams p;
  const VehicleDynamics dyn(p);
  TrimRequest req;
  req.depth_rate = 1.7;
  req.pitch = 0.0;
  ASSERT_GT(req.depth_rate * p.tau(), cavityAtTransom(p).Rc - p.R);
  const TrimResult r = solveTrim(dyn, req);
  ASSERT_TRUE(r.converged) << r.status;
  EXPECT_EQ(r.planing.contact, Contact::kBottom);
  EXPECT_LT(r.planing.force_N, 0.0);
  // Check at the solution with the dynamics evaluated independently of the solver's residual.
  const Vec4 xd = r.x - Vec4(req.depth_rate * p.tau(), 0, 0, 0);
  const Vec4 dx = dyn.rhs(r.x, xd, r.u);
  EXPECT_NEAR(dx(0), req.depth_rate, 1e-12);
  EXPECT_LT(std::abs(dx(1)) + std::abs(dx(3)), 1e-8);
  EXPECT_EQ(dx(2), 0.0);
}

TEST(SolveTrim, RejectsBadRequests) {
  VehicleParams p;
  const VehicleDynamics dyn(p);
  TrimRequest req;
  req.depth_rate = NAN;
  EXPECT_THROW(solveTrim(dyn, req), std::invalid_argument);
  TrimRequest tight;
  tight.pitch = 0.0;
  tight.max_deflection = 0.01;  // u* needs 0.099 rad: infeasible
  const TrimResult r = solveTrim(dyn, tight);
  EXPECT_FALSE(r.converged);
}
