// IpmSolver's prepared-structure cache (ipm_solver.hpp): a solve whose F_i (i >= 1) and block
// sizes are those of the previous one re-uses the prepared structure and only loads F_0 and c.
// The reference is always a fresh IpmSolver on the same problem and warm start: the cached solve
// must give exactly (bitwise) its result, re-prepare on any change of the pattern, and reject a
// bad F_0 with the same error as validate().
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "ipm_result_compare.hpp"
#include "lmi_test_model.hpp"
#include "random_sdp.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/sdp/arrow_compression.hpp"
#include "scv/sdp/ipm_solver.hpp"

using namespace scv::sdp;
using scv::sdp::testgen::expectIdentical;
using scv::sdp::testgen::onlineProblem;

namespace {

std::string errorOf(const IpmSolver& s, const SdpProblem& p) {
  try {
    s.solve(p);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

SolverOptions controllerLikeOptions(bool compress) {
  SolverOptions o;
  o.gap_tolerance = o.feasibility_tolerance = 1e-7;
  o.dual_feasibility_tolerance = 1e-5;
  o.max_step_fraction = 0.99;
  o.checkpoint_gap = 1e-1;
  o.max_iterations = 100;
  o.compress_arrows = compress;
  return o;
}

// The N = 3 online problem and four error states along the 1 m step's transient.
const scv::control::LmiOnlineProblem& n3Problem() {
  static const scv::control::ControllerContext ctx = scv::control::testgen::designContext();
  static const scv::control::LmiControllerConfig cfg = [] {
    scv::control::LmiControllerConfig c;
    c.horizon = 3;
    return c;
  }();
  static const scv::control::LmiOnlineProblem prob(ctx.model, cfg, ctx.V);
  return prob;
}
const Eigen::Vector4d kTransientStates[] = {
    Eigen::Vector4d(-1.0, 0.0, 0.0, 0.0), Eigen::Vector4d(-0.9, 1.5, 0.01, -0.2),
    Eigen::Vector4d(-0.6, 1.2, 0.015, -0.4), Eigen::Vector4d(-0.05, 0.3, 0.004, 0.1)};

}  // namespace

// Random SDPs (no arrow blocks), presolve off and on: a chain of constants, each warm-started from
// the previous checkpoint as the controller does; one preparation for the whole chain.
TEST(IpmCache, CachedSolveOfAChangedConstantIsExactlyTheFreshSolve) {
  for (bool compress : {false, true}) {
    for (unsigned seed = 70; seed < 73; ++seed) {
      SdpProblem p = testgen::randomFeasibleSdp(seed, 10, {6, 4, -3});
      const IpmSolver cached(controllerLikeOptions(compress));
      WarmStart warm;
      for (int step = 0; step < 4; ++step) {
        const std::string what =
            "compress " + std::to_string(compress) + " seed " + std::to_string(seed) + " step " + std::to_string(step);
        const WarmStart* w = step > 0 && warm.x.size() > 0 ? &warm : nullptr;
        const SolverResult a = cached.solve(p, w);
        const SolverResult b = IpmSolver(controllerLikeOptions(compress)).solve(p, w);
        ASSERT_EQ(a.status, SolverStatus::kOptimal) << what;
        expectIdentical(a, b, what);
        warm = a.checkpoint;
        for (auto& e : p.F[0]) e.value *= 1.0 + 0.01 * (step + 1) * (e.row == e.col ? 1.0 : -1.0);
      }
      EXPECT_EQ(cached.preparations(), 1) << seed;
    }
  }
}

// The controller's online problem (N = 3, the arrow presolve on: eq. 27's blocks 15 -> 8) along
// states of the 1 m step: only F_0 changes, so the presolve's bases and the prepared structure are
// built once; each step equals a fresh solve from the same warm start.
TEST(IpmCache, OnlineProblemsReuseThePresolvedStructure) {
  const IpmSolver cached(controllerLikeOptions(true));
  WarmStart warm;
  int k = 0;
  for (const auto& e0 : kTransientStates) {
    const SdpProblem p = onlineProblem(n3Problem(), e0);
    const std::string what = "state " + std::to_string(k);
    const WarmStart* w = warm.x.size() > 0 ? &warm : nullptr;
    const SolverResult a = cached.solve(p, w);
    const SolverResult b = IpmSolver(controllerLikeOptions(true)).solve(p, w);
    ASSERT_TRUE(a.status == SolverStatus::kOptimal || a.status == SolverStatus::kNearOptimal) << what;
    expectIdentical(a, b, what);
    warm = a.checkpoint;
    ++k;
  }
  EXPECT_EQ(cached.preparations(), 1);
}

// Any change of an F_i (i >= 1), of the block sizes or of the presolve option prepares again, and
// the result is again the fresh solve's.
TEST(IpmCache, ChangedPatternIsPreparedAgain) {
  const SdpProblem p = testgen::randomFeasibleSdp(80, 9, {5, 4});
  IpmSolver cached(controllerLikeOptions(false));
  cached.solve(p);
  EXPECT_EQ(cached.preparations(), 1);
  SdpProblem q = p;
  q.F[3][0].value *= 1.5;  // a value only: same entries, other coefficient
  expectIdentical(cached.solve(q), IpmSolver(controllerLikeOptions(false)).solve(q), "value of F_3");
  EXPECT_EQ(cached.preparations(), 2);
  SdpProblem r = q;
  r.F[5].push_back({1, 0, 3, 0.25});  // a new entry, if not already there
  bool duplicate = false;
  for (size_t k = 0; k + 1 < r.F[5].size(); ++k)
    duplicate = duplicate || (r.F[5][k].block == 1 && r.F[5][k].row == 0 && r.F[5][k].col == 3);
  if (duplicate) r.F[5].pop_back(), r.F[5][0].value += 0.25;
  expectIdentical(cached.solve(r), IpmSolver(controllerLikeOptions(false)).solve(r), "entry of F_5");
  EXPECT_EQ(cached.preparations(), 3);
  const SdpProblem other = testgen::randomFeasibleSdp(81, 7, {4, 6, -2});
  expectIdentical(cached.solve(other), IpmSolver(controllerLikeOptions(false)).solve(other), "other sizes");
  EXPECT_EQ(cached.preparations(), 4);
  cached.options().compress_arrows = true;
  expectIdentical(cached.solve(other), IpmSolver(controllerLikeOptions(true)).solve(other), "presolve on");
  EXPECT_EQ(cached.preparations(), 5);
  expectIdentical(cached.solve(other), IpmSolver(controllerLikeOptions(true)).solve(other), "again");
  EXPECT_EQ(cached.preparations(), 5);
  // a copy does not share the cache: it prepares itself
  const IpmSolver copy = cached;
  EXPECT_EQ(copy.preparations(), 0);
  expectIdentical(copy.solve(other), cached.solve(other), "copy");
  EXPECT_EQ(copy.preparations(), 1);
}

// A bad F_0 or c after a cached solve is rejected with validate()'s message, and the cache still
// gives the fresh result afterwards.
TEST(IpmCache, InvalidConstantAfterACachedSolveIsRejectedWithTheSameError) {
  const SdpProblem p = testgen::randomFeasibleSdp(90, 8, {5, -3});
  const IpmSolver cached(controllerLikeOptions(true));
  cached.solve(p);
  std::vector<SdpProblem> bad(6, p);
  bad[0].F[0][0].value = std::nan("");
  bad[1].F[0][1].block = 7;
  bad[2].F[0].push_back({0, 3, 1, 1.0});       // below the diagonal
  bad[3].F[0].push_back(bad[3].F[0].front());  // duplicated
  bad[4].F[0].push_back({1, 0, 1, 1.0});       // off the diagonal of the diagonal block
  bad[5].c[2] = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < bad.size(); ++k) {
    std::string expected;
    try {
      bad[k].validate();
    } catch (const std::invalid_argument& e) {
      expected = e.what();
    }
    ASSERT_FALSE(expected.empty()) << k;
    EXPECT_EQ(errorOf(cached, bad[k]), expected) << k;
    EXPECT_EQ(errorOf(IpmSolver(controllerLikeOptions(true)), bad[k]), expected) << k;
  }
  expectIdentical(cached.solve(p), IpmSolver(controllerLikeOptions(true)).solve(p), "after the errors");
}

// ArrowCompression::updateConstant is build() of the new constant (same code path): the same
// reduced problem and bases, bitwise; an F_0 that changes the compressed set is refused (then the
// solver builds afresh, and still gives the fresh result).
TEST(IpmCache, ArrowUpdateOfTheConstantIsTheBuildOfTheNewProblem) {
  using namespace scv::control;
  const ControllerContext ctx = scv::control::testgen::designContext();
  LmiControllerConfig cfg;
  cfg.horizon = 3;
  const LmiOnlineProblem prob(ctx.model, cfg, ctx.V);
  const SdpProblem p1 = onlineProblem(prob, Eigen::Vector4d(-1.0, 0.0, 0.0, 0.0));
  const SdpProblem p2 = onlineProblem(prob, Eigen::Vector4d(-0.3, 0.8, 0.01, -0.1));
  ArrowCompression ac = ArrowCompression::build(p1);
  ASSERT_EQ(ac.blocks.size(), 4u);
  ASSERT_TRUE(ac.updateConstant(p2));
  const ArrowCompression fresh = ArrowCompression::build(p2);
  ASSERT_EQ(ac.reduced.block_sizes, fresh.reduced.block_sizes);
  ASSERT_EQ(ac.reduced.F.size(), fresh.reduced.F.size());
  for (size_t i = 0; i < fresh.reduced.F.size(); ++i) {
    ASSERT_EQ(ac.reduced.F[i].size(), fresh.reduced.F[i].size()) << i;
    for (size_t k = 0; k < fresh.reduced.F[i].size(); ++k) {
      const SdpEntry &a = ac.reduced.F[i][k], &b = fresh.reduced.F[i][k];
      EXPECT_TRUE(a.block == b.block && a.row == b.row && a.col == b.col && a.value == b.value) << i << " " << k;
    }
  }
  for (size_t j = 0; j < fresh.blocks.size(); ++j) {
    EXPECT_TRUE(ac.blocks[j].T == fresh.blocks[j].T) << j;
    // and T is an orthonormal basis whose last column follows the constant: T' F_0 T is the reduced F_0
    const Eigen::MatrixXd& T = fresh.blocks[j].T;
    EXPECT_LT((T.transpose() * T - Eigen::MatrixXd::Identity(T.cols(), T.cols())).norm(), 1e-12);
    const int b = fresh.blocks[j].block;
    EXPECT_LT((T.transpose() * p2.matrix(0)[b] * T - fresh.reduced.matrix(0)[b]).norm(),
              1e-12 * (1.0 + p2.matrix(0)[b].norm()));
  }
  // The congruence holds for the slack at any x with the updated bases too.
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(p2.numVariables(), -1.0, 2.0);
  const auto Zo = p2.slack(x), Zr = ac.reduced.slack(x);
  for (const auto& c : ac.blocks)
    EXPECT_LT((c.T.transpose() * Zo[c.block] * c.T - Zr[c.block]).norm(), 1e-10 * (1.0 + Zo[c.block].norm()));
  // A tail entry of F_0 that is not -1: that block is no identity-tail arrow any more.
  SdpProblem broken = p2;
  for (auto& e : broken.F[0])
    if (e.block == ac.blocks[1].block && e.row == 2 && e.col == 2) e.value = -2.0;
  const SdpProblem before = ac.reduced;
  EXPECT_FALSE(ac.updateConstant(broken));
  EXPECT_EQ(ac.reduced.F[0].size(), before.F[0].size());
  EXPECT_EQ(ArrowCompression::build(broken).blocks.size(), 3u);
  // the solver notices it and prepares again
  const IpmSolver cached(controllerLikeOptions(true));
  cached.solve(p2);
  expectIdentical(cached.solve(broken), IpmSolver(controllerLikeOptions(true)).solve(broken), "broken tail");
  EXPECT_EQ(cached.preparations(), 2);
}

// The iteration relies on an exactly symmetric Y (the Schur formation reads Y's columns for its
// rows): a caller's warm Y that is not symmetric (e.g. an expanded T Y' T', asymmetric by
// rounding) is used as its symmetric part, bitwise.
TEST(IpmCache, AsymmetricWarmYIsUsedAsItsSymmetricPart) {
  const SdpProblem p = testgen::randomFeasibleSdp(95, 9, {6, 5});
  SolverOptions o = controllerLikeOptions(false);
  const SolverResult first = IpmSolver(o).solve(p);
  ASSERT_GT(first.checkpoint.x.size(), 0);
  WarmStart skewed = first.checkpoint, symmetric = first.checkpoint;
  for (size_t b = 0; b < skewed.Y.size(); ++b) {
    const int n = static_cast<int>(skewed.Y[b].rows());
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n);
    K(0, n - 1) = 1e-3 * skewed.Y[b](0, 0);
    K(n - 1, 0) = -K(0, n - 1);
    skewed.Y[b] += K;  // symmetric part unchanged
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < j; ++i)
        symmetric.Y[b](i, j) = symmetric.Y[b](j, i) = 0.5 * (skewed.Y[b](i, j) + skewed.Y[b](j, i));
  }
  const SolverResult a = IpmSolver(o).solve(p, &skewed), b = IpmSolver(o).solve(p, &symmetric);
  ASSERT_EQ(a.status, SolverStatus::kOptimal);
  expectIdentical(a, b, "skewed warm Y");
}

// SolverOptions::result_matrices = false (the LMI controller's setting) leaves the result's Z and Y
// empty and changes nothing else: the same iterations, x, objectives and checkpoint (Z, Y too) as
// the default, along a warm-started chain of online problems (the arrow presolve on: the default's
// Z and Y are expanded back to the original blocks, the option skips that).
TEST(IpmCache, ResultMatricesOffReturnsTheSameSolveWithoutZAndY) {
  SolverOptions lean = controllerLikeOptions(true);
  lean.result_matrices = false;
  const IpmSolver with(controllerLikeOptions(true)), without(lean);
  WarmStart warm;
  int k = 0;
  for (const auto& e0 : kTransientStates) {
    const SdpProblem p = onlineProblem(n3Problem(), e0);
    const std::string what = "state " + std::to_string(k++);
    const WarmStart* w = warm.x.size() > 0 ? &warm : nullptr;
    const SolverResult a = with.solve(p, w), b = without.solve(p, w);
    ASSERT_TRUE(a.status == SolverStatus::kOptimal || a.status == SolverStatus::kNearOptimal) << what;
    EXPECT_EQ(static_cast<int>(a.Z.size()), p.numBlocks()) << what;
    EXPECT_TRUE(b.Z.empty() && b.Y.empty()) << what;
    EXPECT_EQ(a.status, b.status) << what;
    EXPECT_EQ(a.iterations, b.iterations) << what;
    EXPECT_EQ(a.primal_objective, b.primal_objective) << what;
    EXPECT_EQ(a.dual_objective, b.dual_objective) << what;
    EXPECT_TRUE(a.x == b.x) << what;
    EXPECT_TRUE(a.checkpoint.x == b.checkpoint.x) << what;
    scv::sdp::testgen::expectIdenticalMatrices(a.checkpoint.Z, b.checkpoint.Z, what + " checkpoint Z");
    scv::sdp::testgen::expectIdenticalMatrices(a.checkpoint.Y, b.checkpoint.Y, what + " checkpoint Y");
    warm = a.checkpoint;
  }
}
