// lmi-ordinary's / sfc's terminal law with the tie-break (docs/controller.md, choice 16): the N = 0
// optimum does not fix K1, K2; the objective lambda2 + w |v|^2 / lambda2 (v = Q, Kd~, Y1, Y2) has one
// minimiser, so the law no longer depends on how the solver gets there (start point, step rule,
// tolerance, solver). CSDP is the independent solver.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "lmi_test_model.hpp"
#include "scv/common/config.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/sdp/csdp_reference.hpp"
#include "scv/sdp/ipm_solver.hpp"

using namespace scv::control;
using namespace scv::sdp;
using scv::control::testgen::designContext;

namespace {

using Law = Eigen::Matrix<double, 2, 8>;  // [K1 K2]

Law lawOf(const LmiOnlineProblem& prob, const Eigen::VectorXd& x) {
  const LmiSolution s = prob.extract(x.head(prob.numDecisionVariables()));
  Law k;
  k << s.K1, s.K2;
  return k;
}

struct History {
  const char* name;
  Eigen::Vector4d e0;
  std::vector<Eigen::Vector4d> past;
};

std::vector<History> histories() {
  const Eigen::Vector4d step(-1.0, 0.0, 0.0, 0.0);  // the 1 m step's initial error
  return {{"1 m step", step, {step, step, step}},
          {"mid transient",
           Eigen::Vector4d(-0.6, 1.2, 0.015, -0.4),
           {Eigen::Vector4d(-0.62, 1.1, 0.014, -0.3), Eigen::Vector4d(-0.66, 0.9, 0.012, -0.2),
            Eigen::Vector4d(-0.7, 0.6, 0.01, 0.0)}}};
}

SolverOptions options(double gap, double max_step_fraction) {
  SolverOptions o;
  o.gap_tolerance = gap;
  o.feasibility_tolerance = gap;
  o.dual_feasibility_tolerance = std::max(gap, 1e-5);  // stalls near 1e-6 (ipm_solver.hpp)
  o.max_iterations = 100;
  o.max_step_fraction = max_step_fraction;
  return o;
}

using testgen::usable;

}  // namespace

// Four different ways to an optimum (fixed step 0.95; adaptive step 0.99; warm start from another
// history's checkpoint, all three at gap 1e-9; CSDP), on the paper's N = 0 problem and on the
// tie-broken one. Without the tie-break the laws differ by percents; with it they agree to the
// tolerance below, and the tie-break adds at most the stated relative cost to lambda2. (At the
// controller's gap 1e-7 the strong-convexity bound below is 2.3e-2, the size of the raw spreads,
// and which of the two is larger at such a stop turned out to depend on the rounding of the
// kernels: the comparison is made where the bound separates them.)
TEST(LmiTieBreak, LawIsIndependentOfTheSolverPath) {
  const ControllerContext ctx = designContext();
  LmiControllerConfig cfg;
  cfg.horizon = 0;
  const LmiOnlineProblem prob(ctx.model, cfg, ctx.V);
  const double weight = cfg.tie_break_weight;
  const std::vector<History> hs = histories();
  double max_raw = 0.0, max_tied = 0.0;
  for (size_t h = 0; h < hs.size(); ++h) {
    const History& hist = hs[h];
    const History& other = hs[(h + 1) % hs.size()];
    auto laws = [&](const SdpProblem& sdp, const SdpProblem& donor_sdp, std::vector<double>& lambda2) {
      SolverOptions ck = options(1e-7, 0.99);
      ck.checkpoint_gap = 0.1;
      const SolverResult donor = IpmSolver(ck).solve(donor_sdp);
      EXPECT_GT(donor.checkpoint.x.size(), 0);
      std::vector<Eigen::VectorXd> xs;
      const SolverResult r[3] = {IpmSolver(options(1e-9, 0.0)).solve(sdp), IpmSolver(options(1e-9, 0.99)).solve(sdp),
                                 IpmSolver(options(1e-9, 0.99)).solve(sdp, &donor.checkpoint)};
      for (int i = 0; i < 3; ++i) {
        EXPECT_TRUE(usable(r[i])) << hist.name << " path " << i << ": " << toString(r[i].status);
        xs.push_back(r[i].x);
      }
      // CSDP may stop with "partial success" (3, reduced accuracy); its point is one more path.
      const CsdpResult c = solveWithCsdp(sdp);
      EXPECT_TRUE(c.return_code == 0 || c.return_code == 3)
          << hist.name << ": CSDP " << csdpReturnCodeName(c.return_code);
      xs.push_back(c.x);
      std::vector<Law> out;
      double scale = 0.0;
      for (const auto& b : sdp.matrix(0)) scale = std::max(scale, b.norm());
      for (const auto& x : xs) {
        EXPECT_GE(minEigenvalue(sdp.slack(x)), -1e-7 * (1.0 + scale)) << hist.name;  // feasible points
        out.push_back(lawOf(prob, x));
        lambda2.push_back(x[prob.lambda2Index()]);
      }
      return out;
    };
    // laws 0-2 are our three paths (gap 1e-9), law 3 is CSDP's (its own, looser, stop)
    auto spread = [](const std::vector<Law>& k) {  // of our paths
      double s = 0.0;
      for (size_t i = 1; i < 3; ++i) s = std::max(s, (k[i] - k[0]).norm() / k[0].norm());
      return s;
    };
    auto csdpDeviation = [](const std::vector<Law>& k) { return (k[3] - k[0]).norm() / k[0].norm(); };
    const SdpProblem sdp = prob.build(hist.e0, hist.past), donor = prob.build(other.e0, other.past);
    std::vector<double> l2_raw, l2_tied;
    const std::vector<Law> raw = laws(sdp, donor, l2_raw);
    const std::vector<Law> tied = laws(prob.buildTieBreak(sdp, weight), prob.buildTieBreak(donor, weight), l2_tied);
    const double l2_opt = *std::min_element(l2_raw.begin(), l2_raw.end());
    const double added = (*std::max_element(l2_tied.begin(), l2_tied.end()) - l2_opt) / l2_opt;
    std::printf(
        "%s: relative spread of [K1 K2] (our paths / CSDP's) without tie-break %.2e / %.2e, with "
        "%.2e / %.2e (|K| %.3g); lambda2 %.6g, tie-break adds %.2e relative\n",
        hist.name, spread(raw), csdpDeviation(raw), spread(tied), csdpDeviation(tied), tied[0].norm(), l2_opt, added);
    // How close the tie-broken laws must be: the tie-break makes the objective strongly convex in
    // v with modulus ~ w / lambda2, so a point at relative gap g is within
    // |v - v*| / |v*| <= sqrt(g / w) / (|v*| / lambda2) ~ sqrt(g / 1e-4) / 1.4 of the minimiser:
    // 2.3e-3 for our 1e-9 stops, 7e-3 for CSDP's (its default gap 1e-8); the law (K = Y Q^-1)
    // follows. Measured (w = 1e-4; 1 m step / mid transient): our paths tie-broken 5.6e-4 /
    // 1.2e-4, raw 7.1e-3 / 3.3e-3; CSDP tie-broken 5.5e-5 / 9.6e-5 (4.0e-3 / 1.5e-4 with
    // -march=x86-64-v3's rounding), raw 8.0e-3 / 2.9e-3. Added cost 2.0e-4 / 1.8e-4, i.e. about
    // w |v|^2 / lambda2^2 with |v| / lambda2 ~ 1.4 (the bound w |v_opt|^2 / lambda2_opt^2).
    EXPECT_LE(spread(tied), 2.3e-3) << hist.name;
    EXPECT_LE(csdpDeviation(tied), 7e-3) << hist.name;
    max_raw = std::max(max_raw, spread(raw));
    max_tied = std::max(max_tied, spread(tied));
    EXPECT_GE(added, -1e-7) << hist.name;  // the tie-break cannot beat the optimum
    EXPECT_LE(added, 5e-4) << hist.name;
  }
  // The non-uniqueness is real (otherwise this test would show nothing): without the tie-break our
  // paths' laws differ by far more on some history (measured 7.1e-3 against 5.6e-4, 1.5e-2 against
  // 2.9e-4 with -march=x86-64-v3; a tighter gap does not shrink the raw spread, the optimal face
  // is not a point, while the tied one shrinks as sqrt(g)).
  EXPECT_GE(max_raw, 5 * max_tied);
}

// The controller: lmi-ordinary with two different solver settings (gap 1e-7 / 50 iterations and
// gap 1e-9 / 80) on the same histories, with and without the tie-break; the tie-broken law also
// certifies the decrease condition and the terminal bound.
TEST(LmiTieBreak, OrdinaryCommandsDoNotDependOnTheSolverSettings) {
  const ControllerContext ctx = designContext();
  auto worstDifference = [&](const std::string& tie_break) {
    LmiControllerConfig a_cfg;
    a_cfg.time_budget_ms = 0.0;
    a_cfg.tie_break = tie_break;
    LmiControllerConfig b_cfg = a_cfg;
    b_cfg.gap_tolerance = 1e-9;
    b_cfg.max_iterations = 80;
    LmiController a(LmiController::Kind::kOrdinary, ctx, a_cfg), b(LmiController::Kind::kOrdinary, ctx, b_cfg);
    double worst = 0.0;
    for (int k = 0; k < 8; ++k) {
      ControlInput in;
      in.step = k;
      in.x << 0.1 * k, 0.3 * k, 0.002 * k, 0.01;
      in.x_ref << 1.0, 0.0, 0.0, 0.0;
      const ControlOutput oa = a.step(in), ob = b.step(in);
      EXPECT_TRUE(oa.status == ControllerStatus::kOk || oa.status == ControllerStatus::kNotReady) << k;
      EXPECT_TRUE(ob.status == ControllerStatus::kOk || ob.status == ControllerStatus::kNotReady) << k;
      worst = std::max(worst, (oa.u - ob.u).norm() / (1.0 + (oa.u - ctx.model.u_trim).norm()));
      EXPECT_TRUE(a.lastSolution().has_value());
      if (!a.lastSolution()) continue;
      const auto hist = a.lastHistory();
      const auto c = a.problem().certify(*a.lastSolution(), hist[0], {hist.begin() + 1, hist.end()});
      EXPECT_LE(c.decrease_max_eig, 1e-6 * c.decrease_scale) << k;
      EXPECT_GE(c.terminal_margin, -1e-6 * (1.0 + a.lastSolution()->lambda2)) << k;
    }
    return worst;
  };
  const double tied = worstDifference("min-norm"), raw = worstDifference("none");
  std::printf("8 steps: worst relative command difference with tie-break %.2e, without %.2e\n", tied, raw);
  // Measured 3.1e-3 with the default w = 1e-4 (1e-4 with w = 1e-3: the selection's curvature is w,
  // so the solver's gap tolerance leaves ~sqrt(gap / w) along the face).
  EXPECT_LE(tied, 1e-2);
}

TEST(LmiTieBreak, KeysAreParsedStrictly) {
  auto parse = [](const std::string& text) { return parseLmiControllerConfig(YAML::Load(text), "s.yaml"); };
  EXPECT_EQ(parse("lmi: {}").tie_break, "min-norm");
  EXPECT_EQ(parse("lmi: {tie_break: none}").tie_break, "none");
  EXPECT_DOUBLE_EQ(parse("lmi: {tie_break_weight: 1e-4}").tie_break_weight, 1e-4);
  auto error = [&](const std::string& text) {
    try {
      parse(text);
    } catch (const scv::common::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(error("lmi: {tie_break: centre}").find("mpc.lmi.tie_break"), std::string::npos);
  EXPECT_NE(error("lmi: {tie_break_weight: 0.5}").find("mpc.lmi.tie_break_weight"), std::string::npos);
  EXPECT_NE(error("lmi: {tie_break_weight: -1}").find("mpc.lmi.tie_break_weight"), std::string::npos);
}
