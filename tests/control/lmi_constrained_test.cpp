// The constrained LMI predictive problems (docs/constrained.md): the actuator bounds in the
// paper's coordinates (travel) and in rate form (rate and travel), checked a posteriori by direct
// matrix computation (moves within bounds, the terminal set inside the bound set, the decrease at
// every vertex), against CSDP on the same SDPs, and in the in-process closed loop.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "lmi_test_model.hpp"
#include "scv/common/config.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/control/lmi_rate_problem.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/sdp/csdp_reference.hpp"
#include "scv/sdp/ipm_solver.hpp"

using namespace scv::control;
using namespace scv::sdp;
using scv::control::testgen::designContext;
using scv::control::testgen::tightOptions;

namespace {

// The actuator model's documented defaults: travel +/-0.5 rad, rate 10 rad/s, on both channels.
ControllerContext limitedContext(bool travel, bool rate) {
  ControllerContext ctx = designContext();
  for (auto& c : ctx.limits.channel) {
    c.travel_limit = travel;
    c.rate_limit = rate;
  }
  return ctx;
}

// A depth step of `a` m: the error history held at (-a, 0, 0, 0) (the vehicle at rest, at trim).
std::vector<Eigen::Vector4d> held(double a) { return std::vector<Eigen::Vector4d>(3, Eigen::Vector4d(-a, 0, 0, 0)); }

}  // namespace

TEST(LmiInputBounds, FromTheActuatorLimitsAroundTheTrim) {
  const ControllerContext ctx = limitedContext(true, true);
  const LmiInputBounds b = lmiInputBounds(ctx);
  for (int c = 0; c < 2; ++c) {
    EXPECT_DOUBLE_EQ(b.channel[c].lo, -0.5 - ctx.model.u_trim[c]);
    EXPECT_DOUBLE_EQ(b.channel[c].hi, 0.5 - ctx.model.u_trim[c]);
    EXPECT_DOUBLE_EQ(b.channel[c].step, 10.0 * 0.008);
    // the paper form's terminal bound: the travel's smaller side and half the rate step
    EXPECT_DOUBLE_EQ(b.channel[c].terminal(), std::min({-b.channel[c].lo, b.channel[c].hi, 0.04}));
  }
  ControllerContext off = limitedContext(false, false);
  EXPECT_FALSE(lmiInputBounds(off).any());
  // a trim outside the travel range leaves no admissible move
  ControllerContext bad = limitedContext(true, false);
  bad.limits.channel[0].travel_max_rad = ctx.model.u_trim[0] - 0.01;
  EXPECT_THROW(lmiInputBounds(bad), std::invalid_argument);
}

// Paper form, travel bounds: inside the certified region (a 2 mm step) the slack is 0 and every
// certificate holds; on the 1 m step the terminal bound is relaxed, the moves stay within travel.
TEST(LmiConstrained, PaperFormCertificatesWithTravelBounds) {
  const ControllerContext ctx = limitedContext(true, false);
  LmiControllerConfig cfg;
  cfg.horizon = 3;
  const LmiOnlineProblem prob(ctx.model, cfg, ctx.V, LmiOnlineProblem::Eq30Form::kPaper, lmiInputBounds(ctx));
  ASSERT_TRUE(prob.constrained());
  for (const double a : {0.002, 1.0}) {
    const auto past = held(a);
    const Eigen::Vector4d e0 = past[0];
    const SdpProblem sdp = prob.build(e0, past);
    const SolverResult r = IpmSolver(tightOptions()).solve(sdp);
    ASSERT_TRUE(testgen::usable(r)) << a << ": " << toString(r.status);
    const LmiSolution s = prob.extract(r.x);
    const auto c = prob.certify(s, e0, past, Eigen::Vector2d::Zero());
    EXPECT_GE(c.move_bound_margin, -1e-7) << a;  // hard bounds on the free moves: the IPM's tolerance
    EXPECT_GE(c.terminal_margin, -1e-6 * (1.0 + s.lambda2)) << a;
    EXPECT_LE(c.decrease_max_eig, 1e-6 * c.decrease_scale) << a;
    const double slack = prob.slack(r.x).maxCoeff();
    const double b = lmiInputBounds(ctx).channel[0].terminal();
    if (a < 0.01) {
      EXPECT_LT(slack, 1e-6 * b * b) << "the 2 mm step is inside the certified region";
      // the terminal law keeps |du| <= b on the terminal set: 1e-4 relative, Q's conditioning
      EXPECT_GE(c.terminal_bound_margin, -1e-4 * b);
    } else {
      EXPECT_GT(slack, 1e-3 * b * b) << "the 1 m step is outside the region the LMIs certify";
      EXPECT_LT(c.terminal_bound_margin, 0.0);
    }
  }
}

// Rate form: the same checks with rate and travel bounds, the terminal law's rate on its set.
TEST(LmiConstrained, RateFormCertificates) {
  const ControllerContext ctx = limitedContext(true, true);
  LmiControllerConfig cfg;
  cfg.horizon = 3;
  const LmiInputBounds bounds = lmiInputBounds(ctx);
  const LmiRateProblem prob(ctx.model, cfg, ctx.V, bounds, cfg.rate_weights);
  for (const double a : {0.001, 1.0}) {
    const auto past = held(a);
    const Eigen::Vector4d e0 = past[0];
    // a previous command off trim, so that the first move's rate bound is not centred
    const Eigen::Vector2d du_prev(0.02, -0.01);
    const SolverResult r = IpmSolver(tightOptions()).solve(prob.build(e0, past, du_prev));
    ASSERT_TRUE(testgen::usable(r)) << a << ": " << toString(r.status);
    const RateSolution s = prob.extract(r.x);
    ASSERT_TRUE(s.finite());
    const auto c = prob.certify(s, e0, past, du_prev);
    EXPECT_GE(c.move_margin, -1e-7) << a;
    EXPECT_GE(c.terminal_margin, -1e-6) << a;
    EXPECT_LE(c.decrease_max_eig, 1e-6 * c.decrease_scale) << a;
    if (a < 0.01) {
      EXPECT_LT(std::max(s.slack, s.slack_travel), 1e-8) << "1 mm is inside the certified region";
      EXPECT_GE(c.rate_margin, -1e-4 * bounds.channel[0].step);
      EXPECT_GE(c.travel_margin, -1e-4 * 0.4);
    } else {
      EXPECT_GT(std::max(s.slack, s.slack_travel), 1e-6);
      EXPECT_LT(std::min(c.rate_margin, c.travel_margin), 0.0);
    }
  }
}

// The constrained SDPs against CSDP: the same optimum to 5e-4 relative. Measured 1e-7-2e-4, ours
// above CSDP's: tightOptions() stops our dual residual at 1e-5 of |c|, and the rate form's slack
// weights (1e4 / (0.08 rad)^2 = 1.6e6) make |c| large, so the gap certifies the objective only to
// about that. Our point is checked feasible on its own.
TEST(LmiConstrained, AgreeWithCsdp) {
  const ControllerContext ctx = limitedContext(true, true);
  LmiControllerConfig cfg;
  cfg.horizon = 3;
  const LmiInputBounds bounds = lmiInputBounds(ctx);
  LmiInputBounds travel = bounds;
  for (auto& c : travel.channel) c.rate = false;
  const LmiOnlineProblem paper(ctx.model, cfg, ctx.V, LmiOnlineProblem::Eq30Form::kPaper, travel);
  const LmiRateProblem rate(ctx.model, cfg, ctx.V, bounds, cfg.rate_weights);
  // Instances on which CSDP reports success (at 1-2 mm it stops with "partial success").
  for (const double a : {0.005, 0.02, 0.2, 1.0}) {
    const auto past = held(a);
    for (const SdpProblem& sdp : {paper.build(past[0], past), rate.build(past[0], past, Eigen::Vector2d::Zero())}) {
      const SolverResult ours = IpmSolver(tightOptions()).solve(sdp);
      const CsdpResult ref = solveWithCsdp(sdp);
      ASSERT_EQ(ref.return_code, 0) << a << " CSDP: " << csdpReturnCodeName(ref.return_code);
      ASSERT_TRUE(testgen::usable(ours)) << a << ": " << toString(ours.status);
      EXPECT_LE(std::fabs(ours.primal_objective - ref.primal_objective), 5e-4 * std::fabs(ref.primal_objective))
          << a << ": ours " << ours.primal_objective << " CSDP " << ref.primal_objective;
      EXPECT_GE(minEigenvalue(sdp.slack(ours.x)), -1e-9 * testgen::dataScale(sdp)) << a;
    }
  }
}

TEST(LmiConstrained, ConstraintsOffIsThePapersProblem) {
  const ControllerContext ctx = limitedContext(true, true);
  LmiControllerConfig cfg = testgen::unbudgetedConfig();
  cfg.constraints = "off";
  LmiController off(LmiController::Kind::kFcv, ctx, cfg);
  LmiController free(LmiController::Kind::kFcv, designContext(), testgen::unbudgetedConfig());
  EXPECT_FALSE(off.bounds().any());
  EXPECT_EQ(off.rateProblem(), nullptr);
  ControlInput in;
  in.x_ref << 1.0, 0, 0, 0;
  for (int k = 0; k < 5; ++k) {
    in.step = k;
    const ControlOutput a = off.step(in), b = free.step(in);
    EXPECT_EQ(a.u, b.u) << k;  // bitwise: the same problem, the same solver
  }
  cfg.constraints = "auto";
  LmiController on(LmiController::Kind::kFcv, ctx, cfg);
  EXPECT_TRUE(on.bounds().any());
  EXPECT_NE(on.rateProblem(), nullptr);
}

TEST(LmiConstrained, ConfigKeysAreChecked) {
  auto parse = [](const std::string& text) { return parseLmiControllerConfig(YAML::Load(text), "t.yaml"); };
  EXPECT_EQ(parse("lmi: {constraints: on}").constraints, "on");
  EXPECT_DOUBLE_EQ(parse("lmi: {slack_weight: 10}").slack_weight, 10.0);
  EXPECT_EQ(parse("lmi: {rate_weights: [0.5, 2]}").rate_weights, Eigen::Vector2d(0.5, 2));
  EXPECT_EQ(parse("lmi: {polytope_scale: auto}").polytope_scale, 0.0);
  EXPECT_EQ(parse("lmi: {}").polytope_scale, 0.0);
  EXPECT_EQ(parse("lmi: {polytope_scale: 0.5}").polytope_scale, 0.5);
  for (const std::string bad : {"lmi: {constraints: maybe}", "lmi: {slack_weight: -1}", "lmi: {slack_weight: 1e9}",
                                "lmi: {rate_weights: [0, 1]}", "lmi: {polytope_scale: 2}", "lmi: {polytope_scale: 0}",
                                "lmi: {polytope_scale: big}"}) {
    try {
      parse(bad);
      ADD_FAILURE() << bad;
    } catch (const scv::common::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("mpc.lmi."), std::string::npos) << e.what();
    }
  }
}

namespace {
struct LoopFigures {
  scv::hil::RunSummary summary;
  bool within = true;
  std::string first_violation;
  long relaxed = 0, clipped = 0;
};

// The in-process closed loop (nonlinear plant, the bench's actuator model) on step.yaml.
LoopFigures run(std::vector<std::string> sets) {
  const auto s = scv::hil::loadScenario(std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml", sets);
  scv::hil::InProcessLoop loop(s);
  const double T = s.control_period_s;
  LoopFigures f;
  Eigen::Vector2d prev = scv::hil::controllerContext(s).model.u_trim;
  loop.run([&](const scv::hil::TickRecord& r) {
    if (!r.control_step) return;
    const Eigen::Vector2d u = r.command.u;
    if (r.command.status == ControllerStatus::kRelaxed) ++f.relaxed;
    if (r.command.status == ControllerStatus::kClipped) ++f.clipped;
    for (int c = 0; c < 2; ++c) {
      const auto& a = s.actuator.channel[static_cast<std::size_t>(c)];
      const double rate = std::fabs(u[c] - prev[c]) / T;
      const bool ok = (!a.travel_limit || (u[c] >= a.travel_min_rad && u[c] <= a.travel_max_rad)) &&
                      (!a.rate_limit || rate <= a.rate_max_rad_s * (1.0 + 1e-9));
      if (!ok && f.within) {
        f.within = false;
        f.first_violation = "t = " + std::to_string(r.t) + " channel " + std::to_string(c);
      }
    }
    prev = u;
  });
  f.summary = loop.summary();
  return f;
}
const std::vector<std::string> kTravel = {"actuator.fin.travel_limit=true", "actuator.cavitator.travel_limit=true"};
const std::vector<std::string> kRate = {"actuator.fin.rate_limit=true", "actuator.cavitator.rate_limit=true"};
std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}
}  // namespace

// Travel only: the constrained lmi-fcv settles the 1 m step (the unconstrained one diverges with
// these limits) with every command within travel.
TEST(LmiConstrainedClosedLoop, LmiFcvSettlesTheOneMetreStepWithinTravel) {
  const LoopFigures f = run(with(kTravel, {"mpc.controller=lmi-fcv", "duration_s=1.5"}));
  EXPECT_TRUE(f.within) << f.first_violation;
  ASSERT_TRUE(f.summary.settling_time_s.has_value());
  EXPECT_LE(*f.summary.settling_time_s, 0.6);
}

// hil-step.yaml (travel +/-0.5 rad, 10 rad/s, 8 ms servo lag) with the scenario's LMI settings (the
// bounds in rate form on 1 % of the polytope): the 1 m step settles within 0.6 s on the nominal
// and the +/-20 % cavities, every step certified (no relaxed, clipped or fallback step), every
// command within the bounds.
TEST(LmiConstrainedClosedLoop, LmiFcvSettlesHilStepOnEveryCavityVariant) {
  for (const std::string rf : {"1.0", "0.8", "1.2"}) {
    const auto s = scv::hil::loadScenario(std::string(SCV_CONFIG_DIR) + "/scenarios/hil-step.yaml",
                                          {"mpc.controller=lmi-fcv", "vehicle.cavity.radius_factor=" + rf});
    scv::hil::InProcessLoop loop(s);
    Eigen::Vector2d prev = scv::hil::controllerContext(s).model.u_trim;
    bool within = true;
    long uncertified = 0;
    loop.run([&](const scv::hil::TickRecord& r) {
      if (!r.control_step) return;
      const ControllerStatus st = r.command.status;
      if (st != ControllerStatus::kOk && st != ControllerStatus::kNotReady) ++uncertified;
      for (int c = 0; c < 2; ++c) {
        const auto& a = s.actuator.channel[static_cast<std::size_t>(c)];
        const double u = r.command.u[c];
        within = within && u >= a.travel_min_rad && u <= a.travel_max_rad &&
                 std::fabs(u - prev[c]) <= a.rate_max_rad_s * s.control_period_s * (1.0 + 1e-9);
      }
      prev = r.command.u;
    });
    const auto m = loop.summary();
    EXPECT_TRUE(within) << rf;
    EXPECT_EQ(uncertified, 0) << rf;
    ASSERT_TRUE(m.settling_time_s.has_value()) << rf;
    EXPECT_LE(*m.settling_time_s, 0.6) << rf;
  }
}

// The paper's whole polytope with travel and rate 10 rad/s: a 5 cm step settles with every
// command within both bounds (the 1 m step does not: docs/constrained.md).
TEST(LmiConstrainedClosedLoop, RateFormSettlesASmallStepWithinTravelAndRate) {
  const LoopFigures f = run(with(with(kTravel, kRate), {"mpc.controller=lmi-fcv", "reference.amplitude_m=0.05",
                                                        "duration_s=1.0", "mpc.lmi.polytope_scale=1"}));
  EXPECT_TRUE(f.within) << f.first_violation;
  ASSERT_TRUE(f.summary.settling_time_s.has_value());
  EXPECT_LE(*f.summary.settling_time_s, 0.6);
}

TEST(LmiConstrainedClosedLoop, EveryCommandWithinTheBoundsEvenWhenRelaxed) {
  // designed on the paper's whole polytope, whose certified region is millimetres
  for (const std::string c : {"lmi-fcv", "lmi-ordinary", "sfc"}) {
    const LoopFigures f =
        run(with(with(kTravel, kRate), {"mpc.controller=" + c, "duration_s=0.3", "mpc.lmi.polytope_scale=1"}));
    EXPECT_TRUE(f.within) << c << ": " << f.first_violation;
    EXPECT_GT(f.relaxed + f.clipped, 0) << c << ": the 1 m step is outside the certified region, and says so";
  }
}

// Rate form, a solve over its budget: the last solved plan's next moves while they last (each
// within the bounds, as the plan was), then the terminal law; the status is `timeout` throughout.
TEST(LmiConstrained, RateFormTimeoutAppliesTheShiftedPlan) {
  const ControllerContext ctx = limitedContext(true, true);
  LmiControllerConfig cfg = testgen::unbudgetedConfig();
  cfg.time_budget_ms = 1000.0;  // a budget that the window below can cut (real time)
  LmiController c(LmiController::Kind::kFcv, ctx, cfg);
  ControlInput in;
  in.x_ref << 0.05, 0, 0, 0;
  ControlOutput out;
  for (int k = 0; k < 5; ++k) {
    in.step = k;
    out = c.step(in);
  }
  ASSERT_EQ(out.status, ControllerStatus::kOk);
  const Eigen::VectorXd V = c.rateProblem()->extract(c.lastResult().x).V;  // v(4), v(5), v(6)
  ASSERT_EQ(V.size(), 6);
  Eigen::Vector2d u = out.u;
  in.time_left_ms = 1e-9;  // no solve fits: every step times out
  for (int j = 1; j <= 3; ++j) {
    in.step = 4 + j;
    const ControlOutput o = c.step(in);
    EXPECT_EQ(o.status, ControllerStatus::kTimeout) << j;
    if (j < 3) {
      EXPECT_LE((o.u - (u + V.segment<2>(2 * j))).cwiseAbs().maxCoeff(), 1e-9) << j;
    }
    for (int ch = 0; ch < 2; ++ch) {
      EXPECT_LE(std::fabs(o.u[ch] - u[ch]), 10.0 * 0.008 * (1.0 + 1e-12)) << j;
      EXPECT_LE(std::fabs(o.u[ch]), 0.5) << j;
    }
    u = o.u;
  }
}

// Every controller on hil-step.yaml (nominal cavity), in-process lockstep: the actuator never has
// to clip a command (every controller keeps them within travel and rate), and which of them settle
// the 1 m step is what docs/constrained.md's table says: a change here is a change to document.
TEST(HilStep, EveryControllerWithinTheBoundsAndTheDocumentedOnesSettle) {
  const std::vector<std::string> settle = {"baseline", "lmi-fcv", "nmpc"};
  for (const std::string& c : controllerNames()) {
    const auto s =
        scv::hil::loadScenario(std::string(SCV_CONFIG_DIR) + "/scenarios/hil-step.yaml", {"mpc.controller=" + c});
    scv::hil::InProcessLoop loop(s);
    long clipped = 0;
    loop.run([&](const scv::hil::TickRecord& r) {
      for (int ch = 0; ch < 2; ++ch) clipped += r.actuator.travel_saturated[ch] || r.actuator.rate_saturated[ch];
    });
    const auto m = loop.summary();
    EXPECT_EQ(clipped, 0) << c;
    const bool settles = std::find(settle.begin(), settle.end(), c) != settle.end();
    EXPECT_EQ(m.settling_time_s.has_value(), settles) << c;
    if (settles) {
      EXPECT_LE(*m.settling_time_s, 0.65) << c;
    }
  }
}
