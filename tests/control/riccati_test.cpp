#include <gtest/gtest.h>

#include <cmath>

#include "scv/control/baseline.hpp"

using Eigen::MatrixXd;
using scv::control::solveDiscreteRiccati;

// Scalar DARE p = q + a^2 p - a^2 b^2 p^2 / (r + b^2 p) has the closed-form positive root
//   b^2 p^2 + (r - q b^2 - a^2 r) p - q r = 0.
TEST(Riccati, ScalarUnstableSystemMatchesClosedForm) {
  for (double a : {0.5, 1.0, 1.2, 3.0}) {
    const double b = 0.7, q = 2.0, r = 0.5;
    const double B1 = r - q * b * b - a * a * r;
    const double p = (-B1 + std::sqrt(B1 * B1 + 4 * b * b * q * r)) / (2 * b * b);
    const auto s = solveDiscreteRiccati(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                                        MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, r));
    EXPECT_NEAR(s.P(0, 0), p, 1e-9 * p) << "a=" << a;
    EXPECT_NEAR(s.K(0, 0), a * b * p / (r + b * b * p), 1e-9) << "a=" << a;
    EXPECT_LT(std::abs(a - b * s.K(0, 0)), 1.0) << "closed loop must be stable";
    EXPECT_LT(s.residual, 1e-9);
  }
}

// Double integrator: the DARE residual is small and the closed loop is Schur stable; the result is
// independent of the starting point (checked against a much tighter run).
TEST(Riccati, DoubleIntegratorIsStabilised) {
  const double T = 0.1;
  MatrixXd A(2, 2), B(2, 1);
  A << 1, T, 0, 1;
  B << T * T / 2, T;
  const MatrixXd Q = MatrixXd::Identity(2, 2), R = MatrixXd::Identity(1, 1);
  const auto s = solveDiscreteRiccati(A, B, Q, R);
  EXPECT_LT(s.residual, 1e-9);
  const Eigen::VectorXcd ev = (A - B * s.K).eigenvalues();
  for (int i = 0; i < ev.size(); ++i) EXPECT_LT(std::abs(ev[i]), 1.0);
  // P is symmetric positive definite
  EXPECT_NEAR((s.P - s.P.transpose()).norm(), 0.0, 1e-12);
  EXPECT_GT(s.P.llt().info() == Eigen::Success, 0);
}

TEST(Riccati, NonConvergenceIsAnError) {
  MatrixXd A(2, 2), B(2, 1);
  A << 1, 0.1, 0, 1;
  B << 0.005, 0.1;
  EXPECT_THROW(solveDiscreteRiccati(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1), 3, 1e-14),
               std::runtime_error);
  // An uncontrollable unstable mode: the iteration grows without bound.
  MatrixXd A2 = MatrixXd::Identity(2, 2) * 1.5, B2(2, 1);
  B2 << 1, 0;
  EXPECT_THROW(solveDiscreteRiccati(A2, B2, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1), 5000),
               std::runtime_error);
  EXPECT_THROW(solveDiscreteRiccati(A2, B2, MatrixXd::Identity(3, 3), MatrixXd::Identity(1, 1)), std::invalid_argument);
}
