// The paper's LMI controllers: problem structure, a posteriori certificates of returned solutions
// (by direct matrix computation), agreement with CSDP on the online problems, SDPA round trip of
// an online problem, invalid input and the fallback path.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>

#include "lmi_test_model.hpp"
#include "scv/common/config.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/sdp/csdp_reference.hpp"
#include "scv/sdp/ipm_solver.hpp"
#include "scv/sdp/sdpa_io.hpp"

using namespace scv::control;
using namespace scv::sdp;
using scv::control::testgen::designContext;

namespace {

const Eigen::Vector4d kStepError(-1.0, 0.0, 0.0, 0.0);  // x - x_ref at the start of the 1 m step

using testgen::tightOptions;

// A mid-transient error history (taken from a closed-loop run's neighbourhood: 0.6 m still to go,
// pitched and moving).
void midTransient(Eigen::Vector4d& e0, std::vector<Eigen::Vector4d>& past) {
  e0 << -0.6, 1.2, 0.015, -0.4;
  past = {Eigen::Vector4d(-0.62, 1.1, 0.014, -0.3), Eigen::Vector4d(-0.66, 0.9, 0.012, -0.2),
          Eigen::Vector4d(-0.7, 0.6, 0.01, 0.0)};
}

}  // namespace

TEST(LmiOnlineProblem, TwelveLmisForNEquals3AndTheDelayReduction) {
  const ControllerContext ctx = designContext();
  ASSERT_EQ(ctx.model.A.size(), 4u);
  ASSERT_EQ(ctx.model.d, 3);
  LmiControllerConfig cfg;
  cfg.horizon = 3;
  const LmiOnlineProblem p(ctx.model, cfg, ctx.V);
  EXPECT_EQ(p.numLmis(), 12);         // per vertex: eq. 27, eq. 28, eq. 30
  EXPECT_EQ(p.delayMap().rows(), 2);  // Pd = Cd' Pd~ Cd with 2x2 Pd~
  // U (6) + lambda1 + lambda2 + Q (10) + Kd~ (3) + Y1 (8) + Y2 (4)
  EXPECT_EQ(p.numDecisionVariables(), 33);
  cfg.horizon = 0;
  EXPECT_EQ(LmiOnlineProblem(ctx.model, cfg, ctx.V).numLmis(), 5);  // one terminal bound + 4 decrease
}

// Certificates: lambda1 bounds the predicted stage cost and lambda2 the terminal functional at
// every vertex, and Delta V <= -(|e|^2_Qbar + |du|^2_Rbar) at every vertex under (K1, K2).
class Certificates : public ::testing::TestWithParam<std::tuple<int, std::string, bool>> {};

TEST_P(Certificates, HoldByDirectComputation) {
  const auto [N, lyap, mid] = GetParam();
  const ControllerContext ctx = designContext();
  LmiControllerConfig cfg;
  cfg.horizon = N;
  cfg.lyapunov = lyap;
  const LmiOnlineProblem prob(ctx.model, cfg, ctx.V);
  Eigen::Vector4d e0 = kStepError;
  std::vector<Eigen::Vector4d> past(3, kStepError);
  if (mid) midTransient(e0, past);
  const SdpProblem sdp = prob.build(e0, past);
  const SolverResult r = IpmSolver(tightOptions()).solve(sdp);
  // near_optimal: primal feasible, gap < 1e-5 (the certificates below are what matters).
  ASSERT_TRUE(r.status == SolverStatus::kOptimal || r.status == SolverStatus::kNearOptimal) << toString(r.status);
  const LmiSolution s = prob.extract(r.x);
  ASSERT_TRUE(s.finite());
  const auto c = prob.certify(s, e0, past);
  // The optimum is on the boundary: margins are >= 0 up to the solver's tolerance (1e-8 relative,
  // with a factor 100 for the conditioning of Q^-1).
  EXPECT_GE(c.stage_cost_margin, -1e-6 * (1.0 + s.lambda1));
  EXPECT_GE(c.terminal_margin, -1e-6 * (1.0 + s.lambda2));
  EXPECT_LE(c.decrease_max_eig, 1e-6 * c.decrease_scale);
  EXPECT_GT(s.lambda2, 0.0);
  // The bound lambda1 + lambda2 + |e(k)|^2_Qbar is the objective.
  EXPECT_NEAR(r.primal_objective, s.lambda1 + s.lambda2, 1e-9 * (1 + r.primal_objective));
}

INSTANTIATE_TEST_SUITE_P(Horizons, Certificates,
                         ::testing::Values(std::make_tuple(1, "common", false), std::make_tuple(2, "common", false),
                                           std::make_tuple(3, "common", false), std::make_tuple(4, "common", false),
                                           std::make_tuple(3, "common", true), std::make_tuple(3, "vertex", false),
                                           std::make_tuple(0, "common", false)));

TEST(LmiOnlineProblem, AgreesWithCsdpOnTheOnlineProblem) {
  // Online problems on which CSDP reports success (return code 0); on others (e.g. N = 3 mid
  // transient) it stops with "partial success" and its number is not a reference.
  const ControllerContext ctx = designContext();
  struct Instance {
    int N;
    bool mid;
  };
  for (const Instance inst :
       {Instance{3, false}, Instance{2, false}, Instance{1, true}, Instance{0, true}, Instance{4, false}}) {
    LmiControllerConfig cfg;
    cfg.horizon = inst.N;
    const LmiOnlineProblem prob(ctx.model, cfg, ctx.V);
    Eigen::Vector4d e0 = kStepError;
    std::vector<Eigen::Vector4d> past(3, kStepError);
    if (inst.mid) midTransient(e0, past);
    const SdpProblem sdp = prob.build(e0, past);
    const SolverResult ours = IpmSolver(tightOptions()).solve(sdp);
    const CsdpResult ref = solveWithCsdp(sdp);
    ASSERT_EQ(ref.return_code, 0) << "N " << inst.N << " CSDP: " << csdpReturnCodeName(ref.return_code);
    ASSERT_TRUE(ours.status == SolverStatus::kOptimal || ours.status == SolverStatus::kNearOptimal)
        << "N " << inst.N << ": " << toString(ours.status);
    EXPECT_LE(std::fabs(ours.primal_objective - ref.primal_objective), 1e-6 * std::fabs(ref.primal_objective))
        << "N " << inst.N;
    // independent feasibility check of our point on the assembled blocks
    double scale = 0.0;
    for (const auto& b : sdp.matrix(0)) scale = std::max(scale, b.norm());
    EXPECT_GE(minEigenvalue(sdp.slack(ours.x)), -1e-9 * (1.0 + scale)) << "N " << inst.N;
  }
}

TEST(LmiOnlineProblem, SdpaRoundTripOfAnOnlineProblemSolvesToTheSameOptimum) {
  const ControllerContext ctx = designContext();
  LmiControllerConfig cfg;
  const LmiOnlineProblem prob(ctx.model, cfg, ctx.V);
  const SdpProblem sdp = prob.build(kStepError, std::vector<Eigen::Vector4d>(3, kStepError));
  std::ostringstream out;
  writeSdpa(out, sdp);
  std::istringstream in(out.str());
  const SdpProblem back = readSdpa(in, "mem");
  const SolverResult a = IpmSolver(tightOptions()).solve(sdp), b = IpmSolver(tightOptions()).solve(back);
  ASSERT_TRUE(a.status == SolverStatus::kOptimal || a.status == SolverStatus::kNearOptimal);
  EXPECT_EQ(a.primal_objective, b.primal_objective);  // same doubles in, same iterations out
}

TEST(LmiController, RejectsNanStateAndHoldsTheLastCommand) {
  const ControllerContext ctx = designContext();
  LmiControllerConfig cfg;
  cfg.time_budget_ms = 0.0;
  LmiController c(LmiController::Kind::kFcv, ctx, cfg);
  ControlInput in;
  in.x_ref << 1.0, 0.0, 0.0, 0.0;
  const ControlOutput first = c.step(in);
  ASSERT_TRUE(first.u.allFinite());
  in.step = 1;
  in.x[1] = std::nan("");
  const ControlOutput bad = c.step(in);
  EXPECT_EQ(bad.status, ControllerStatus::kInvalidInput);
  EXPECT_EQ(bad.u, first.u);
  in.x[1] = 0.0;
  in.x_ref[0] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(c.step(in).status, ControllerStatus::kInvalidInput);
}

TEST(LmiController, InfeasibleProblemTakesTheFallbackPath) {
  // The paper's matrices as printed make the robust problem infeasible (model notes).
  const ControllerContext ctx = designContext({"model.variant=as-printed"});
  LmiControllerConfig cfg;
  cfg.time_budget_ms = 0.0;
  LmiController c(LmiController::Kind::kFcv, ctx, cfg);
  ControlInput in;
  in.x_ref << 1.0, 0.0, 0.0, 0.0;
  for (int k = 0; k < 5; ++k) {
    in.step = k;
    const ControlOutput out = c.step(in);
    EXPECT_EQ(out.status, ControllerStatus::kFallback) << "step " << k << " solver " << toString(c.lastResult().status);
    EXPECT_TRUE(out.u.allFinite());
  }
  EXPECT_NE(c.lastResult().status, SolverStatus::kOptimal);
}

TEST(LmiController, TimeBudgetExceededReportsTimeoutAndAppliesTheCertifiedLaw) {
  const ControllerContext ctx = designContext();
  LmiControllerConfig cfg;
  cfg.time_budget_ms = 1e-4;  // far below one IPM iteration
  LmiController c(LmiController::Kind::kFcv, ctx, cfg);
  ASSERT_TRUE(c.hasCertifiedLaw());  // the offline design
  ControlInput in;
  in.x_ref << 1.0, 0.0, 0.0, 0.0;
  const ControlOutput out = c.step(in);
  EXPECT_EQ(out.status, ControllerStatus::kTimeout);
  const Eigen::Vector4d e = in.x - in.x_ref;
  const Eigen::Vector2d expect = ctx.model.u_trim + c.certifiedK1() * e + c.certifiedK2() * e;
  EXPECT_LT((out.u - expect).norm(), 1e-12);
}

// Real time: the mpc service passes the wall-clock window left before the gateway applies the
// command (ControlInput::time_left_ms); the budget is the smaller of it and the configured one. The
// same first step solves with a configured budget and no window (9 iterations, ~1-2 ms here; the
// budget is 500 ms rather than the default 6 so that a loaded test machine cannot make it time
// out), and times out with a 1e-4 ms window, applying the certified law; a window never lengthens
// a budget that is off (0: lockstep, virtual time).
TEST(LmiController, RealTimeWindowCutsTheBudget) {
  const ControllerContext ctx = designContext();
  LmiControllerConfig cfg;
  ASSERT_GT(cfg.time_budget_ms, 1.0);  // the default is on
  cfg.time_budget_ms = 500.0;
  ControlInput in;
  in.x_ref << 1.0, 0.0, 0.0, 0.0;
  {
    LmiController c(LmiController::Kind::kFcv, ctx, cfg);
    in.time_left_ms = 0.0;
    const ControlOutput out = c.step(in);
    EXPECT_EQ(out.status, ControllerStatus::kNotReady) << toString(out.status);  // solved (not ready: no history)
    EXPECT_EQ(c.lastResult().status, SolverStatus::kOptimal);
  }
  {
    LmiController c(LmiController::Kind::kFcv, ctx, cfg);
    in.time_left_ms = 1e-4;
    const ControlOutput out = c.step(in);
    EXPECT_EQ(out.status, ControllerStatus::kTimeout);
    const Eigen::Vector4d e = in.x - in.x_ref;
    EXPECT_LT((out.u - (ctx.model.u_trim + c.certifiedK1() * e + c.certifiedK2() * e)).norm(), 1e-12);
  }
  {
    cfg.time_budget_ms = 0.0;
    LmiController c(LmiController::Kind::kFcv, ctx, cfg);
    in.time_left_ms = 1e-4;
    const ControlOutput out = c.step(in);
    EXPECT_EQ(c.lastResult().status, SolverStatus::kOptimal) << toString(out.status);
  }
}

TEST(LmiController, SfcIsAFixedMemoryStateFeedback) {
  const ControllerContext ctx = designContext();
  LmiController c(LmiController::Kind::kSfc, ctx, LmiControllerConfig{});
  ASSERT_TRUE(c.hasCertifiedLaw());
  ControlInput in;
  in.x_ref << 1.0, 0.0, 0.0, 0.0;
  std::vector<Eigen::Vector4d> hist;
  for (int k = 0; k < 6; ++k) {
    in.step = k;
    in.x << 0.1 * k, 0.05 * k, 0.001 * k, 0.0;
    hist.push_back(in.x - in.x_ref);
    const ControlOutput out = c.step(in);
    const Eigen::Vector4d ed = hist[std::max(0, k - 3)];
    const Eigen::Vector2d expect = ctx.model.u_trim + c.certifiedK1() * hist.back() + c.certifiedK2() * ed;
    EXPECT_LT((out.u - expect).norm(), 1e-12) << "step " << k;
    EXPECT_EQ(out.status, k < 3 ? ControllerStatus::kNotReady : ControllerStatus::kOk);
  }
}

TEST(LmiControllerConfig, UnknownKeyAndBadValuesNameTheKey) {
  YAML::Node mpc = YAML::Load("{horizon: 3, lmi: {q_weight: [1, 1, 1, 1]}}");
  try {
    (void)parseLmiControllerConfig(mpc, "s.yaml");
    FAIL() << "no exception";
  } catch (const scv::common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("mpc.lmi.q_weight"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parseLmiControllerConfig(YAML::Load("{lmi: {r_weights: [1, -1]}}"), "s.yaml"), scv::common::ConfigError);
  EXPECT_THROW(parseLmiControllerConfig(YAML::Load("{lmi: {lyapunov: both}}"), "s.yaml"), scv::common::ConfigError);
  const LmiControllerConfig c =
      parseLmiControllerConfig(YAML::Load("{horizon: 6, lmi: {time_budget_ms: 0}}"), "s.yaml");
  EXPECT_EQ(c.horizon, 6);
  EXPECT_EQ(c.time_budget_ms, 0.0);
}
