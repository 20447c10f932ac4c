// The production IPM on problems with known answers, status detection, time budget and warm start.
#include <gtest/gtest.h>

#include <random>

#include "random_sdp.hpp"
#include "scv/sdp/ipm_solver.hpp"
#include "scv/sdp/lmi_problem.hpp"

using namespace scv::sdp;

TEST(IpmSolver, LargestEigenvalueOfASymmetricMatrix) {
  // min t s.t. t I - M >= 0  ->  t* = lambda_max(M), checked against SelfAdjointEigenSolver.
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  for (int n : {2, 5, 9}) {
    Eigen::MatrixXd A(n, n);
    for (int i = 0; i < n * n; ++i) A(i) = g(rng);
    const Eigen::MatrixXd M = 0.5 * (A + A.transpose());
    LmiProblem lp;
    const int t = lp.addScalar("t");
    LmiBlock& b = lp.addLmi(n, "tI - M");
    AffineMatrix m = AffineMatrix(Eigen::MatrixXd(-M));
    for (int i = 0; i < n; ++i) m(i, i) += lp.scalar(t);
    b.setSub(0, 0, m);
    lp.addObjective(lp.scalar(t));
    const SolverResult r = IpmSolver().solve(lp.toSdp());
    ASSERT_EQ(r.status, SolverStatus::kOptimal);
    const double lmax = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues().maxCoeff();
    EXPECT_NEAR(r.primal_objective, lmax, 1e-7 * (1 + std::fabs(lmax)));
    EXPECT_NEAR(r.dual_objective, lmax, 1e-7 * (1 + std::fabs(lmax)));
  }
}

TEST(IpmSolver, TwoByTwoWithKnownOptimum) {
  // min x s.t. [x 1; 1 x] >= 0  ->  x* = 1.
  SdpProblem p;
  p.block_sizes = {2};
  p.c = Eigen::VectorXd::Ones(1);
  p.F = {{{0, 0, 1, -1.0}}, {{0, 0, 0, 1.0}, {0, 1, 1, 1.0}}};
  const SolverResult r = IpmSolver().solve(p);
  ASSERT_EQ(r.status, SolverStatus::kOptimal);
  EXPECT_NEAR(r.x[0], 1.0, 1e-8);
}

TEST(IpmSolver, DetectsAnInfeasibleProblem) {
  // x - 1 >= 0 and -x >= 0.
  SdpProblem p;
  p.block_sizes = {1, 1};
  p.c = Eigen::VectorXd::Ones(1);
  p.F = {{{0, 0, 0, 1.0}}, {{0, 0, 0, 1.0}, {1, 0, 0, -1.0}}};
  const SolverResult r = IpmSolver().solve(p);
  EXPECT_EQ(r.status, SolverStatus::kInfeasible) << toString(r.status);
}

TEST(IpmSolver, DetectsAnUnboundedProblem) {
  // min x s.t. -x >= 0.
  SdpProblem p;
  p.block_sizes = {1};
  p.c = Eigen::VectorXd::Ones(1);
  p.F = {{}, {{0, 0, 0, -1.0}}};
  const SolverResult r = IpmSolver().solve(p);
  EXPECT_EQ(r.status, SolverStatus::kUnbounded) << toString(r.status);
}

TEST(IpmSolver, StopsAtTheTimeBudget) {
  const SdpProblem p = testgen::randomFeasibleSdp(5, 30, {10, 10, 10});
  SolverOptions o;
  o.time_budget_ms = 1e-6;
  const SolverResult r = IpmSolver(o).solve(p);
  EXPECT_EQ(r.status, SolverStatus::kTimeBudgetExceeded);
  EXPECT_LE(r.iterations, 1);
}

TEST(IpmSolver, WarmStartFromTheSolutionOfANearbyProblemConverges) {
  SdpProblem p = testgen::randomFeasibleSdp(8, 12, {6, 4});
  const SolverResult cold = IpmSolver().solve(p);
  ASSERT_EQ(cold.status, SolverStatus::kOptimal);
  for (auto& e : p.F[0]) e.value *= 1.01;  // perturb the constant term
  const SolverResult ref = IpmSolver().solve(p);
  WarmStart w{cold.x, cold.Z, cold.Y, 0.1};
  const SolverResult warm = IpmSolver().solve(p, &w);
  ASSERT_EQ(ref.status, SolverStatus::kOptimal);
  ASSERT_EQ(warm.status, SolverStatus::kOptimal);
  EXPECT_NEAR(warm.primal_objective, ref.primal_objective, 1e-7 * (1 + std::fabs(ref.primal_objective)));
}

TEST(IpmSolver, RejectsAnInvalidProblem) {
  SdpProblem p;
  p.block_sizes = {2};
  p.c = Eigen::VectorXd::Ones(1);
  p.F = {{}, {{0, 1, 0, 1.0}}};  // below the diagonal
  EXPECT_THROW(IpmSolver().solve(p), std::invalid_argument);
}
