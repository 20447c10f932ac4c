// The arrow-block presolve (arrow_compression.hpp, docs/controller.md choice 16): the reduced
// problem has the same optimum as the original one (direct solve with the presolve off, and CSDP
// on the ORIGINAL problem), the returned x is feasible for the original blocks (eigenvalues of the
// assembled slack, independent of the solver), and the returned Y is a dual certificate of the
// original problem (F_i . Y = c_i, Y >= 0, F_0 . Y = the objective).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "lmi_test_model.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/sdp/arrow_compression.hpp"
#include "scv/sdp/csdp_reference.hpp"
#include "scv/sdp/ipm_solver.hpp"

using namespace scv::sdp;

namespace {

SolverOptions options(bool compress) {
  SolverOptions o;
  o.gap_tolerance = 1e-8;
  o.feasibility_tolerance = 1e-8;
  o.dual_feasibility_tolerance = 1e-6;  // see ipm_solver.hpp
  o.max_iterations = 100;
  o.compress_arrows = compress;
  return o;
}

using scv::control::testgen::dataScale;
using scv::control::testgen::usable;

// Checks the result of the presolved solve against the original problem.
void expectCertifiedOptimum(const SdpProblem& original, const SolverResult& r, double reference_objective,
                            const std::string& what) {
  ASSERT_TRUE(usable(r)) << what << ": " << toString(r.status);
  const double obj = original.c.dot(r.x);
  EXPECT_NEAR(obj, reference_objective, 1e-6 * (1.0 + std::fabs(reference_objective))) << what;
  EXPECT_GE(minEigenvalue(original.slack(r.x)), -1e-8 * dataScale(original)) << what;
  // Y in the original blocks: dual feasible and a certificate of the objective.
  ASSERT_EQ(r.Y.size(), original.block_sizes.size()) << what;
  for (size_t b = 0; b < r.Y.size(); ++b) ASSERT_EQ(r.Y[b].rows(), original.blockDim(static_cast<int>(b))) << what;
  EXPECT_GE(minEigenvalue(r.Y), -1e-10 * (1.0 + r.Y[0].norm())) << what;
  // The dual residual of the original problem is the one the solver reported for the reduced one
  // (the congruence maps it exactly); near the optimum of the online problems it stalls near 1e-5.
  Eigen::VectorXd rd(original.numVariables());
  for (int i = 1; i <= original.numVariables(); ++i)
    rd[i - 1] = original.c[i - 1] - innerProduct(original.matrix(i), r.Y);
  const double rd_rel = rd.norm() / (1.0 + original.c.norm());
  EXPECT_LE(rd_rel, 1e-3) << what;
  EXPECT_NEAR(rd_rel, r.dual_infeasibility, 1e-9 + 1e-6 * r.dual_infeasibility) << what;
  EXPECT_NEAR(innerProduct(original.matrix(0), r.Y), obj, 1e-6 * (1.0 + std::fabs(obj))) << what;
}

// A random strictly feasible SDP with `arrows` identity-tail arrow blocks [a, w'; w, I_t]
// (w affine in `touch` variables, a(x) affine in all of them) next to a dense random block and an
// LP block. Strictly feasible primal (x0 with a(x0) = |w(x0)|^2 + 1) and dual (c = F(Y0) with Y0 > 0).
SdpProblem randomArrowSdp(unsigned seed, int arrows, int tail, int touch) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const int m = touch + 2;
  SdpProblem p;
  p.F.assign(m + 1, {});
  Eigen::VectorXd x0(m);
  for (int i = 0; i < m; ++i) x0[i] = g(rng);
  std::vector<Eigen::MatrixXd> Fm(m + 1);
  std::vector<std::vector<Eigen::MatrixXd>> blocks(m + 1);  // blocks[i][b]
  auto addBlock = [&](int n, std::vector<Eigen::MatrixXd> Fi_of_block) {
    p.block_sizes.push_back(n);
    for (int i = 0; i <= m; ++i) blocks[i].push_back(Fi_of_block[i]);
  };
  for (int a = 0; a < arrows; ++a) {
    const int n = tail + 1;
    std::vector<Eigen::MatrixXd> F(m + 1, Eigen::MatrixXd::Zero(n, n));
    Eigen::VectorXd w0 = Eigen::VectorXd::Zero(tail);
    for (int i = 0; i < m; ++i) {
      F[i + 1](0, 0) = g(rng);
      if (i < touch) {
        for (int r = 1; r < n; ++r) F[i + 1](0, r) = F[i + 1](r, 0) = g(rng);
        w0 += x0[i] * F[i + 1].col(0).tail(tail);
      }
    }
    Eigen::VectorXd wc(tail);
    for (int r = 0; r < tail; ++r) wc[r] = g(rng);
    w0 += wc;
    double a0 = 0.0;
    for (int i = 0; i < m; ++i) a0 += x0[i] * F[i + 1](0, 0);
    // Z(x) = sum F_i x_i - F_0: tail +I, w constant wc, a constant chosen so a(x0) = |w0|^2 + 1
    F[0](0, 0) = -(w0.squaredNorm() + 1.0 - a0);
    F[0].col(0).tail(tail) = -wc;
    F[0].row(0).tail(tail) = -wc.transpose();
    F[0].bottomRightCorner(tail, tail) = -Eigen::MatrixXd::Identity(tail, tail);
    addBlock(n, F);
  }
  {
    const int n = 4;
    std::vector<Eigen::MatrixXd> F(m + 1);
    Eigen::MatrixXd slack0 = Eigen::MatrixXd::Zero(n, n);
    for (int i = 1; i <= m; ++i) {
      Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(n, n, [&]() { return g(rng); });
      F[i] = A + A.transpose();
      slack0 += x0[i - 1] * F[i];
    }
    Eigen::MatrixXd B = Eigen::MatrixXd::NullaryExpr(n, n, [&]() { return g(rng); });
    F[0] = slack0 - (B * B.transpose() + Eigen::MatrixXd::Identity(n, n));
    addBlock(n, F);
  }
  {
    // LP block: x_i <= 10 + |x0_i| (bounded below by the objective below via Y0 > 0)
    std::vector<Eigen::MatrixXd> F(m + 1, Eigen::MatrixXd::Zero(m, m));
    for (int i = 0; i < m; ++i) {
      F[i + 1](i, i) = -1.0;
      F[0](i, i) = -(10.0 + std::fabs(x0[i]));
    }
    addBlock(-m, F);
  }
  // c = F(Y0) for a random positive definite Y0 (dual strictly feasible)
  p.c = Eigen::VectorXd::Zero(m);
  for (size_t b = 0; b < p.block_sizes.size(); ++b) {
    const int n = std::abs(p.block_sizes[b]);
    Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(n, n, [&]() { return g(rng); });
    Eigen::MatrixXd Y0 = A * A.transpose() + 0.5 * Eigen::MatrixXd::Identity(n, n);
    if (p.block_sizes[b] < 0) Y0 = Eigen::MatrixXd(Y0.diagonal().asDiagonal());
    for (int i = 1; i <= m; ++i) p.c[i - 1] += blocks[i][b].cwiseProduct(Y0).sum();
  }
  for (int i = 0; i <= m; ++i)
    for (size_t b = 0; b < p.block_sizes.size(); ++b) {
      const int n = std::abs(p.block_sizes[b]);
      for (int r = 0; r < n; ++r)
        for (int c = r; c < n; ++c)
          if (blocks[i][b](r, c) != 0.0 && (p.block_sizes[b] > 0 || r == c))
            p.F[i].push_back({static_cast<int>(b), r, c, blocks[i][b](r, c)});
    }
  return p;
}

}  // namespace

TEST(ArrowCompression, DetectsOnlyIdentityTailArrowsWithASmallerRange) {
  const SdpProblem p = randomArrowSdp(1, 2, 9, 3);
  const ArrowCompression ac = ArrowCompression::build(p);
  ASSERT_EQ(ac.blocks.size(), 2u);  // the arrows (w in 4 dims: 3 variables + constant); not the dense or LP block
  for (const auto& c : ac.blocks) {
    EXPECT_EQ(ac.reduced.block_sizes[c.block], 5);
    EXPECT_EQ(c.original_n, 10);
    EXPECT_LT((c.T.transpose() * c.T - Eigen::MatrixXd::Identity(5, 5)).norm(), 1e-12);
  }
  EXPECT_EQ(ac.reduced.block_sizes[2], 4);
  // A congruence: the reduced slack is T' Z(x) T at any x.
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(p.numVariables(), -1.0, 2.0);
  const auto Zo = p.slack(x), Zr = ac.reduced.slack(x);
  for (const auto& c : ac.blocks)
    EXPECT_LT((c.T.transpose() * Zo[c.block] * c.T - Zr[c.block]).norm(), 1e-12 * (1.0 + Zo[c.block].norm()));
  // w spanning the whole tail (touch >= tail): nothing to compress
  EXPECT_TRUE(ArrowCompression::build(randomArrowSdp(2, 1, 3, 4)).blocks.empty());
  // a non-identity tail is not this structure
  SdpProblem q = p;
  for (auto& e : q.F[0])
    if (e.block == 0 && e.row == 1 && e.col == 1) e.value = -2.0;
  EXPECT_EQ(ArrowCompression::build(q).blocks.size(), 1u);
}

TEST(ArrowCompression, RandomInstancesSameOptimumAsTheOriginalAndCsdp) {
  for (unsigned seed = 10; seed < 16; ++seed) {
    const SdpProblem p = randomArrowSdp(seed, 3, 12, 4);
    const std::string what = "seed " + std::to_string(seed);
    const SolverResult off = IpmSolver(options(false)).solve(p);
    const SolverResult on = IpmSolver(options(true)).solve(p);
    const CsdpResult ref = solveWithCsdp(p);
    ASSERT_TRUE(usable(off)) << what;
    ASSERT_TRUE(ref.optimal()) << what << " csdp " << csdpReturnCodeName(ref.return_code);
    EXPECT_NEAR(off.primal_objective, ref.primal_objective, 1e-6 * (1.0 + std::fabs(ref.primal_objective))) << what;
    expectCertifiedOptimum(p, on, ref.primal_objective, what);
  }
}

// The controller's online problems (eq. 27's four 15x15 blocks [lambda1, w_i(U)'; w_i(U), I14],
// w_i in the span of U's 6 variables and a constant: 8x8) at several points of the 1 m step.
TEST(ArrowCompression, OnlineProblemsSameOptimumAsTheOriginalAndCsdp) {
  using namespace scv::control;
  const ControllerContext ctx = scv::control::testgen::designContext();
  LmiControllerConfig cfg;
  cfg.horizon = 3;
  const LmiOnlineProblem prob(ctx.model, cfg, ctx.V);
  const Eigen::Vector4d states[] = {Eigen::Vector4d(-1.0, 0.0, 0.0, 0.0), Eigen::Vector4d(-0.6, 1.2, 0.015, -0.4),
                                    Eigen::Vector4d(-0.05, 0.3, 0.004, 0.1), Eigen::Vector4d(-1e-3, 2e-3, 1e-5, 0.0)};
  for (const auto& e0 : states) {
    const std::vector<Eigen::Vector4d> past(3, e0);
    const double sigma = prob.normalization(e0, past);
    std::vector<Eigen::Vector4d> past_n = past;
    for (auto& q : past_n) q /= sigma;
    const SdpProblem p = prob.build(e0 / sigma, past_n);
    const std::string what = "e0 " + std::to_string(e0[0]) + " " + std::to_string(e0[1]);
    const ArrowCompression ac = ArrowCompression::build(p);
    EXPECT_EQ(ac.blocks.size(), 4u) << what;
    // w_i depends on U's 2N = 6 variables and a constant: 8x8 instead of 15x15
    for (const auto& c : ac.blocks) {
      EXPECT_EQ(c.original_n, 15) << what;
      EXPECT_EQ(ac.reduced.block_sizes[c.block], 8) << what;
    }
    const SolverResult off = IpmSolver(options(false)).solve(p);
    const SolverResult on = IpmSolver(options(true)).solve(p);
    const CsdpResult ref = solveWithCsdp(p);
    ASSERT_TRUE(usable(off)) << what;
    // CSDP reaches only "partial success" on some of these; the untransformed solve is the reference then
    const double reference = ref.optimal() ? ref.primal_objective : off.primal_objective;
    if (ref.optimal()) {
      EXPECT_NEAR(off.primal_objective, ref.primal_objective, 1e-6 * (1.0 + std::fabs(reference))) << what;
    }
    expectCertifiedOptimum(p, on, reference, what);
    std::printf("%s: iterations off %d on %d, objective %.10e / %.10e / csdp %.10e (%s)\n", what.c_str(),
                off.iterations, on.iterations, off.primal_objective, on.primal_objective, ref.primal_objective,
                csdpReturnCodeName(ref.return_code));
  }
}

// A checkpoint of the presolved solve (kept in the reduced blocks) is an interior point and
// warm-starts the next solve to the same optimum: presolved (Z, Y used as they are) or not (x only).
TEST(ArrowCompression, CheckpointWarmStartsTheNextSolve) {
  const SdpProblem p = randomArrowSdp(21, 2, 10, 3);
  SolverOptions o = options(true);
  o.checkpoint_gap = 1e-1;
  const SolverResult first = IpmSolver(o).solve(p);
  ASSERT_TRUE(usable(first));
  ASSERT_GT(first.checkpoint.x.size(), 0);
  EXPECT_GT(minEigenvalue(first.checkpoint.Z), 0.0);
  EXPECT_GT(minEigenvalue(first.checkpoint.Y), 0.0);
  for (bool compress : {true, false}) {
    const SolverResult warm = IpmSolver(options(compress)).solve(p, &first.checkpoint);
    ASSERT_TRUE(usable(warm)) << compress;
    EXPECT_NEAR(warm.primal_objective, first.primal_objective, 1e-6 * (1.0 + std::fabs(first.primal_objective)));
  }
}
