// The production IPM on problems with known answers, status detection, time budget and warm start.
#include <gtest/gtest.h>

#include <chrono>
#include <limits>
#include <random>
#include <string>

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
  WarmStart w;
  w.x = cold.x;
  w.Z = cold.Z;
  w.Y = cold.Y;
  w.recentre = 0.1;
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

// The checkpoint is an iterate of this solve at the requested accuracy: its gap and primal
// residual, recomputed here from the data, are below checkpoint_gap, and Z, Y are positive definite.
TEST(IpmSolver, CheckpointIsAStrictlyInteriorIterateAtTheRequestedGap) {
  const SdpProblem p = testgen::randomFeasibleSdp(21, 15, {6, 5, -3});
  SolverOptions o;
  o.checkpoint_gap = 1e-2;
  const SolverResult r = IpmSolver(o).solve(p);
  ASSERT_EQ(r.status, SolverStatus::kOptimal);
  const WarmStart& cp = r.checkpoint;
  ASSERT_EQ(cp.x.size(), p.numVariables());
  ASSERT_EQ(cp.Z.size(), p.block_sizes.size());
  EXPECT_GT(minEigenvalue(cp.Z), 0.0);
  EXPECT_GT(minEigenvalue(cp.Y), 0.0);
  const double pobj = p.c.dot(cp.x), dobj = innerProduct(p.matrix(0), cp.Y);
  const double gap =
      std::max(std::fabs(pobj - dobj), innerProduct(cp.Z, cp.Y)) / (1.0 + std::fabs(pobj) + std::fabs(dobj));
  EXPECT_LT(gap, 1e-2);
  EXPECT_GT(gap, o.gap_tolerance);  // an intermediate iterate, not the end point
  const auto slack = p.slack(cp.x);
  double res = 0.0, f0 = 0.0;
  for (size_t b = 0; b < slack.size(); ++b) {
    res += (slack[b] - cp.Z[b]).squaredNorm();
    f0 += p.matrix(0)[b].squaredNorm();
  }
  EXPECT_LT(std::sqrt(res) / (1.0 + std::sqrt(f0)), 1e-2);
  // Without checkpoint_gap nothing is kept.
  EXPECT_EQ(IpmSolver().solve(p).checkpoint.x.size(), 0);
}

// Warm start from the checkpoint of a nearby problem: the same optimum as a cold solve, in fewer
// iterations (this is what the controller does from step to step).
TEST(IpmSolver, WarmStartFromTheCheckpointOfANearbyProblem) {
  int warm_total = 0, cold_total = 0;
  for (unsigned seed = 30; seed < 36; ++seed) {
    SdpProblem p = testgen::randomFeasibleSdp(seed, 12, {7, 5});
    SolverOptions o;
    o.checkpoint_gap = 1e-1;
    const SolverResult first = IpmSolver(o).solve(p);
    ASSERT_EQ(first.status, SolverStatus::kOptimal);
    ASSERT_GT(first.checkpoint.x.size(), 0);
    for (auto& e : p.F[0]) e.value *= 1.02;  // the next step's constant term
    const SolverResult cold = IpmSolver(o).solve(p);
    const SolverResult warm = IpmSolver(o).solve(p, &first.checkpoint);
    ASSERT_EQ(cold.status, SolverStatus::kOptimal) << seed;
    ASSERT_EQ(warm.status, SolverStatus::kOptimal) << seed;
    EXPECT_NEAR(warm.primal_objective, cold.primal_objective, 1e-7 * (1 + std::fabs(cold.primal_objective))) << seed;
    EXPECT_GE(minEigenvalue(p.slack(warm.x)), -1e-9) << seed;
    warm_total += warm.iterations;
    cold_total += cold.iterations;
  }
  EXPECT_LT(warm_total, cold_total);
}

// gap_offset: solving a copy whose objective is multiplied by s with gap_offset = s stops by
// the criterion of the original problem: same relative gap, objective exactly s times.
TEST(IpmSolver, GapOffsetKeepsTheCriterionOfAScaledProblem) {
  const SdpProblem p = testgen::randomFeasibleSdp(41, 10, {6, 4});
  SolverOptions o;
  o.gap_tolerance = 1e-6;
  const SolverResult a = IpmSolver(o).solve(p);
  SdpProblem q = p;
  const double s = 1e-4;
  q.c *= s;
  o.gap_offset = s;
  const SolverResult b = IpmSolver(o).solve(q);
  ASSERT_EQ(a.status, SolverStatus::kOptimal);
  ASSERT_EQ(b.status, SolverStatus::kOptimal);
  // b's reported gap is the recomputed one with the offset
  const double pobj = q.c.dot(b.x), dobj = innerProduct(q.matrix(0), b.Y);
  const double gap = std::max(std::fabs(pobj - dobj), innerProduct(b.Z, b.Y)) / (s + std::fabs(pobj) + std::fabs(dobj));
  EXPECT_NEAR(b.relative_gap, gap, 1e-12 + 1e-9 * gap);
  EXPECT_LT(b.relative_gap, 1e-6);
  // which is the original problem's: the objectives agree to its tolerance
  EXPECT_NEAR(b.primal_objective / s, a.primal_objective, 1e-5 * (1.0 + std::fabs(a.primal_objective)));
}

// The adaptive step fraction (the controller's 0.99) reaches the same optimum as the fixed 0.95
// on random SDPs, verified feasible, in about as many iterations: on these well-centred random
// instances the rule is neutral (measured 148 against 148 in all, +-1 per instance either way;
// where a stop lands is rounding-sensitive, hence the 5 % margin); its gain is on the
// controller's problems (docs/performance.md).
TEST(IpmSolver, AdaptiveStepFractionSameOptimumNoMoreIterations) {
  int fixed_total = 0, adaptive_total = 0;
  for (unsigned seed = 50; seed < 60; ++seed) {
    const SdpProblem p = testgen::randomFeasibleSdp(seed, 4 + seed % 9, {5, 3, -2});
    SolverOptions o;
    const SolverResult a = IpmSolver(o).solve(p);
    o.max_step_fraction = 0.99;
    const SolverResult b = IpmSolver(o).solve(p);
    ASSERT_EQ(a.status, SolverStatus::kOptimal) << seed;
    ASSERT_EQ(b.status, SolverStatus::kOptimal) << seed;
    EXPECT_NEAR(b.primal_objective, a.primal_objective, 1e-7 * (1 + std::fabs(a.primal_objective))) << seed;
    EXPECT_GE(minEigenvalue(p.slack(b.x)), -1e-9) << seed;
    fixed_total += a.iterations;
    adaptive_total += b.iterations;
  }
  EXPECT_LE(adaptive_total, 1.05 * fixed_total);
}

// SolverOptions::sigma_exponent changes the path only: with the linear centring rule (1) and
// Mehrotra's cubic one (3, the default) random feasible SDPs reach the same optimum (both stop at
// relative gap 1e-9: objectives agree to 1e-7 relative), and the option does reach the iteration
// (the iteration counts differ on some of them).
TEST(IpmSolver, SigmaExponentChangesThePathNotTheOptimum) {
  int differ = 0;
  for (unsigned seed = 40; seed < 46; ++seed) {
    const SdpProblem p = testgen::randomFeasibleSdp(seed, 14, {6, 5, 4});
    SolverOptions lin;
    lin.sigma_exponent = 1.0;
    const SolverResult a = IpmSolver().solve(p), b = IpmSolver(lin).solve(p);
    ASSERT_EQ(a.status, SolverStatus::kOptimal) << seed;
    ASSERT_EQ(b.status, SolverStatus::kOptimal) << seed;
    EXPECT_NEAR(b.primal_objective, a.primal_objective, 1e-7 * (1 + std::fabs(a.primal_objective))) << seed;
    differ += a.iterations != b.iterations;
  }
  EXPECT_GT(differ, 0);
}

namespace {

// min t + s  s.t.  [t, (M u - b)'; M u - b, I3] >= 0 (t >= |M u - b|^2)  and  s I2 - diag(u) >= 0,
// variables (u1, u2, t, s): b enters F_0 only, and d = (0, 0, t, s) is a recession direction
// (F(d) = [t, 0; 0, 0] and s I2, both >= 0 for t, s > 0), the structure of the LMI controller's
// problem (docs/controller.md, choice 15).
SdpProblem arrowWithRay(const Eigen::Vector3d& b) {
  Eigen::Matrix<double, 3, 2> M;
  M << 1.0, 0.5, -0.3, 2.0, 0.7, -1.0;
  LmiProblem lp;
  const int u1 = lp.addScalar("u1"), u2 = lp.addScalar("u2"), t = lp.addScalar("t"), s = lp.addScalar("s");
  LmiBlock& arrow = lp.addLmi(4, "arrow");
  arrow.set(0, 0, lp.scalar(t));
  for (int r = 0; r < 3; ++r) {
    AffineExpr w = AffineExpr(-b[r]);
    w += AffineExpr::variable(u1, M(r, 0));
    w += AffineExpr::variable(u2, M(r, 1));
    arrow.set(0, 1 + r, w);
  }
  arrow.setIdentity(1, 3);
  LmiBlock& maxu = lp.addLmi(2, "s I - diag(u)");
  AffineExpr d1 = lp.scalar(s), d2 = lp.scalar(s);
  d1 -= lp.scalar(u1);
  d2 -= lp.scalar(u2);
  maxu.set(0, 0, d1);
  maxu.set(1, 1, d2);
  lp.addObjective(lp.scalar(t));
  lp.addObjective(lp.scalar(s));
  return lp.toSdp();
}

// A well-centred interior point of the problem for b1 (the solver's checkpoint at gap 0.1), as
// the controller carries it to the next step.
WarmStart arrowCheckpoint(const Eigen::Vector3d& b1) {
  SolverOptions o;
  o.checkpoint_gap = 0.1;
  const SolverResult r = IpmSolver(o).solve(arrowWithRay(b1));
  EXPECT_EQ(r.status, SolverStatus::kOptimal);
  EXPECT_EQ(r.checkpoint.x.size(), 4);
  return r.checkpoint;
}

// The smallest eigenvalue over the blocks of Z(x) - margin Zw.
double marginEigenvalue(const SdpProblem& p, const Eigen::VectorXd& x, const std::vector<Eigen::MatrixXd>& Zw,
                        double margin) {
  std::vector<Eigen::MatrixXd> s = p.slack(x);
  for (size_t b = 0; b < s.size(); ++b) s[b] -= margin * Zw[b];
  return minEigenvalue(s);
}

}  // namespace

// WarmStart::ray: the warm point of a changed F_0, infeasible for it, is moved along the ray by
// the smallest step (to the documented 5 %) at which every block's slack dominates ray_margin
// times the warm Z, checked here by eigenvalues; the solve starts primal feasible there (zero
// iterations: the start itself) and ends at the cold solve's optimum.
TEST(IpmSolver, WarmStartRayRestoresPrimalFeasibility) {
  const Eigen::Vector3d b1(1.0, -0.5, 0.8), b2(2.5, 1.5, -1.0);
  WarmStart w = arrowCheckpoint(b1);
  const SdpProblem p = arrowWithRay(b2);
  w.ray = Eigen::VectorXd::Zero(4);
  w.ray[2] = w.x[2];
  w.ray[3] = w.x[3];
  ASSERT_GT(w.ray[2], 0.0);
  ASSERT_GT(w.ray[3], 0.0);
  for (double margin : {0.3, 0.6}) {
    w.ray_margin = margin;
    // the unmoved warm point lacks the margin in the new problem (it is even infeasible)
    ASSERT_LT(minEigenvalue(p.slack(w.x)), 0.0);
    SolverOptions zero;
    zero.max_iterations = 0;
    const SolverResult start = IpmSolver(zero).solve(p, &w);
    EXPECT_LT(start.primal_infeasibility, 1e-14) << margin;
    // x = x_w + a d, a > 0: u unchanged, t and s scaled by the same 1 + a
    EXPECT_EQ(start.x[0], w.x[0]);
    EXPECT_EQ(start.x[1], w.x[1]);
    const double a = (start.x[2] - w.x[2]) / w.x[2];
    EXPECT_GT(a, 0.0);
    EXPECT_NEAR((start.x[3] - w.x[3]) / w.x[3], a, 1e-12 * (1.0 + a));
    // the margin holds at a, and fails 6 % below it (the bisection's 5 %)
    EXPECT_GE(marginEigenvalue(p, start.x, w.Z, margin), -1e-12);
    EXPECT_LT(marginEigenvalue(p, w.x + (a / 1.06) * w.ray, w.Z, margin), 0.0);
    const SolverResult cold = IpmSolver().solve(p);
    const SolverResult warm = IpmSolver().solve(p, &w);
    ASSERT_EQ(cold.status, SolverStatus::kOptimal);
    ASSERT_EQ(warm.status, SolverStatus::kOptimal);
    EXPECT_NEAR(warm.primal_objective, cold.primal_objective, 1e-7 * (1.0 + std::fabs(cold.primal_objective)));
  }
}

// A ray along which the margin is never reached (F(d) <= 0 here) leaves the warm start as it is:
// the solve is bitwise that without the ray. A bad ray or margin is an error naming the field.
TEST(IpmSolver, WarmStartRayThatCannotRestoreIsIgnoredAndBadRaysAreRejected) {
  const Eigen::Vector3d b1(1.0, -0.5, 0.8), b2(2.5, 1.5, -1.0);
  WarmStart w = arrowCheckpoint(b1);
  const SdpProblem p = arrowWithRay(b2);
  const SolverResult plain = IpmSolver().solve(p, &w);
  w.ray = Eigen::VectorXd::Zero(4);
  w.ray[2] = -w.x[2];
  w.ray[3] = -w.x[3];
  const SolverResult ignored = IpmSolver().solve(p, &w);
  EXPECT_EQ(ignored.status, plain.status);
  EXPECT_EQ(ignored.iterations, plain.iterations);
  EXPECT_EQ(ignored.x, plain.x);
  EXPECT_EQ(ignored.primal_objective, plain.primal_objective);
  auto expectError = [&](const WarmStart& bad, const std::string& field) {
    try {
      IpmSolver().solve(p, &bad);
      ADD_FAILURE() << "no error for a bad " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  WarmStart bad = w;
  bad.ray = Eigen::VectorXd::Ones(3);
  expectError(bad, "WarmStart::ray must have one finite entry per variable (4), got 3");
  bad.ray = Eigen::VectorXd::Ones(4);
  bad.ray[1] = std::numeric_limits<double>::quiet_NaN();
  expectError(bad, "non-finite");
  bad.ray = Eigen::VectorXd::Ones(4);
  for (double m : {0.0, -0.5, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    bad.ray_margin = m;
    expectError(bad, "WarmStart::ray_margin must be in (0, 1]");
  }
}

// unmetTolerances names the tolerances the returned point misses, with the result's own values:
// none for an optimal result; for a near_optimal one (the dual tolerance set out of reach, so
// the iteration stalls after a primal-feasible point with a small gap) the dual residual.
TEST(IpmSolver, UnmetTolerancesNameWhatANonOptimalResultMisses) {
  const SdpProblem p = testgen::randomFeasibleSdp(3, 12, {6, 4, 3});
  SolverOptions o;
  const SolverResult opt = IpmSolver(o).solve(p);
  ASSERT_EQ(opt.status, SolverStatus::kOptimal);
  EXPECT_TRUE(unmetTolerances(opt, o).empty());

  o.dual_feasibility_tolerance = 1e-30;  // below the rounding of F*(Y)
  const SolverResult near = IpmSolver(o).solve(p);
  ASSERT_EQ(near.status, SolverStatus::kNearOptimal) << toString(near.status);
  const std::vector<UnmetTolerance> missed = unmetTolerances(near, o);
  ASSERT_FALSE(missed.empty());
  bool dual = false;
  for (const UnmetTolerance& t : missed) {
    const std::string name = t.name;
    if (name == "dual_infeasibility") {
      dual = true;
      EXPECT_EQ(t.value, near.dual_infeasibility);
      EXPECT_EQ(t.tolerance, 1e-30);
    } else if (name == "gap") {
      EXPECT_EQ(t.value, near.relative_gap);
      EXPECT_GE(t.value, o.gap_tolerance);
    } else {
      EXPECT_EQ(name, "primal_infeasibility");
      EXPECT_EQ(t.value, near.primal_infeasibility);
      EXPECT_GE(t.value, o.feasibility_tolerance);
    }
  }
  EXPECT_TRUE(dual);
  // a near_optimal point is primal feasible with a gap below near_optimal_gap
  EXPECT_LT(near.primal_infeasibility, o.feasibility_tolerance);
  EXPECT_LT(near.relative_gap, o.near_optimal_gap);

  o = SolverOptions{};
  o.max_iterations = 2;  // stopped far from the optimum: the gap is missed
  const SolverResult early = IpmSolver(o).solve(p);
  ASSERT_EQ(early.status, SolverStatus::kMaxIterations);
  const std::vector<UnmetTolerance> early_missed = unmetTolerances(early, o);
  ASSERT_FALSE(early_missed.empty());
  EXPECT_STREQ(early_missed[0].name, "gap");
  EXPECT_EQ(early_missed[0].value, early.relative_gap);
}

// SolverResult::timings: every phase non-negative, the iterations' phases timed when there were
// iterations, and the phases together the solve's time: the phases tile the interval from
// solve()'s start to its last boundary, which contains the interval solve_time_ms measures and
// lies within the caller's clock readings around the call (the same steady clock).
TEST(IpmSolver, PhaseTimingsAccountForTheSolve) {
  const SdpProblem p = testgen::randomFeasibleSdp(4, 20, {8, 6, 5});
  IpmSolver solver;
  for (int k = 0; k < 2; ++k) {  // the second solve re-uses the prepared pattern
    const auto before = std::chrono::steady_clock::now();
    const SolverResult r = solver.solve(p);
    const double outer = std::chrono::duration<double>(std::chrono::steady_clock::now() - before).count();
    ASSERT_EQ(r.status, SolverStatus::kOptimal);
    const PhaseTimings& t = r.timings;
    EXPECT_EQ(t.iterations, r.iterations);
    EXPECT_EQ(t.solves, 1);
    for (double v : {t.prepare, t.start, t.factorize, t.residuals, t.termination, t.schur, t.schur_factorize,
                     t.predictor, t.corrector, t.step_lengths, t.update, t.finish})
      EXPECT_GE(v, 0.0);
    ASSERT_GT(r.iterations, 0);
    for (double v : {t.factorize, t.residuals, t.schur, t.predictor, t.corrector, t.step_lengths, t.update})
      EXPECT_GT(v, 0.0);
    EXPECT_GE(t.total(), 1e-3 * r.solve_time_ms * (1 - 1e-12));
    EXPECT_LE(t.total(), outer * (1 + 1e-12));
    PhaseTimings sum = t;
    sum += t;
    EXPECT_DOUBLE_EQ(sum.total(), 2.0 * t.total());
    EXPECT_EQ(sum.iterations, 2 * t.iterations);
    EXPECT_EQ(sum.solves, 2);
  }
}
