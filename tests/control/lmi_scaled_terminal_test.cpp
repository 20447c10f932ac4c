// The scaled terminal set of the rate form (mpc.lmi.terminal: scaled, docs/constrained.md): the
// offline design's (Q, Kd~, Y1, Y2) / lambda2 times the online lambda2, its decrease LMIs certified
// once at construction. Checked against the online problem (a restriction: cost bound >= the
// online one's, its point feasible for the online LMIs by direct eigenvalue computation), against
// CSDP, a posteriori at every closed-loop step, and in the closed loop on hil-step.yaml.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "lmi_test_model.hpp"
#include "scv/common/config.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/control/lmi_rate_problem.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/model/lpv.hpp"
#include "scv/sdp/csdp_reference.hpp"
#include "scv/sdp/ipm_solver.hpp"

using namespace scv::control;
using namespace scv::sdp;
using scv::control::testgen::tightOptions;

namespace {

const std::string kHilStep = std::string(SCV_CONFIG_DIR) + "/scenarios/hil-step.yaml";

scv::hil::Scenario hilStep(std::vector<std::string> sets) { return scv::hil::loadScenario(kHilStep, sets); }

LmiControllerConfig configOf(const scv::hil::Scenario& s) {
  LmiControllerConfig cfg = parseLmiControllerConfig(s.mpc, s.file);
  cfg.time_budget_ms = 0.0;
  return cfg;
}

// One control step's data: the error history e(k), e(k-1), ..., e(k-d) and du(k-1).
struct StepData {
  Eigen::Vector4d e0;
  std::vector<Eigen::Vector4d> past;
  Eigen::Vector2d du_prev;
};

// Every k-th step of the in-process 1 m step on hil-step.yaml with the online lmi-fcv.
std::vector<StepData> transient(int every) {
  const auto s = hilStep({"mpc.controller=lmi-fcv", "duration_s=0.8"});
  const ControllerContext ctx = scv::hil::controllerContext(s);
  LmiController c(LmiController::Kind::kFcv, ctx, configOf(s));
  std::vector<StepData> out;
  scv::hil::InProcessLoop loop(s);
  Eigen::Vector2d prev = ctx.model.u_trim;
  long k = 0;
  loop.run([&](const scv::hil::TickRecord& r) {
    if (!r.control_step) return;
    ControlInput in;
    in.step = k;
    in.x = r.truth;
    in.x_ref = r.reference;
    const ControlOutput o = c.step(in);
    if (k >= 3 && k % every == 0) {
      const auto h = c.lastHistory();
      out.push_back({h.front(), {h.begin() + 1, h.end()}, prev - ctx.model.u_trim});
    }
    prev = o.u;
    ++k;
  });
  return out;
}

}  // namespace

TEST(LmiScaledTerminal, ConfigKey) {
  auto parse = [](const std::string& text) { return parseLmiControllerConfig(YAML::Load(text), "t.yaml"); };
  EXPECT_EQ(parse("lmi: {}").terminal, "online");
  EXPECT_EQ(parse("lmi: {terminal: online}").terminal, "online");
  EXPECT_EQ(parse("lmi: {terminal: scaled}").terminal, "scaled");
  EXPECT_EQ(parse("lmi: {}").terminal_design_error, Eigen::Vector4d(-0.1, 0, 0, 0));
  EXPECT_EQ(parse("lmi: {terminal_design_error: [-0.2, 0, 0.1, 0]}").terminal_design_error,
            Eigen::Vector4d(-0.2, 0, 0.1, 0));
  for (const std::string bad : {"lmi: {terminal_design_error: [0, 0, 0, 0]}", "lmi: {terminal_design_error: [1, 2]}"}) {
    try {
      parse(bad);
      ADD_FAILURE() << bad;
    } catch (const scv::common::ConfigError& e) {
      EXPECT_EQ(e.key, "mpc.lmi.terminal_design_error") << e.what();
    }
  }
  try {
    parse("lmi:\n  terminal: fixed\n");
    ADD_FAILURE() << "terminal: fixed accepted";
  } catch (const scv::common::ConfigError& e) {
    EXPECT_EQ(e.file, "t.yaml");
    EXPECT_EQ(e.key, "mpc.lmi.terminal");
    EXPECT_EQ(e.line, 2) << e.what();
  }
}

// scaled needs the rate form and applies to lmi-fcv (and sfc, whose law is fixed anyway); its
// shape is certified at construction and the problem has no matrix unknowns left.
TEST(LmiScaledTerminal, ConstructionCertifiesTheOfflineShapeOrRefuses) {
  auto s = hilStep({"mpc.lmi.terminal=scaled"});
  const ControllerContext ctx = scv::hil::controllerContext(s);
  const LmiControllerConfig cfg = configOf(s);
  LmiController c(LmiController::Kind::kFcv, ctx, cfg);
  ASSERT_NE(c.rateProblem(), nullptr);
  EXPECT_TRUE(c.rateProblem()->scaled());
  EXPECT_GE(c.shapeDecreaseMargin(), LmiController::kShapeTolerance);
  // 2N moves, lambda1, lambda2, two slacks (the online problem: 50)
  EXPECT_EQ(c.rateProblem()->numDecisionVariables(), 2 * cfg.horizon + 4);
  LmiController online(LmiController::Kind::kFcv, ctx, configOf(hilStep({})));
  EXPECT_FALSE(online.rateProblem()->scaled());
  EXPECT_EQ(online.shapeDecreaseMargin(), 0.0);
  EXPECT_GT(online.rateProblem()->numDecisionVariables(), 40);
  EXPECT_THROW(LmiController(LmiController::Kind::kOrdinary, ctx, cfg), std::invalid_argument);
  EXPECT_NO_THROW(LmiController(LmiController::Kind::kSfc, ctx, cfg));
  // without a rate limit there is no rate form to scale
  const auto travel =
      hilStep({"mpc.lmi.terminal=scaled", "actuator.fin.rate_limit=false", "actuator.cavitator.rate_limit=false"});
  EXPECT_THROW(LmiController(LmiController::Kind::kFcv, scv::hil::controllerContext(travel), configOf(travel)),
               std::invalid_argument);
  // a shape design that fails (data of 1e150: no finite solution) is an error, not a silent
  // fallback; the same error history with terminal: online only costs the online form its
  // offline law, and the controller starts (today's behaviour)
  LmiControllerConfig capped = cfg;
  capped.terminal_design_error << -1e150, 0, 0, 0;
  try {
    LmiController bad(LmiController::Kind::kFcv, ctx, capped);
    ADD_FAILURE() << "a failed offline design accepted";
  } catch (const std::invalid_argument& e) {  // a configuration error: scvbench exits 2
    EXPECT_NE(std::string(e.what()).find("offline design"), std::string::npos) << e.what();
  }
  capped.terminal = "online";
  capped.sfc_design_error = capped.terminal_design_error;
  EXPECT_NO_THROW(LmiController(LmiController::Kind::kFcv, ctx, capped));
}

// The shape's decrease, independently: the P-form M_i = Acl' P Acl + K' Rv K + ... <= 0 of
// LmiRateProblem::certify (P = lambda2 Q^-1, the same for every lambda2) at every vertex.
TEST(LmiScaledTerminal, ShapeDecreaseHoldsInThePForm) {
  const auto s = hilStep({"mpc.lmi.terminal=scaled"});
  LmiController c(LmiController::Kind::kFcv, scv::hil::controllerContext(s), configOf(s));
  const LmiRateProblem& p = *c.rateProblem();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(p.numDecisionVariables());
  const std::vector<Eigen::Vector4d> past(p.delay(), Eigen::Vector4d::Zero());
  for (const double lambda2 : {1e-6, 1.0, 1e3}) {
    RateSolution unit = p.extract(x);
    unit.lambda2 = lambda2;
    const RateSolution sol = p.extract(p.embed(unit));
    const auto cert = p.certify(sol, Eigen::Vector4d::Zero(), past, Eigen::Vector2d::Zero());
    EXPECT_LT(cert.decrease_max_eig, 0.0) << lambda2;
    std::printf("lambda2 %g: decrease max eig %.3e (scale %.3e), construction margin %.3e\n", lambda2,
                cert.decrease_max_eig, cert.decrease_scale, c.shapeDecreaseMargin());
  }
}

// Why the shape's design is tightened: the untightened N = 0 optimum is on eq. 30's boundary (the
// certificate rejects it), the tightened one inside it by far more than the rounding.
TEST(LmiScaledTerminal, CertificateRejectsTheUntightenedDesign) {
  const auto s = hilStep({"mpc.lmi.terminal=scaled"});
  const ControllerContext ctx = scv::hil::controllerContext(s);
  LmiController c(LmiController::Kind::kFcv, ctx, configOf(s));  // the design polytope is the controller's
  LmiControllerConfig off = configOf(s);
  off.horizon = 0;
  auto margin = [&](double m) {
    // the controller's design model: the 1 % polytope (docs/constrained.md)
    scv::model::VehicleParams p = ctx.params;
    p.pi1_min *= LmiControllerConfig::kBoundedPolytopeScale;
    p.pi1_max *= LmiControllerConfig::kBoundedPolytopeScale;
    p.pi3_min *= LmiControllerConfig::kBoundedPolytopeScale;
    p.pi3_max *= LmiControllerConfig::kBoundedPolytopeScale;
    scv::model::DiscreteDelayModel model =
        scv::model::discretize(scv::model::buildLpvModel(p), ctx.model.T, ctx.model.method);
    model.u_trim = ctx.model.u_trim;
    const LmiRateProblem design(model, off, ctx.V, c.bounds(), off.rate_weights, nullptr, m);
    const std::vector<Eigen::Vector4d> past(design.delay(), off.terminal_design_error);
    SolverOptions so = tightOptions();
    const SolverResult r = IpmSolver(so).solve(design.build(off.terminal_design_error, past, Eigen::Vector2d::Zero()));
    EXPECT_TRUE(testgen::usable(r)) << toString(r.status);
    RateSolution t = design.extract(r.x);
    const RateTerminalShape shape = RateTerminalShape::of(t);
    t.lambda2 = 1.0;
    t.Q = shape.Q;
    t.Kd = shape.Kd;
    t.Y1 = shape.Y1;
    t.Y2 = shape.Y2;
    double worst = std::numeric_limits<double>::infinity();
    for (const auto& [lmin, norm] : design.decreaseEigenvalues(t)) worst = std::min(worst, lmin / norm);
    return worst;
  };
  const double untightened = margin(0.0), tightened = margin(LmiController::kShapeDesignMargin);
  std::printf("min lambda_min(F_i) / ||F_i||: untightened %.2e, tightened %.2e\n", untightened, tightened);
  EXPECT_LT(untightened, LmiController::kShapeTolerance);
  EXPECT_GE(tightened, 1e3 * LmiController::kShapeTolerance);
}

// A restriction of the online problem on the 1 m step's states: the cost bound is >= the online
// one's, and the scaled point, embedded, satisfies every online LMI (eigenvalues computed directly).
TEST(LmiScaledTerminal, RestrictionOfTheOnlineProblem) {
  const auto s = hilStep({"mpc.lmi.terminal=scaled"});
  const ControllerContext ctx = scv::hil::controllerContext(s);
  LmiController c(LmiController::Kind::kFcv, ctx, configOf(s));
  const LmiRateProblem& scaled = *c.rateProblem();
  LmiController o(LmiController::Kind::kFcv, ctx, configOf(hilStep({})));
  const LmiRateProblem& online = *o.rateProblem();
  const auto data = transient(4);
  ASSERT_GE(data.size(), 10u);
  double worst_ratio = std::numeric_limits<double>::infinity(), worst_eig = worst_ratio;
  for (const StepData& d : data) {
    const double sigma = online.normalization(d.e0, d.past, d.du_prev);
    std::vector<Eigen::Vector4d> pn = d.past;
    for (auto& p : pn) p /= sigma;
    const SdpProblem so = online.build(d.e0 / sigma, pn, d.du_prev / sigma, sigma);
    const SdpProblem ss = scaled.build(d.e0 / sigma, pn, d.du_prev / sigma, sigma);
    const SolverResult ro = IpmSolver(tightOptions()).solve(so), rs = IpmSolver(tightOptions()).solve(ss);
    ASSERT_TRUE(testgen::usable(ro)) << toString(ro.status);
    ASSERT_TRUE(testgen::usable(rs)) << toString(rs.status);
    // the objectives (both normalised alike): scaled >= online up to the solvers' relative gap
    EXPECT_GE(rs.primal_objective, ro.primal_objective * (1.0 - 1e-5)) << d.e0.transpose();
    worst_ratio = std::min(worst_ratio, rs.primal_objective / ro.primal_objective);
    // the scaled optimum as a point of the online problem: every LMI block >= 0
    const Eigen::VectorXd x = online.embed(scaled.extract(rs.x));
    const double emin = minEigenvalue(so.slack(x));
    worst_eig = std::min(worst_eig, emin / testgen::dataScale(so));
    EXPECT_GE(emin, -1e-9 * testgen::dataScale(so)) << d.e0.transpose();
    // and its objective there is the scaled one (the same cost terms)
    EXPECT_NEAR(so.c.dot(x), ss.c.dot(rs.x), 1e-9 * std::fabs(ss.c.dot(rs.x)) + 1e-12);
  }
  std::printf("%zu states: min scaled / online objective %.4f, min online LMI eigenvalue / scale %.2e\n", data.size(),
              worst_ratio, worst_eig);
}

// CSDP on the scaled SDP (the 1 m step's states, unnormalised, as bench_lmi_constrained compares):
// the same optimum. Compared on CSDP's dual objective F_0 . Y: its c'x is not a reference here,
// its x violates the LMIs by ~5e-10 and the rate slack's weight (1e4 / (0.08 rad)^2 = 1.6e6, |c|
// 1.6e6) turns that into 2e-3 of the objective below the optimum (measured: CSDP c'x 0.1968, its
// F_0 . Y 0.19783726, ours 0.19783726). Where CSDP's objective is above 1e-2 (its accuracy is
// absolute, the step's tail is below). Our point is checked feasible on its own.
TEST(LmiScaledTerminal, AgreesWithCsdp) {
  const auto s = hilStep({"mpc.lmi.terminal=scaled"});
  LmiController c(LmiController::Kind::kFcv, scv::hil::controllerContext(s), configOf(s));
  const LmiRateProblem& p = *c.rateProblem();
  int compared = 0;
  double worst = 0.0;
  for (const StepData& d : transient(6)) {
    const SdpProblem sdp = p.build(d.e0, d.past, d.du_prev);
    const SolverResult ours = IpmSolver(tightOptions()).solve(sdp);
    ASSERT_TRUE(testgen::usable(ours)) << toString(ours.status);
    EXPECT_GE(minEigenvalue(sdp.slack(ours.x)), -1e-9 * testgen::dataScale(sdp));
    const CsdpResult ref = solveWithCsdp(sdp);
    if (ref.return_code != 0 || !(ref.dual_objective > 1e-2)) continue;
    const double rel = std::fabs(ours.primal_objective - ref.dual_objective) / std::fabs(ref.dual_objective);
    EXPECT_LE(rel, 5e-4) << "ours " << ours.primal_objective << " CSDP F0.Y " << ref.dual_objective << " c'x "
                         << ref.primal_objective << ", its LMIs' min eigenvalue " << minEigenvalue(sdp.slack(ref.x));
    // weak duality: our feasible point's cost is above CSDP's dual bound, up to its dual residual
    EXPECT_GE(ours.primal_objective, ref.dual_objective * (1.0 - 1e-6));
    worst = std::max(worst, rel);
    ++compared;
  }
  std::printf("%d instances: max |ours - CSDP| / |CSDP| %.1e\n", compared, worst);
  EXPECT_GE(compared, 8);
}

namespace {
struct ClosedLoop {
  scv::hil::RunSummary summary;
  bool within = true;
  long relaxed = 0, other = 0, steps = 0;
  double min_move = std::numeric_limits<double>::infinity(), min_terminal = min_move, min_rate = min_move,
         min_travel = min_move, max_decrease = -min_move;
};

// The closed loop with a twin controller fed the loop's inputs (its commands checked equal to the
// loop's), certified a posteriori at every step from its solution.
ClosedLoop closedLoop(const std::vector<std::string>& sets) {
  const auto s = hilStep(sets);
  const ControllerContext ctx = scv::hil::controllerContext(s);
  LmiController twin(LmiController::Kind::kFcv, ctx, configOf(s));
  const LmiRateProblem& p = *twin.rateProblem();
  ClosedLoop f;
  scv::hil::InProcessLoop loop(s);
  Eigen::Vector2d prev = ctx.model.u_trim;
  loop.run([&](const scv::hil::TickRecord& r) {
    if (!r.control_step) return;
    ControlInput in;
    in.step = f.steps++;
    in.x = r.truth;
    in.x_ref = r.reference;
    const ControlOutput o = twin.step(in);
    EXPECT_LE((o.u - r.command.u).cwiseAbs().maxCoeff(), 1e-12) << "twin and loop apart at step " << in.step;
    const ControllerStatus st = r.command.status;
    if (st == ControllerStatus::kRelaxed) ++f.relaxed;
    if (st != ControllerStatus::kOk && st != ControllerStatus::kNotReady && st != ControllerStatus::kRelaxed) ++f.other;
    for (int c = 0; c < 2; ++c) {
      const auto& a = s.actuator.channel[static_cast<std::size_t>(c)];
      const double u = r.command.u[c];
      f.within = f.within && u >= a.travel_min_rad && u <= a.travel_max_rad &&
                 std::fabs(u - prev[c]) <= a.rate_max_rad_s * s.control_period_s * (1.0 + 1e-9);
    }
    if (testgen::usable(twin.lastResult())) {
      const RateSolution sol = p.extract(twin.lastResult().x);
      const auto h = twin.lastHistory();
      const auto cert = p.certify(sol, h.front(), {h.begin() + 1, h.end()}, prev - ctx.model.u_trim);
      f.min_move = std::min(f.min_move, cert.move_margin);
      f.min_terminal = std::min(f.min_terminal, cert.terminal_margin);
      f.max_decrease = std::max(f.max_decrease, cert.decrease_max_eig);
      if (st == ControllerStatus::kRelaxed) {
        EXPECT_GT(std::max(sol.slack, sol.slack_travel), 0.0);
      } else {  // certified: the terminal set inside the bound set
        f.min_rate = std::min(f.min_rate, cert.rate_margin);
        f.min_travel = std::min(f.min_travel, cert.travel_margin);
      }
    }
    prev = r.command.u;
  });
  f.summary = loop.summary();
  return f;
}
}  // namespace

// Every step certified a posteriori (moves within bounds, terminal point in its set, decrease at
// every vertex; the terminal set inside the bound set unless the step says `relaxed`), every command
// within travel and rate, on the nominal and the +/-20 % cavities.
TEST(LmiScaledTerminal, ClosedLoopHilStepEveryCavityVariant) {
  for (const std::string rf : {"1.0", "0.8", "1.2"}) {
    const ClosedLoop f =
        closedLoop({"mpc.controller=lmi-fcv", "mpc.lmi.terminal=scaled", "vehicle.cavity.radius_factor=" + rf});
    EXPECT_TRUE(f.within) << rf;
    EXPECT_EQ(f.other, 0) << rf;
    EXPECT_GE(f.min_move, -1e-7) << rf;
    EXPECT_GE(f.min_terminal, -1e-6) << rf;
    EXPECT_LT(f.max_decrease, 0.0) << rf;
    EXPECT_GE(f.min_rate, -1e-6) << rf;
    EXPECT_GE(f.min_travel, -1e-6) << rf;
    const double settling = f.summary.settling_time_s.value_or(-1.0);
    std::printf(
        "cavity %s: settling %.3f s, relaxed %ld of %ld, margins move %.2e terminal %.2e rate %.2e travel %.2e, "
        "decrease max eig %.2e\n",
        rf.c_str(), settling, f.relaxed, f.steps, f.min_move, f.min_terminal, f.min_rate, f.min_travel, f.max_decrease);
    ASSERT_TRUE(f.summary.settling_time_s.has_value()) << rf;
    EXPECT_LE(settling, 0.6) << rf;
  }
}
