// The controller's exact speed-ups (docs/controller.md, choice 15): the normalised online problem
// maps back to the paper's problem's optimum, and the warm-started controller applies the same
// moves as the cold one on the same error histories, in fewer IPM iterations.
#include <gtest/gtest.h>

#include <cmath>

#include "lmi_test_model.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/model/plant.hpp"
#include "scv/sdp/csdp_reference.hpp"
#include "scv/sdp/ipm_solver.hpp"

using namespace scv::control;
using namespace scv::sdp;

namespace {

using scv::control::testgen::tightOptions;
using scv::control::testgen::usable;

}  // namespace

// For histories of very different size (a 1 m step, 1 cm, 30 m, a mid-transient one) the problem
// for the normalised history, solved and mapped back by scaleSolution, gives the optimum of the
// paper's problem: the objectives agree with a direct solve and with CSDP, the mapped point is
// feasible for the unnormalised LMIs (eigenvalues of the assembled blocks) and its certificates hold.
TEST(LmiOnlineProblem, NormalisedProblemMapsBackToThePapersOptimum) {
  const ControllerContext ctx = testgen::designContext();
  struct Case {
    int N;
    std::string lyapunov;
    double scale;
    bool mid;
  };
  const Case cases[] = {{3, "common", 1.0, false}, {3, "common", 0.01, false}, {3, "common", 30.0, false},
                        {3, "common", 1.0, true},  {2, "common", 0.2, true},   {3, "vertex", 0.05, false},
                        {0, "common", 3.0, true}};
  for (const Case& cs : cases) {
    LmiControllerConfig cfg;
    cfg.horizon = cs.N;
    cfg.lyapunov = cs.lyapunov;
    const LmiOnlineProblem prob(ctx.model, cfg, ctx.V);
    Eigen::Vector4d e0(-1.0, 0.0, 0.0, 0.0);
    std::vector<Eigen::Vector4d> past(3, e0);
    if (cs.mid) {
      e0 << -0.6, 1.2, 0.015, -0.4;
      past = {Eigen::Vector4d(-0.62, 1.1, 0.014, -0.3), Eigen::Vector4d(-0.66, 0.9, 0.012, -0.2),
              Eigen::Vector4d(-0.7, 0.6, 0.01, 0.0)};
    }
    e0 *= cs.scale;
    for (auto& p : past) p *= cs.scale;
    const std::string what = "N " + std::to_string(cs.N) + " " + cs.lyapunov + " scale " + std::to_string(cs.scale);
    const double sigma = prob.normalization(e0, past);
    double expect_sigma = e0.norm();
    for (const auto& p : past) expect_sigma = std::max(expect_sigma, p.norm());
    EXPECT_NEAR(sigma, expect_sigma, 1e-15 * expect_sigma) << what;
    std::vector<Eigen::Vector4d> past_n = past;
    for (auto& p : past_n) p /= sigma;
    const SdpProblem original = prob.build(e0, past);
    const SolverResult direct = IpmSolver(tightOptions()).solve(original);
    const SolverResult normalised = IpmSolver(tightOptions()).solve(prob.build(e0 / sigma, past_n));
    ASSERT_TRUE(usable(direct)) << what << ": " << toString(direct.status);
    ASSERT_TRUE(usable(normalised)) << what << ": " << toString(normalised.status);
    const Eigen::VectorXd x = prob.scaleSolution(normalised.x, sigma);
    const double obj = original.c.dot(x);
    EXPECT_NEAR(obj, sigma * sigma * normalised.primal_objective, 1e-12 * std::fabs(obj)) << what;
    // near_optimal points are accurate to ~1e-5 relative; optimal ones to the tolerance
    EXPECT_LE(std::fabs(obj - direct.primal_objective), 2e-5 * std::fabs(direct.primal_objective)) << what;
    double scale = 0.0;
    for (const auto& b : original.matrix(0)) scale = std::max(scale, b.norm());
    EXPECT_GE(minEigenvalue(original.slack(x)), -1e-8 * (1.0 + scale)) << what;
    const LmiSolution s = prob.extract(x);
    ASSERT_TRUE(s.finite()) << what;
    const auto c = prob.certify(s, e0, past);
    EXPECT_GE(c.stage_cost_margin, -1e-6 * (1.0 + s.lambda1)) << what;
    EXPECT_GE(c.terminal_margin, -1e-6 * (1.0 + s.lambda2)) << what;
    EXPECT_LE(c.decrease_max_eig, 1e-6 * c.decrease_scale) << what;
    const CsdpResult ref = solveWithCsdp(original);
    if (ref.return_code == 0) {  // CSDP's "partial success" is no reference (see lmi_controller_test)
      EXPECT_LE(std::fabs(obj - ref.primal_objective), 2e-5 * std::fabs(ref.primal_objective)) << what;
    }
  }
}

// scaleSolution is the congruence of choice 15: at a random (infeasible) point x, the slack of the
// problem for s e at scaleSolution(x, s) has, block by block, the inertia of the slack for e at x.
TEST(LmiOnlineProblem, ScaleSolutionMapsSlackByACongruence) {
  const ControllerContext ctx = testgen::designContext();
  LmiControllerConfig cfg;
  const LmiOnlineProblem prob(ctx.model, cfg, ctx.V);
  const Eigen::Vector4d e0(-0.6, 1.2, 0.015, -0.4);
  const std::vector<Eigen::Vector4d> past(3, Eigen::Vector4d(-0.7, 0.6, 0.01, 0.0));
  const double s = 7.0;
  std::vector<Eigen::Vector4d> past_s = past;
  for (auto& p : past_s) p *= s;
  const SdpProblem a = prob.build(e0, past), b = prob.build(s * e0, past_s);
  Eigen::VectorXd x = Eigen::VectorXd::Random(a.numVariables());
  const auto za = a.slack(x), zb = b.slack(prob.scaleSolution(x, s));
  ASSERT_EQ(za.size(), zb.size());
  for (size_t k = 0; k < za.size(); ++k) {
    // zb = D za D with D = diag(s, I) (eq. 27), diag(1, s I) (eq. 28), sqrt(s^2) I (eq. 30):
    // by Sylvester's law of inertia the numbers of negative eigenvalues are equal
    const Eigen::VectorXd ea = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(za[k]).eigenvalues();
    const Eigen::VectorXd eb = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(zb[k]).eigenvalues();
    int neg_a = 0, neg_b = 0;
    for (int i = 0; i < ea.size(); ++i) {
      neg_a += ea[i] < 0.0;
      neg_b += eb[i] < 0.0;
    }
    EXPECT_EQ(neg_a, neg_b) << "block " << k;
  }
}

// recessionDirection (the warm start's restoration ray, choice 15): at an interior point of one
// history's problem, F(d) = Z(d) - Z(0) is positive semidefinite on every block (eigenvalues, per
// form of eq. 30 and Lyapunov option), Z(x + a d) keeps growing with a, and for a large enough
// x + a d is strictly feasible for another history's problem (a mid-transient one), whose moves
// are those of x.
TEST(LmiOnlineProblem, RecessionDirectionRestoresFeasibilityForNewData) {
  const ControllerContext ctx = testgen::designContext();
  struct Case {
    std::string lyapunov;
    LmiOnlineProblem::Eq30Form form;
  };
  const Case cases[] = {{"common", LmiOnlineProblem::Eq30Form::kPaper},
                        {"common", LmiOnlineProblem::Eq30Form::kSplit},
                        {"vertex", LmiOnlineProblem::Eq30Form::kPaper}};
  for (const Case& cs : cases) {
    LmiControllerConfig cfg;
    cfg.lyapunov = cs.lyapunov;
    const LmiOnlineProblem prob(ctx.model, cfg, ctx.V, cs.form);
    const std::string what = cs.lyapunov + (cs.form == LmiOnlineProblem::Eq30Form::kSplit ? " split" : " paper");
    // the 1 m step's initial history, then a mid-transient one 2.5 times its size
    const Eigen::Vector4d e1(-1.0, 0.0, 0.0, 0.0), e2 = 2.5 * Eigen::Vector4d(-0.6, 1.2, 0.015, -0.4);
    const std::vector<Eigen::Vector4d> past1(3, e1);
    const std::vector<Eigen::Vector4d> past2 = {2.5 * Eigen::Vector4d(-0.62, 1.1, 0.014, -0.3),
                                                2.5 * Eigen::Vector4d(-0.66, 0.9, 0.012, -0.2),
                                                2.5 * Eigen::Vector4d(-0.7, 0.6, 0.01, 0.0)};
    const SdpProblem p1 = prob.build(e1, past1), p2 = prob.build(e2, past2);
    SolverOptions o = tightOptions();
    o.checkpoint_gap = 0.1;
    const SolverResult r = IpmSolver(o).solve(p1);
    ASSERT_TRUE(usable(r)) << what;
    const Eigen::VectorXd& x = r.checkpoint.x;
    ASSERT_EQ(x.size(), p1.numVariables()) << what;
    ASSERT_GT(minEigenvalue(p1.slack(x)), 0.0) << what;  // interior
    const Eigen::VectorXd d = prob.recessionDirection(x);
    const auto z0 = p1.slack(Eigen::VectorXd::Zero(x.size())), zd = p1.slack(d);
    double scale = 0.0;
    std::vector<Eigen::MatrixXd> Fd(z0.size());
    for (size_t b = 0; b < z0.size(); ++b) {
      Fd[b] = zd[b] - z0[b];
      scale = std::max(scale, Fd[b].norm());
    }
    EXPECT_GE(minEigenvalue(Fd), -1e-12 * scale) << what;
    // d keeps every entry of x but the moves, which it zeroes
    const int np = prob.numPaperVariables();
    EXPECT_EQ(prob.extract(d.head(np)).U, Eigen::VectorXd::Zero(2 * prob.horizon())) << what;
    int kept = 0;
    for (int i = 0; i < x.size(); ++i) kept += d[i] == x[i];
    EXPECT_EQ(kept, x.size() - 2 * prob.horizon()) << what;
    // the new data make x infeasible; some a <= 1e4 restores it (strictly)
    EXPECT_LT(minEigenvalue(p2.slack(x)), 0.0) << what;
    double found = -1.0;
    for (double a = 1.0; a <= 1e4 && found < 0.0; a *= 2.0)
      if (minEigenvalue(p2.slack(x + a * d)) > 0.0) found = a;
    EXPECT_GT(found, 0.0) << what;
    // and it stays feasible beyond, with the moves of x
    if (found > 0.0) {
      EXPECT_GT(minEigenvalue(p2.slack(x + 4.0 * found * d)), 0.0) << what;
    }
    EXPECT_EQ(prob.extract((x + found * d).head(np)).U, prob.extract(x.head(np)).U) << what;
  }
  // a point of the wrong size is an error naming the sizes
  LmiControllerConfig cfg;
  const LmiOnlineProblem prob(ctx.model, cfg, ctx.V);
  EXPECT_THROW(prob.recessionDirection(Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

// Replay: the cold controller runs the 1 m step in closed loop (40 steps, the transient), the
// warm-started one sees the same inputs. Both solve every step (no fallback); the moves agree to
// the accuracy of the solves and the warm one needs far fewer iterations.
TEST(LmiController, WarmStartAppliesTheColdMovesInFewerIterations) {
  const ControllerContext ctx = testgen::designContext();
  LmiControllerConfig cfg = testgen::unbudgetedConfig();
  cfg.warm_start = false;
  LmiController cold(LmiController::Kind::kFcv, ctx, cfg);
  cfg.warm_start = true;
  LmiController warm(LmiController::Kind::kFcv, ctx, cfg);
  testgen::StepLoop loop;
  int it_cold = 0, it_warm = 0;
  double worst_du = 0.0, worst_cost = 0.0;
  for (int k = 0; k < 40; ++k) {
    const ControlInput in = loop.input(k);
    const ControlOutput a = cold.step(in), b = warm.step(in);
    ASSERT_NE(a.status, ControllerStatus::kFallback) << "step " << k;
    ASSERT_NE(b.status, ControllerStatus::kFallback) << "step " << k << ": " << toString(warm.lastResult().status);
    it_cold += a.iterations;
    it_warm += b.iterations;
    worst_du = std::max(worst_du, (a.u - b.u).norm() / (1.0 + (a.u - ctx.model.u_trim).norm()));
    worst_cost = std::max(worst_cost, std::fabs(a.cost_bound - b.cost_bound) / (1.0 + std::fabs(a.cost_bound)));
    loop.advance(a.u);
  }
  // Both stop at relative gap 1e-7 (near_optimal: 1e-5) of the same problems; the moves are the
  // minimisers of a flat objective in some directions, so they agree less tightly than the cost.
  EXPECT_LE(worst_cost, 1e-5);
  EXPECT_LE(worst_du, 5e-4);  // measured 5e-5 .. 1.2e-4
  EXPECT_LT(it_warm, it_cold / 2) << "warm " << it_warm << " cold " << it_cold;
  std::printf("40 steps: iterations cold %d warm %d, worst relative du difference %.2e, cost %.2e\n", it_cold, it_warm,
              worst_du, worst_cost);
}

// lmi-ordinary ignores warm_start (its K1, K2 are not unique at the optimum: a warm-started solve
// would end elsewhere on the optimal face): with and without it, the same commands bit for bit.
TEST(LmiController, OrdinaryIgnoresWarmStart) {
  const ControllerContext ctx = testgen::designContext();
  LmiControllerConfig cfg;
  cfg.time_budget_ms = 0.0;
  cfg.warm_start = false;
  LmiController a(LmiController::Kind::kOrdinary, ctx, cfg);
  cfg.warm_start = true;
  LmiController b(LmiController::Kind::kOrdinary, ctx, cfg);
  for (int k = 0; k < 6; ++k) {
    ControlInput in;
    in.step = k;
    in.x << 0.1 * k, 0.3 * k, 0.002 * k, 0.01;
    in.x_ref << 1.0, 0.0, 0.0, 0.0;
    const ControlOutput oa = a.step(in), ob = b.step(in);
    EXPECT_EQ(oa.u, ob.u) << "step " << k;
    EXPECT_EQ(oa.iterations, ob.iterations) << "step " << k;
    EXPECT_NE(oa.status, ControllerStatus::kFallback) << "step " << k;
  }
}

// SolverOptions::stall_iterations on the problems where it matters: the paper's SDPs of the 1 m
// step's transient (lastSdp() of the warm controller's first 20 steps, as it runs them), solved cold
// with and without it. The stopped run follows the same path (its iterations are a prefix of the
// other's), so it never needs more iterations; where it stops early its point is the usable best
// iterate seen so far: primal feasible (eigenvalues of the slack, recomputed from the data) and
// within near_optimal_gap of the full run's cost. Where it does not stop early the result is the
// same, bit for bit. The early stop must actually happen on some of these instances (otherwise
// this test would check nothing).
TEST(IpmSolver, StallStopReturnsAUsablePointOfTheSamePathEarlier) {
  LmiController ctl(LmiController::Kind::kFcv, testgen::designContext(), testgen::unbudgetedConfig());
  testgen::StepLoop loop;
  SolverOptions full = tightOptions();
  SolverOptions stop = full;
  stop.stall_iterations = 2;
  int stopped_early = 0, saved = 0;
  for (int k = 0; k < 20; ++k) {
    const ControlOutput out = ctl.step(loop.input(k));
    ASSERT_TRUE(ctl.lastSdp().has_value());
    const SdpProblem& p = *ctl.lastSdp();
    const SolverResult a = IpmSolver(full).solve(p), b = IpmSolver(stop).solve(p);
    ASSERT_TRUE(usable(a)) << "step " << k << " " << toString(a.status);
    ASSERT_TRUE(usable(b)) << "step " << k << " " << toString(b.status);
    EXPECT_LE(b.iterations, a.iterations) << "step " << k;
    if (b.iterations < a.iterations) {
      ++stopped_early;
      saved += a.iterations - b.iterations;
      EXPECT_EQ(b.status, SolverStatus::kNearOptimal) << "step " << k;
      const double scale = testgen::dataScale(p);
      for (const Eigen::MatrixXd& s : p.slack(b.x))
        EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(s).eigenvalues()(0), -1e-8 * scale) << "step " << k;
      EXPECT_LE(std::fabs(b.primal_objective - a.primal_objective),
                stop.near_optimal_gap * (1.0 + std::fabs(a.primal_objective)))
          << "step " << k;
    } else {
      EXPECT_EQ(b.status, a.status) << "step " << k;
      EXPECT_EQ(b.x, a.x) << "step " << k;
    }
    loop.advance(out.u);
  }
  EXPECT_GT(stopped_early, 0);
  std::printf("20 transient steps: the stall stop ended %d solves early, %d iterations saved\n", stopped_early, saved);
}

// The warm-started controller's worst transient steps (the p99 of docs/performance.md "IPM
// iterations"): over the 1 m step's first 40 steps (every step with >= 10 iterations is among them)
// no step needs more than 16 iterations (measured 15 with the warm start's feasibility
// restoration, 16 without it, 22 with Mehrotra's cubic rule and without the stall stop), and every
// step is solved.
TEST(LmiController, WarmTransientStepsNeedFewIterations) {
  LmiController ctl(LmiController::Kind::kFcv, testgen::designContext(), testgen::unbudgetedConfig());
  testgen::StepLoop loop;
  int worst = 0, total = 0;
  for (int k = 0; k < 40; ++k) {
    const ControlOutput out = ctl.step(loop.input(k));
    ASSERT_TRUE(out.status == ControllerStatus::kOk || out.status == ControllerStatus::kNotReady)
        << "step " << k << " " << toString(ctl.lastResult().status);
    worst = std::max(worst, out.iterations);
    total += out.iterations;
    loop.advance(out.u);
  }
  EXPECT_LE(worst, 16);
  std::printf("40 steps: iterations max %d total %d\n", worst, total);
}

// A solve cut by the time budget applies the certified terminal law (the contract) and keeps the
// previous step's checkpoint as the next warm start: with the feasibility restoration it is a
// good start for the later data too. (It used to be dropped, so every later solve started cold,
// needed ~20 iterations and timed out again: one slow moment in real time turned into a run of
// terminal-law steps; docs/performance.md "Timeouts keep the warm start".) The timeouts are
// forced deterministically by a 1e-4 ms window (ControlInput::time_left_ms) at a transient step
// and at a tail step; the next step, without a window, is compared with a cold-started
// controller fed the same inputs (same problem).
TEST(LmiController, TimeoutKeepsTheWarmStart) {
  const ControllerContext ctx = testgen::designContext();
  LmiControllerConfig cfg = testgen::unbudgetedConfig();
  cfg.time_budget_ms = 500.0;  // on (a window only cuts a budget that is on), never reached here
  LmiController warm(LmiController::Kind::kFcv, ctx, cfg);
  cfg.warm_start = false;
  LmiController cold(LmiController::Kind::kFcv, ctx, cfg);
  testgen::StepLoop loop;
  // a transient step and a tail step. In the tail the restored warm start can already meet the
  // stopping rule, before the budget is looked at (0 iterations, optimal: nothing to time out);
  // the tail's forced step then moves to the next step.
  int forced[] = {10, 60};
  int timeouts = 0;
  for (int k = 0; k <= forced[1] + 1 && k <= 80; ++k) {
    ControlInput in = loop.input(k);
    const ControlOutput ref = cold.step(in);
    const bool force = k == forced[0] || k == forced[1];
    if (force) in.time_left_ms = 1e-4;
    const ControlOutput out = warm.step(in);
    if (force && k == forced[1] && out.status == ControllerStatus::kOk && warm.lastResult().iterations == 0) {
      ++forced[1];
    } else if (force) {
      ASSERT_EQ(out.status, ControllerStatus::kTimeout) << "step " << k;
      ASSERT_TRUE(out.u.allFinite());
      ++timeouts;
    } else if (k == forced[0] + 1 || k == forced[1] + 1) {
      ASSERT_EQ(out.status, ControllerStatus::kOk) << "step " << k << " " << toString(warm.lastResult().status);
      ASSERT_EQ(ref.status, ControllerStatus::kOk) << "step " << k;
      // measured: warm 12 (transient) and 0 (tail) iterations, cold 26 and 17
      EXPECT_LE(2 * out.iterations, ref.iterations)
          << "step " << k << ": warm " << out.iterations << ", cold " << ref.iterations;
      // the same problem, solved to the same tolerance
      EXPECT_LE(std::fabs(out.cost_bound - ref.cost_bound) / (1.0 + std::fabs(ref.cost_bound)), 1e-5) << "step " << k;
      std::printf("step %d after a timeout: iterations warm %d cold %d\n", k, out.iterations, ref.iterations);
    }
    loop.advance(out.u);
  }
  EXPECT_EQ(timeouts, 2);  // both forced steps timed out (the tail's within 20 steps of 60)
}
