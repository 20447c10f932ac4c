// The exact eq. 30 split of the online problem (docs/controller.md, choice 18): with E1 = Q,
// E2 = Kd~ the four blocks [S, G_i', W'; G_i, Q, 0; W, 0, D] >= 0 are replaced by
// [S - M, W'; W, D] >= 0 and [M, G_i'; G_i, Q] >= 0 with a new symmetric M. Checked here: the
// paper's block is the sum of the split blocks for any x (the algebra of the construction), the
// split's optimum is the paper's (our IPM on both, CSDP on the paper's), its point is feasible for
// the paper's LMIs by an eigenvalue check and certified, a paper-feasible point with
// M = S - W' D^-1 W is split-feasible (the converse), and the controller applies the same moves
// with and without the split.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "lmi_test_model.hpp"
#include "scv/common/config.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/model/plant.hpp"
#include "scv/sdp/csdp_reference.hpp"
#include "scv/sdp/ipm_solver.hpp"

using namespace scv::control;
using namespace scv::sdp;
using Eq30Form = LmiOnlineProblem::Eq30Form;

namespace {

// The controller's solver settings (compress_arrows as in lmi-fcv) with gap 1e-8 instead of 1e-7.
SolverOptions tightOptions() {
  SolverOptions o = testgen::tightOptions();
  o.max_step_fraction = 0.99;
  o.compress_arrows = true;
  return o;
}
using testgen::dataScale;
using testgen::usable;

struct History {
  Eigen::Vector4d e0;
  std::vector<Eigen::Vector4d> past;
  std::string name;
};

// Points of the 1 m step (its start, mid transient, near the end) and a disturbance in pitch rate.
std::vector<History> histories() {
  std::vector<History> h;
  h.push_back({Eigen::Vector4d(-1.0, 0.0, 0.0, 0.0),
               std::vector<Eigen::Vector4d>(3, Eigen::Vector4d(-1.0, 0.0, 0.0, 0.0)), "1 m step"});
  h.push_back({Eigen::Vector4d(-0.6, 1.2, 0.015, -0.4),
               {Eigen::Vector4d(-0.62, 1.1, 0.014, -0.3), Eigen::Vector4d(-0.66, 0.9, 0.012, -0.2),
                Eigen::Vector4d(-0.7, 0.6, 0.01, 0.0)},
               "mid transient"});
  h.push_back({Eigen::Vector4d(-0.05, 0.3, 0.004, 0.1),
               std::vector<Eigen::Vector4d>(3, Eigen::Vector4d(-0.06, 0.25, 0.003, 0.1)), "near the end"});
  h.push_back({Eigen::Vector4d(0.0, 0.0, 0.0, 0.5), std::vector<Eigen::Vector4d>(3, Eigen::Vector4d::Zero()),
               "pitch-rate kick"});
  return h;
}

// Index maps of the split blocks into the paper's eq. 30 block (rows g1 Q, g2 Kd~, g3 Q, g4
// lambda2 I2, g5 lambda2 I4, g6 Kd~; r = 2): block A = (g1, g2, g4, g5, g6), block B_i = (g1, g2, g3).
std::vector<int> rowsOfA(int r) {
  std::vector<int> v;
  for (int k = 0; k < 4 + r; ++k) v.push_back(k);
  for (int k = 0; k < 6 + r; ++k) v.push_back(8 + r + k);
  return v;
}
std::vector<int> rowsOfB(int r) {
  std::vector<int> v;
  for (int k = 0; k < 8 + r; ++k) v.push_back(k);
  return v;
}
Eigen::MatrixXd embed(const Eigen::MatrixXd& small, const std::vector<int>& rows, int n) {
  Eigen::MatrixXd big = Eigen::MatrixXd::Zero(n, n);
  for (size_t i = 0; i < rows.size(); ++i)
    for (size_t j = 0; j < rows.size(); ++j) big(rows[i], rows[j]) = small(i, j);
  return big;
}

}  // namespace

// Sizes, and the identity behind the split for a random (infeasible) x: the paper's eq. 30 block of
// vertex i equals block A plus block B_i, each placed on its rows. This checks every entry of the
// construction (which variable goes where, with which coefficient) independently of any solver.
TEST(LmiEq30Split, PapersBlockIsTheSumOfTheSplitBlocks) {
  const ControllerContext ctx = testgen::designContext();
  for (int N : {3, 6}) {
    LmiControllerConfig cfg;
    cfg.horizon = N;
    const LmiOnlineProblem paper(ctx.model, cfg, ctx.V);
    const LmiOnlineProblem split(ctx.model, cfg, ctx.V, Eq30Form::kSplit);
    const int r = static_cast<int>(paper.delayMap().rows());
    ASSERT_EQ(r, 2);
    EXPECT_FALSE(paper.eq30Split());
    EXPECT_TRUE(split.eq30Split());
    EXPECT_EQ(paper.numLmis(), 12);
    EXPECT_EQ(split.numLmis(), 13);  // 8 (eq. 27, 28) + one A + four B_i
    EXPECT_EQ(split.numPaperVariables(), paper.numDecisionVariables());
    EXPECT_EQ(split.numDecisionVariables(), paper.numDecisionVariables() + (4 + r) * (5 + r) / 2);  // + M: 21
    if (N == 3) {
      EXPECT_EQ(split.numDecisionVariables(), 54);
    }
    const History h = histories()[1];
    const SdpProblem p = paper.build(h.e0, h.past), s = split.build(h.e0, h.past);
    ASSERT_EQ(s.numBlocks(), 13);
    EXPECT_EQ(s.blockDim(8), 10 + 2 * r);                             // 14
    for (int i = 0; i < 4; ++i) EXPECT_EQ(s.blockDim(9 + i), 8 + r);  // 10
    std::mt19937 rng(7 + N);
    std::normal_distribution<double> g(0.0, 1.0);
    Eigen::VectorXd x(s.numVariables());
    for (int k = 0; k < x.size(); ++k) x[k] = g(rng);
    const auto zp = p.slack(x.head(paper.numDecisionVariables())), zs = s.slack(x);
    // eq. 27 / 28 blocks are the same matrices
    for (int b = 0; b < 8; ++b)
      EXPECT_LE((zp[b] - zs[b]).norm(), 1e-14 * (1.0 + zp[b].norm())) << "N " << N << " block " << b;
    const int n30 = 14 + 2 * r;
    for (int i = 0; i < 4; ++i) {
      ASSERT_EQ(zp[8 + i].rows(), n30);
      const Eigen::MatrixXd sum = embed(zs[8], rowsOfA(r), n30) + embed(zs[9 + i], rowsOfB(r), n30);
      EXPECT_LE((zp[8 + i] - sum).norm(), 1e-12 * (1.0 + zp[8 + i].norm())) << "N " << N << " vertex " << i + 1;
    }
  }
  LmiControllerConfig vertex;
  vertex.lyapunov = "vertex";
  EXPECT_THROW(LmiOnlineProblem(ctx.model, vertex, ctx.V, Eq30Form::kSplit), std::invalid_argument);
}

// The split problem's optimum is the paper's: our IPM on both and CSDP on the paper's agree, the
// split's point (its first numPaperVariables() entries) satisfies the paper's 12 LMIs (eigenvalues
// of the assembled blocks) and its certificates; the converse map M = S - W' D^-1 W turns the
// paper's optimum into a split-feasible point.
TEST(LmiEq30Split, SameOptimumAsThePapersProblemAndCsdp) {
  const ControllerContext ctx = testgen::designContext();
  for (int N : {3, 6}) {
    LmiControllerConfig cfg;
    cfg.horizon = N;
    const LmiOnlineProblem paper(ctx.model, cfg, ctx.V);
    const LmiOnlineProblem split(ctx.model, cfg, ctx.V, Eq30Form::kSplit);
    const int mp = paper.numDecisionVariables(), r = static_cast<int>(paper.delayMap().rows());
    for (const History& h0 : histories()) {
      // the normalised history, as the controller solves it (choice 15)
      const double sigma = paper.normalization(h0.e0, h0.past);
      History h = h0;
      h.e0 /= sigma;
      for (auto& q : h.past) q /= sigma;
      const std::string what = "N " + std::to_string(N) + ", " + h.name;
      const SdpProblem p = paper.build(h.e0, h.past), s = split.build(h.e0, h.past);
      const SolverResult rp = IpmSolver(tightOptions()).solve(p);
      const SolverResult rs = IpmSolver(tightOptions()).solve(s);
      const CsdpResult ref = solveWithCsdp(p);
      ASSERT_TRUE(usable(rp)) << what << ": " << toString(rp.status);
      ASSERT_TRUE(usable(rs)) << what << ": " << toString(rs.status);
      const Eigen::VectorXd xp = rs.x.head(mp);
      const double obj = p.c.dot(xp);
      EXPECT_NEAR(obj, rs.primal_objective, 1e-12 * std::fabs(obj)) << what;  // M is not in the objective
      // Both of ours stop at relative gap <= 1e-7 (optimal at 1e-8, or near_optimal after a stall
      // at 1e-8 .. 1e-7: measured); they agree to <= 8e-9 (measured), the bound is the brief's 1e-6.
      EXPECT_NEAR(obj, rp.primal_objective, 1e-6 * std::fabs(rp.primal_objective)) << what;
      // CSDP ("success" only; "partial success" is no reference): its dual objective F_0 . Y. Its x
      // is infeasible by up to 3e-9 (smallest eigenvalue, measured) and on these ill-conditioned
      // problems that moves c'x by up to 1e-5 (the pitch-rate kick: c'x 2.0823926, F_0 . Y
      // 2.0824128, ours 2.0824128), while F_0 . Y agrees with our objectives to <= 1.2e-7.
      if (ref.optimal()) {
        EXPECT_NEAR(obj, ref.dual_objective, 1e-6 * std::fabs(ref.dual_objective)) << what;
        EXPECT_NEAR(rp.primal_objective, ref.dual_objective, 1e-6 * std::fabs(ref.dual_objective)) << what;
      }
      // Feasible for the paper's LMIs: each paper block is the sum of split blocks, each of which
      // the solver keeps >= -1e-9 (1 + |F_0|) (its primal residual), so -1e-8 * scale is a margin
      // of 10 for the sum of two such residuals and rounding.
      EXPECT_GE(minEigenvalue(p.slack(xp)), -1e-8 * dataScale(p)) << what;
      const LmiSolution sol = paper.extract(xp);
      ASSERT_TRUE(sol.finite()) << what;
      // the applied move du(k): fixed by the optimum, up to the solves' accuracy along flat directions
      const Eigen::Vector2d du_p = rp.x.segment<2>(0), du_s = xp.segment<2>(0);
      const double du_rel = (du_p - du_s).norm() / (1.0 + du_p.norm());
      const auto c = paper.certify(sol, h.e0, h.past);
      // as in LmiController.* (1e-8 relative solves, a factor 100 for the conditioning of Q^-1)
      EXPECT_GE(c.stage_cost_margin, -1e-6 * (1.0 + sol.lambda1)) << what;
      EXPECT_GE(c.terminal_margin, -1e-6 * (1.0 + sol.lambda2)) << what;
      EXPECT_LE(c.decrease_max_eig, 1e-6 * c.decrease_scale) << what;
      // Converse: from the paper's optimum, M = S - W' D^-1 W (read from block A at M = 0) is
      // split-feasible. The IPM's point is interior (D > 0); B_i's smallest eigenvalue is then the
      // paper block's Schur complement up to the conditioning of D and Q, hence the relative bound.
      Eigen::VectorXd xs = Eigen::VectorXd::Zero(s.numVariables());
      xs.head(mp) = rp.x;
      const Eigen::MatrixXd A0 = s.slack(xs)[8];
      const int nS = 4 + r;
      const Eigen::MatrixXd Wm = A0.bottomLeftCorner(6 + r, nS), D = A0.bottomRightCorner(6 + r, 6 + r);
      const Eigen::MatrixXd M = A0.topLeftCorner(nS, nS) - Wm.transpose() * D.llt().solve(Wm);
      int k = mp;  // M's variables: upper triangle, row-major (SymMatrixVar), after the paper's
      for (int i = 0; i < nS; ++i)
        for (int j = i; j < nS; ++j) xs[k++] = 0.5 * (M(i, j) + M(j, i));
      ASSERT_EQ(k, s.numVariables());
      const auto zs = s.slack(xs);
      for (int b = 8; b < 13; ++b)
        EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(zs[b]).eigenvalues().minCoeff(),
                  -1e-7 * (1.0 + zs[b].norm()))
            << what << " block " << b;
      std::printf(
          "%s: objective paper %.10e split %.10e csdp %.10e (%s), iterations paper %d split %d (%s / %s, gaps %.0e / "
          "%.0e), du(k) %.1e apart\n",
          what.c_str(), rp.primal_objective, obj, ref.primal_objective, csdpReturnCodeName(ref.return_code),
          rp.iterations, rs.iterations, toString(rp.status), toString(rs.status), rp.relative_gap, rs.relative_gap,
          du_rel);
    }
  }
}

// The closed loop is the same: two lmi-fcv controllers (N = 3, warm-started, as deployed), split
// and unsplit, each in its own loop over the 1 m step. Both solve every step; the moves agree to
// the accuracy of the solves (the optimum fixes du(k)) and the 2 % settling times are equal.
TEST(LmiEq30Split, ControllerAppliesTheUnsplitMoves) {
  const ControllerContext ctx = testgen::designContext();
  LmiControllerConfig cfg = testgen::unbudgetedConfig();
  cfg.eq30_split = false;
  LmiController unsplit(LmiController::Kind::kFcv, ctx, cfg);
  cfg.eq30_split = true;
  LmiController split(LmiController::Kind::kFcv, ctx, cfg);
  EXPECT_FALSE(unsplit.solvedProblem().eq30Split());
  EXPECT_TRUE(split.solvedProblem().eq30Split());
  EXPECT_EQ(split.problem().numLmis(), 12);  // lastSdp() / sdp export: the paper's problem
  testgen::StepLoop la, lb;                  // one plant per controller
  double worst_du = 0.0, outside_a = 0.0, outside_b = 0.0;
  int it_a = 0, it_b = 0;
  std::string worst_at;
  for (int k = 0; k < 125; ++k) {
    const ControlOutput a = unsplit.step(la.input(k)), b = split.step(lb.input(k));
    ASSERT_NE(a.status, ControllerStatus::kFallback) << "step " << k;
    ASSERT_NE(b.status, ControllerStatus::kFallback) << "step " << k << ": " << toString(split.lastResult().status);
    ASSERT_TRUE(split.lastSdp().has_value());
    ASSERT_EQ(split.lastSdp()->numVariables(), 33);
    ASSERT_EQ(split.lastResult().x.size(), 33);  // a point of lastSdp()
    it_a += a.iterations;
    it_b += b.iterations;
    const double rel = (a.u - b.u).norm() / (1.0 + (a.u - ctx.model.u_trim).norm());
    if (rel > worst_du) {
      worst_du = rel;
      worst_at = "step " + std::to_string(k) + " (" + toString(unsplit.lastResult().status) + " / " +
                 toString(split.lastResult().status) + ")";
    }
    la.advance(a.u);
    lb.advance(b.u);
    if (std::fabs(la.plant.state()[0] - 1.0) > 0.02) outside_a = (k + 1) * 0.008;
    if (std::fabs(lb.plant.state()[0] - 1.0) > 0.02) outside_b = (k + 1) * 0.008;
  }
  // Both stop at relative gap 1e-7 of the same problems (near_optimal: < 1e-5); du(k) agrees less
  // tightly than the cost: the cost is r-strongly convex in U (r = lambda_min(Rbar) = 1), so a stop
  // within G of the optimal cost is within sqrt(G / r) of U*: at step 2 (cost ~1.5e3, gap 1e-7)
  // ~1.2e-2, ~1e-3 relative to 1 + |du|. Measured 1.2e-4 (step 2) with the solver of commit
  // 20cd206, 2.9e-4 .. 6.1e-4 with the small-dense kernels (the same algorithm, other rounding:
  // where a stop lands is chaotic).
  EXPECT_LE(worst_du, 2e-3);
  EXPECT_EQ(outside_a, outside_b);
  EXPECT_LT(outside_b, 0.9);
  EXPECT_NEAR(lb.plant.state()[0], la.plant.state()[0], 1e-6);
  std::printf(
      "125 steps: iterations unsplit %d split %d, worst relative du difference %.2e at %s, settling %.3f / %.3f s\n",
      it_a, it_b, worst_du, worst_at.c_str(), outside_a, outside_b);
}

TEST(LmiControllerConfig, Eq30SplitKey) {
  EXPECT_TRUE(parseLmiControllerConfig(YAML::Load("{lmi: {eq30_split: true}}"), "s.yaml").eq30_split);
  EXPECT_FALSE(parseLmiControllerConfig(YAML::Load("{lmi: {eq30_split: false}}"), "s.yaml").eq30_split);
  try {
    (void)parseLmiControllerConfig(YAML::Load("{lmi: {eq30_split: maybe}}"), "s.yaml");
    FAIL() << "no exception";
  } catch (const scv::common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("mpc.lmi.eq30_split"), std::string::npos) << e.what();
  }
}
