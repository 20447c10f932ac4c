// IpmSolver's vertex lanes (SolverOptions::lanes, src/ipm_lanes.hpp): blocks of one size and one
// sparsity pattern up to zeros are iterated four at a time in SIMD lanes. The lane code is meant to
// perform each block's floating-point operations exactly, so the reference is the one-block path
// (Lanes::kOff) on the same problem and warm start: the portable and the AVX builds must give its
// result bit for bit (iterations, x, Z, Y, the checkpoint), on the controller's online problems
// along the 1 m step and on random problems built with vertex-like copies. Each test also checks
// that groups were formed (otherwise the comparison would check nothing).
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <random>
#include <string>

#include "ipm_result_compare.hpp"
#include "lmi_test_model.hpp"
#include "scv/common/config.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/sdp/ipm_solver.hpp"

using namespace scv::sdp;
using scv::sdp::testgen::expectIdentical;
using scv::sdp::testgen::onlineProblem;

namespace {

SolverOptions controllerLikeOptions(SolverOptions::Lanes lanes) {
  SolverOptions o;
  o.gap_tolerance = o.feasibility_tolerance = 1e-7;
  o.dual_feasibility_tolerance = 1e-5;
  o.max_step_fraction = 0.99;
  o.sigma_exponent = 1.0;
  o.stall_iterations = 2;
  o.checkpoint_gap = 1e-1;
  o.max_iterations = 100;
  o.compress_arrows = true;
  o.lanes = lanes;
  return o;
}

constexpr SolverOptions::Lanes kModes[] = {SolverOptions::Lanes::kPortable, SolverOptions::Lanes::kAuto};
const char* name(SolverOptions::Lanes l) { return l == SolverOptions::Lanes::kAuto ? "auto" : "portable"; }

// x0 feasible with slack Z0 > 0 and Y0 > 0 dual feasible (as random_sdp.hpp), with `copies` blocks
// of size n sharing one random pattern (each copy its own values, and each entry missing from a copy
// with probability `drop`: a zero there), then the blocks of `others`. Entries in increasing (row,
// col) per variable, the order LmiProblem produces; `shuffled` reverses that order in the last copy;
// `unrelated`: each copy draws its own pattern instead.
SdpProblem vertexLikeSdp(unsigned seed, int m, int n, int copies, const std::vector<int>& others, double drop,
                         bool shuffled = false, bool unrelated = false) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  SdpProblem p;
  for (int k = 0; k < copies; ++k) p.block_sizes.push_back(n);
  for (int d : others) p.block_sizes.push_back(d);
  const int nb = static_cast<int>(p.block_sizes.size());
  p.F.assign(m + 1, {});
  Eigen::VectorXd x0(m);
  for (int i = 0; i < m; ++i) x0[i] = gauss(rng);
  std::vector<Eigen::MatrixXd> Z0, Y0, F0;
  for (int d : p.block_sizes) {
    auto pd = [&]() {
      Eigen::MatrixXd A(d, d);
      for (int r = 0; r < d; ++r)
        for (int c = 0; c < d; ++c) A(r, c) = gauss(rng);
      return Eigen::MatrixXd(A * A.transpose() + 0.5 * Eigen::MatrixXd::Identity(d, d));
    };
    Z0.push_back(pd());
    Y0.push_back(pd());
    F0.push_back(-Z0.back());
  }
  p.c = Eigen::VectorXd::Zero(m);
  auto add = [&](int i, int b, int r, int c, double v) {
    p.F[i + 1].push_back({b, r, c, v});
    F0[b](r, c) += v * x0[i];
    if (r != c) F0[b](c, r) += v * x0[i];
    p.c[i] += (r == c ? 1.0 : 2.0) * v * Y0[b](r, c);
  };
  for (int i = 0; i < m; ++i) {
    // the copies' common pattern for variable i (every variable touches them)
    std::vector<std::pair<int, int>> pattern;
    while (pattern.empty())
      for (int r = 0; r < n; ++r)
        for (int c = r; c < n; ++c)
          if (unif(rng) < 0.15) pattern.push_back({r, c});
    for (int b = 0; b < copies; ++b) {
      std::vector<std::pair<int, int>> mine;
      for (const auto& rc : pattern)
        if (b == 0 || unif(rng) >= drop) mine.push_back(rc);
      if (unrelated && b > 0) {
        mine.clear();
        while (mine.empty())
          for (int r = 0; r < n; ++r)
            for (int c = r; c < n; ++c)
              if (unif(rng) < 0.15) mine.push_back({r, c});
      }
      if (shuffled && b == copies - 1) std::reverse(mine.begin(), mine.end());
      for (const auto& [r, c] : mine) add(i, b, r, c, gauss(rng));
    }
    for (int b = copies; b < nb; ++b)
      for (int r = 0; r < p.block_sizes[b]; ++r)
        for (int c = r; c < p.block_sizes[b]; ++c)
          if (unif(rng) < 0.2) add(i, b, r, c, gauss(rng));
  }
  for (int b = 0; b < nb; ++b)
    for (int r = 0; r < p.block_sizes[b]; ++r)
      for (int c = r; c < p.block_sizes[b]; ++c)
        if (F0[b](r, c) != 0.0) p.F[0].push_back({b, r, c, F0[b](r, c)});
  return p;
}

}  // namespace

// The machine the figures of docs/performance.md come from has AVX; kAuto must use it. A CPU
// without AVX runs the portable lanes (correct, slower): this test then fails on purpose, to say
// that the speed measured here is not available there.
TEST(IpmLanes, AutoUsesTheAvxBuildOnThisMachine) {
#if defined(__x86_64__)
  EXPECT_TRUE(IpmSolver::avxLanesAvailable())
      << "this x86-64 CPU (or build) has no AVX: Lanes::kAuto falls back to the portable lane kernels";
#else
  GTEST_FAIL() << "not an x86-64 build: the lanes run the portable build only (no AVX twin is compiled)";
#endif
}

// The controller's online problems (eq. 30 split, presolve on) along states of the 1 m step, each
// warm-started from the previous checkpoint, as the controller does: three lane groups (eq. 27's
// four 8x8 blocks, eq. 28's four 11x11, the four 10x10 [M, G_i'; G_i, Q]) and bitwise the one-block
// solves.
TEST(IpmLanes, OnlineProblemsAreBitwiseTheOneBlockSolves) {
  using namespace scv::control;
  const ControllerContext ctx = scv::control::testgen::designContext();
  for (int N : {3, 6}) {
    LmiControllerConfig cfg;
    cfg.horizon = N;
    const LmiOnlineProblem prob(ctx.model, cfg, ctx.V, LmiOnlineProblem::Eq30Form::kSplit);
    const Eigen::Vector4d states[] = {Eigen::Vector4d(-1.0, 0.0, 0.0, 0.0), Eigen::Vector4d(-0.9, 1.5, 0.01, -0.2),
                                      Eigen::Vector4d(-0.6, 1.2, 0.015, -0.4), Eigen::Vector4d(-0.05, 0.3, 0.004, 0.1)};
    const IpmSolver ref(controllerLikeOptions(SolverOptions::Lanes::kOff));
    std::vector<IpmSolver> lanes;
    for (auto mode : kModes) lanes.emplace_back(controllerLikeOptions(mode));
    WarmStart warm;
    int k = 0;
    for (const auto& e0 : states) {
      const SdpProblem p = onlineProblem(prob, e0);
      const WarmStart* w = warm.x.size() > 0 ? &warm : nullptr;
      const SolverResult a = ref.solve(p, w);
      ASSERT_TRUE(a.status == SolverStatus::kOptimal || a.status == SolverStatus::kNearOptimal) << toString(a.status);
      for (size_t q = 0; q < lanes.size(); ++q)
        expectIdentical(lanes[q].solve(p, w), a,
                        "N = " + std::to_string(N) + " state " + std::to_string(k) + " " + name(kModes[q]));
      warm = a.checkpoint;
      ++k;
    }
    EXPECT_EQ(ref.laneGroups(), 0);
    for (const IpmSolver& s : lanes) EXPECT_EQ(s.laneGroups(), 3) << "N = " << N;
  }
}

// lmi-fcv over the 1 m step's transient with mpc.lmi.lanes auto / portable / off: the same commands,
// iterations and statuses at every step, bit for bit (the closed loop does not depend on the lanes).
TEST(IpmLanes, ControllerLoopDoesNotDependOnTheLanes) {
  using namespace scv::control;
  const char* modes[] = {"off", "portable", "auto"};
  std::vector<std::unique_ptr<LmiController>> ctl;
  std::vector<scv::control::testgen::StepLoop> loop(3);
  for (const char* mode : modes) {
    LmiControllerConfig cfg = scv::control::testgen::unbudgetedConfig();
    cfg.lanes = mode;
    ctl.push_back(
        std::make_unique<LmiController>(LmiController::Kind::kFcv, scv::control::testgen::designContext(), cfg));
  }
  int iterations = 0;
  for (int k = 0; k < 30; ++k) {
    std::vector<ControlOutput> out;
    for (int q = 0; q < 3; ++q) out.push_back(ctl[q]->step(loop[q].input(k)));
    for (int q = 1; q < 3; ++q) {
      EXPECT_EQ(out[q].status, out[0].status) << modes[q] << " step " << k;
      EXPECT_EQ(out[q].iterations, out[0].iterations) << modes[q] << " step " << k;
      EXPECT_TRUE(out[q].u == out[0].u) << modes[q] << " step " << k << ": u differs by "
                                        << (out[q].u - out[0].u).cwiseAbs().maxCoeff();
      EXPECT_TRUE(ctl[q]->lastResult().x == ctl[0]->lastResult().x) << modes[q] << " step " << k;
    }
    iterations += out[0].iterations;
    for (int q = 0; q < 3; ++q) loop[q].advance(out[q].u);
  }
  EXPECT_GT(iterations, 100);  // the transient: the lanes did real work
}

// Random problems with four vertex-like copies (a few entries missing per copy) and other blocks:
// cold and warm solves, bitwise the one-block path, one lane group.
TEST(IpmLanes, VertexLikeCopiesAreBitwiseTheOneBlockSolves) {
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    const int n = 4 + static_cast<int>(seed) % 5;
    const SdpProblem p = vertexLikeSdp(seed, 12, n, 4, {5, 3}, 0.1);
    SolverOptions o;
    o.checkpoint_gap = 1e-1;
    o.lanes = SolverOptions::Lanes::kOff;
    const IpmSolver ref(o);
    const SolverResult cold = ref.solve(p);
    ASSERT_EQ(cold.status, SolverStatus::kOptimal) << "seed " << seed;
    ASSERT_GT(cold.checkpoint.x.size(), 0);
    const SolverResult warm = ref.solve(p, &cold.checkpoint);
    for (auto mode : kModes) {
      o.lanes = mode;
      const IpmSolver s(o);
      const std::string what = "seed " + std::to_string(seed) + " " + name(mode);
      expectIdentical(s.solve(p), cold, what + " cold");
      EXPECT_EQ(s.laneGroups(), 1) << what;
      expectIdentical(s.solve(p, &cold.checkpoint), warm, what + " warm");
    }
  }
}

// The grouping rules: five copies make one group of four and one block alone; copies whose entries
// are not in increasing (row, col) order, or whose patterns have too little in common, stay alone;
// blocks above the compile-time sizes (dense::kMaxFixed = 24) stay alone. The results are the
// one-block path's in every case.
TEST(IpmLanes, OnlyCompatibleBlocksAreGrouped) {
  struct Case {
    const char* what;
    SdpProblem p;
    int groups;
  };
  std::vector<Case> cases;
  cases.push_back({"five copies", vertexLikeSdp(11, 10, 5, 5, {4}, 0.1), 1});
  cases.push_back({"unsorted entries in one copy", vertexLikeSdp(12, 10, 5, 4, {4}, 0.0, true), 0});
  cases.push_back({"unrelated patterns", vertexLikeSdp(13, 10, 6, 4, {4}, 0.0, false, true), 0});
  cases.push_back({"blocks of 25", vertexLikeSdp(14, 6, 25, 4, {}, 0.1), 0});
  for (const Case& c : cases) {
    SolverOptions o;
    o.lanes = SolverOptions::Lanes::kOff;
    const SolverResult a = IpmSolver(o).solve(c.p);
    ASSERT_EQ(a.status, SolverStatus::kOptimal) << c.what;
    o.lanes = SolverOptions::Lanes::kAuto;
    const IpmSolver s(o);
    expectIdentical(s.solve(c.p), a, c.what);
    EXPECT_EQ(s.laneGroups(), c.groups) << c.what;
  }
}

// mpc.lmi.lanes: auto (default), portable, off; anything else is a config error naming the key.
TEST(LmiControllerConfig, LanesKey) {
  using scv::control::parseLmiControllerConfig;
  EXPECT_EQ(parseLmiControllerConfig(YAML::Load("{lmi: {}}"), "s.yaml").lanes, "auto");
  for (const char* v : {"auto", "portable", "off"})
    EXPECT_EQ(parseLmiControllerConfig(YAML::Load(std::string("{lmi: {lanes: ") + v + "}}"), "s.yaml").lanes, v);
  try {
    (void)parseLmiControllerConfig(YAML::Load("{lmi: {lanes: avx512}}"), "s.yaml");
    FAIL() << "no exception";
  } catch (const scv::common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("mpc.lmi.lanes"), std::string::npos) << e.what();
  }
}
