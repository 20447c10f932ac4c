// The production IPM against CSDP (an independent general-purpose solver) on random feasible SDPs
// from an independent generator: objectives within 1e-6 relative, CSDP's own status checked, and
// the returned x verified feasible by an eigenvalue check of the assembled blocks.
#include <gtest/gtest.h>

#include "random_sdp.hpp"
#include "scv/sdp/csdp_reference.hpp"
#include "scv/sdp/ipm_solver.hpp"

using namespace scv::sdp;

TEST(CsdpAgreement, RandomFeasibleSdps) {
  const std::vector<std::vector<int>> structures = {{4}, {3, 5}, {6, -4, 2}, {8, 8}, {2, 2, 2, 2, 10}};
  int n = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const auto& st = structures[seed % structures.size()];
    const int m = 3 + static_cast<int>(seed % 7) * 3;
    const SdpProblem p = testgen::randomFeasibleSdp(seed, m, st, 0.25 + 0.05 * (seed % 4));
    const SolverResult ours = IpmSolver().solve(p);
    const CsdpResult ref = solveWithCsdp(p);
    ASSERT_EQ(ref.return_code, 0) << "seed " << seed << ": CSDP " << csdpReturnCodeName(ref.return_code);
    ASSERT_EQ(ours.status, SolverStatus::kOptimal) << "seed " << seed << ": " << toString(ours.status);
    const double scale = std::max(1.0, std::fabs(ref.primal_objective));
    EXPECT_LE(std::fabs(ours.primal_objective - ref.primal_objective), 1e-6 * scale) << "seed " << seed;
    EXPECT_LE(std::fabs(ours.dual_objective - ref.dual_objective), 1e-6 * scale) << "seed " << seed;
    // Independent feasibility check: Z(x) = sum F_i x_i - F_0 assembled from the data.
    double fnorm = 0.0;
    for (const auto& b : p.matrix(0)) fnorm = std::max(fnorm, b.norm());
    EXPECT_GE(minEigenvalue(p.slack(ours.x)), -1e-9 * (1.0 + fnorm)) << "seed " << seed;
    ++n;
  }
  EXPECT_EQ(n, 20);
}

TEST(CsdpAgreement, BothReportAnInfeasibleLmi) {
  // x - 1 >= 0, -x >= 0: our primal is infeasible, i.e. CSDP's dual (its code 2).
  SdpProblem p;
  p.block_sizes = {1, 1};
  p.c = Eigen::VectorXd::Ones(1);
  p.F = {{{0, 0, 0, 1.0}}, {{0, 0, 0, 1.0}, {1, 0, 0, -1.0}}};
  EXPECT_EQ(IpmSolver().solve(p).status, SolverStatus::kInfeasible);
  const CsdpResult ref = solveWithCsdp(p);
  EXPECT_EQ(ref.return_code, 2) << csdpReturnCodeName(ref.return_code);
}
