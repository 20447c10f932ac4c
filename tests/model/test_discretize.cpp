// ZOH/Euler discretisation against an independent fine-step integration.
#include <gtest/gtest.h>

#include "scv/model/lpv.hpp"

using namespace scv::model;

namespace {
// x' = A x + c (c = Ad xd + B u + G held constant) over T by classical RK4 with n substeps.
Vec4 integrateHeld(const Mat4& A, const Vec4& c, const Vec4& x0, double T, int n) {
  Vec4 x = x0;
  const double h = T / n;
  const auto f = [&](const Vec4& y) { return Vec4(A * y + c); };
  for (int i = 0; i < n; ++i) {
    const Vec4 k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return x;
}
}  // namespace

TEST(Discretize, ZohMatchesFineStepIntegration) {
  VehicleParams p;
  const LpvModel m = buildLpvModel(p);
  const DiscreteDelayModel d = discretize(m, 0.008, "zoh");
  EXPECT_EQ(d.d, 3);
  EXPECT_EQ(d.method, "zoh");
  EXPECT_EQ(d.variant, "corrected");
  ASSERT_EQ(d.A.size(), 4u);
  ASSERT_EQ(d.B_vertex.size(), 4u);
  for (std::size_t i = 0; i < d.vertices.size(); ++i) {
    const double pi1 = d.vertices[i].pi1, pi3 = d.vertices[i].pi3;
    for (int trial = 0; trial < 3; ++trial) {
      const Vec4 x0 = Vec4::Random(), xd = Vec4::Random();
      const Vec2 u = 0.1 * Vec2::Random();
      const Vec4 c = m.Ad(pi1, pi3) * xd + m.B * u + m.G;
      // RK4 with 4000 substeps of 2 us: |lambda| h < 3e-4 at the stiffest vertex (|lambda| ~ 111),
      // local error ~ (lambda h)^5, far below the 1e-9 tolerance.
      const Vec4 ref = integrateHeld(m.A(pi1, pi3), c, x0, d.T, 4000);
      const Vec4 got = d.A[i] * x0 + d.Ad[i] * xd + d.B_vertex[i] * u + d.G_vertex[i];
      EXPECT_LT((got - ref).cwiseAbs().maxCoeff(), 1e-9 * (1 + ref.norm())) << "vertex " << i;
    }
  }
  // The seam's single B, G are the pi = 0 ones.
  EXPECT_LT((d.B - d.B_vertex[0]).norm(), 1e-15);
  EXPECT_LT((d.G - d.G_vertex[0]).norm(), 1e-15);
  EXPECT_LT((d.u_trim - trimInput(m)).norm(), 1e-15);
}

TEST(Discretize, ZohKeepsTheDelayFactorisation) {
  VehicleParams p;
  const DiscreteDelayModel d = discretize(buildLpvModel(p), 0.008);
  EXPECT_TRUE(d.delay_factored);
  const Eigen::Matrix<double, 4, 2> Cdp = d.Cd.transpose() * (d.Cd * d.Cd.transpose()).inverse();
  for (const auto& Ad : d.Ad) EXPECT_LT((Ad - Ad * Cdp * d.Cd).norm(), 1e-10 * (1 + Ad.norm()));
  // The trim is still an equilibrium of the sampled model: B u* + G = 0 per sample.
  EXPECT_LT((d.B * d.u_trim + d.G).norm(), 1e-12);
}

TEST(Discretize, EulerIsTheFirstOrderFormula) {
  VehicleParams p;
  const LpvModel m = buildLpvModel(p);
  const DiscreteDelayModel e = discretize(m, 0.008, "euler");
  for (std::size_t i = 0; i < e.vertices.size(); ++i) {
    const double pi1 = e.vertices[i].pi1, pi3 = e.vertices[i].pi3;
    EXPECT_EQ(e.A[i], Mat4(Mat4::Identity() + 0.008 * m.A(pi1, pi3)));
    EXPECT_EQ(e.Ad[i], Mat4(0.008 * m.Ad(pi1, pi3)));
  }
  EXPECT_EQ(e.B, Mat42(0.008 * m.B));
  // The notes' claim: Euler differs by up to ~50 % at the stiff planing vertices (measured: 54 %
  // for A at (pi1max, pi3max), Frobenius norm), ~2 % inside the cavity.
  const DiscreteDelayModel z = discretize(m, 0.008, "zoh");
  EXPECT_LT((e.A[0] - z.A[0]).norm() / z.A[0].norm(), 0.03);
  EXPECT_GT((e.A[3] - z.A[3]).norm() / z.A[3].norm(), 0.45);
}

TEST(Discretize, DelayMustBeAnIntegerNumberOfSamples) {
  VehicleParams p;  // tau = 0.024
  const LpvModel m = buildLpvModel(p);
  EXPECT_EQ(discretize(m, 0.004).d, 6);
  EXPECT_EQ(discretize(m, 0.024).d, 1);
  try {
    discretize(m, 0.007);
    FAIL() << "tau/T = 3.43 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not an integer within 1e-9"), std::string::npos) << e.what();
  }
  EXPECT_THROW(discretize(m, 0.008 * (1 + 1e-8)), std::invalid_argument);  // 3e-8 off
  const DiscreteDelayModel r = discretize(m, 0.007, "zoh", true);
  EXPECT_EQ(r.d, 3);
  EXPECT_THROW(discretize(m, 0.1, "zoh", true), std::invalid_argument);  // rounds to 0
  EXPECT_THROW(discretize(m, 0.0), std::invalid_argument);
  EXPECT_THROW(discretize(m, -0.008), std::invalid_argument);
  EXPECT_THROW(discretize(m, 0.008, "tustin"), std::invalid_argument);
  // Speed changes tau: V = 60 -> tau = 0.03 = 3.75 T.
  p.V = 60;
  EXPECT_THROW(discretize(buildLpvModel(p), 0.008), std::invalid_argument);
  EXPECT_EQ(discretize(buildLpvModel(p), 0.006).d, 5);
}
